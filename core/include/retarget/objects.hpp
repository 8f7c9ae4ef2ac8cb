// Salient objects: the compact, distinct things a photo is about (an insect, a flower head, a
// sign, a boat), found in the global saliency so that the later stages keep them whole. An object
// is never part of the T-region (it would be re-synthesized away), and the plan moves it as one
// rigid piece (multiop.hpp's kept regions) instead of carving or squeezing it.
//
//   retarget::Image objects = retarget::salient_objects(saliency.global, photo, tmask);  // u8 0/255
#pragma once

#include <vector>

#include "retarget/image.hpp"

namespace retarget {

struct ObjectOptions {
  // A pixel is salient where the global saliency is at least `threshold_factor` times its mean
  // (Achanta et al. 2009's adaptive threshold for salient-object segmentation: twice the mean),
  // and never below min_threshold, so that a flat map yields no object.
  float threshold_factor = 2.0f;
  float min_threshold = 0.35f;
  // Salient blobs closer than this (fraction of the image's longer side) are one object: the
  // saliency of a super-pixel method is blotchy, and an object in pieces would be kept in pieces.
  float join_radius = 0.01f;
  // Area of an object, as a fraction of the image: smaller blobs are specks, larger ones are
  // backgrounds or the whole scene rather than an object in it.
  float min_area = 0.002f;
  float max_area = 0.3f;
  // An object stands out: its mean saliency is at least this times the mean of a ring around it
  // (the ring as wide as a quarter of the object's smaller bounding-box side), and at least
  // min_saliency (the maps span [0,1]): a centre prior alone makes a faint central blob.
  float min_contrast = 1.6f;
  float min_saliency = 0.35f;
  // Blobs that are mostly T-region (see salient_objects).
  float min_texture_colour_contrast = 12.0f;  // CIELAB distance of the mean colours, blob vs ring
  float max_texture_share = 0.6f;             // of the T-components the blob overlaps
  int texel_pieces = 4;                       // salient pieces of similar size: texels
  float min_texture_solidity = 0.5f;          // area / convex hull area
  // The object's mask is grown by this many pixels (fraction of the longer side, at least 1 px):
  // saliency maps stop short of soft edges, and a halo of kept background costs nothing.
  float margin = 0.006f;
};

// The objects of a global saliency map (1-channel f32, [0,1]) as a 1-channel u8 mask of the same
// size (255 = object), with the objects' mean saliency in `strength` (one entry per object, in the
// order of the labels in `labels` when given: 1-channel u16 of the same size, 0 = none, k = the
// k-th object). Objects touching two opposite borders are left out (a band across the photo is
// scenery: sky, a field, a river). `photo` (RGB or grey, any sample type, the map's size) and
// `tmask` (u8, the map's size; may be empty) tell a texture region from an object in it: a blob
// that is mostly T-region is an object only where its colour differs from its surroundings by
// min_texture_colour_contrast, it is not the bulk of the texture region it overlaps
// (max_texture_share) — a textured patch on a plain background is salient but is that texture —
// and it is one compact thing rather than texels joined (texel_pieces, min_texture_solidity).
// Throws Error(usage) for a map that is not 1-channel f32, a photo or mask of another size, or
// options out of range.
Image salient_objects(const Image& global_saliency, const Image& photo, const Image& tmask,
                      const ObjectOptions& options = {}, std::vector<float>* strength = nullptr,
                      Image* labels = nullptr);

}  // namespace retarget
