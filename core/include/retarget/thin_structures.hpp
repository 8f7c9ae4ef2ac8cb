// Thin structures: poles, tripod legs, stems, masts, frames — things a few pixels wide and long
// enough to matter. Neither saliency nor patch distinctness sees them (a 3-pixel line is a small
// part of any patch or super-pixel), yet a seam or a synthesized texture breaks them at once. A
// pixel is on a thin structure where it differs from the pixels a short way to both sides of it;
// a structure is a long run of such pixels along one direction.
//
//   retarget::Image lines = retarget::thin_structures(photo, tmask, {}, &strength, &labels);  // u8 0/255
#pragma once

#include <vector>

#include "retarget/image.hpp"

namespace retarget {

struct ThinStructureOptions {
  // Widths up to 2 * max_offset - 1 pixels: a pixel is compared with those 1..max_offset away on
  // both sides, across the structure.
  int max_offset = 4;
  // A pixel differs from both sides by at least this CIELAB distance, and by at least the photo's
  // own 95th percentile of that difference times `contrast_ratio`: in a busy texture most pixels
  // differ from their sides, and only what stands out above it is a structure.
  float min_contrast = 8.0f;
  float contrast_ratio = 1.0f;
  // A structure lying mostly in the T-region differs from its sides by at least texture_ratio
  // times the T-region's own 95th percentile on average: it stands out from the texture's lines.
  float texture_ratio = 1.25f;
  // Directions searched: within max_angle degrees of vertical (and, on the transposed photo, of
  // horizontal), in `angles` steps.
  float max_angle = 24.0f;
  int angles = 5;
  // A structure is a run along its direction in which `min_fill` of the pixels differ from their
  // sides over every window of `window` (fraction of the photo's extent along the direction); its
  // length is between min_length and max_length of that extent (longer ones are scenery: horizons,
  // shores, wires across the sky) and its mean width at most max_width pixels.
  float window = 0.08f;
  float min_fill = 0.6f;
  float min_length = 0.2f;
  float max_length = 0.6f;
  float max_width = 8.0f;
  // More structures than this in one direction are a texture of lines (grass, mortar, a fence):
  // the texture synthesis, not the object detector, is for them.
  int max_count = 6;
  // Pixels that differ from their sides (in either direction) and touch a structure within this
  // distance (fraction of the photo's shorter side) belong to it: a crossbar, a sign on its pole.
  float attach = 0.08f;
};

// The thin structures of `photo` (RGB or grey, any sample type) as a u8 mask of its size (255 =
// structure); `tmask` (u8 of the photo's size, non-zero = T-region; may be empty) sets the bar
// for structures inside the texture (texture_ratio), with each structure's mean contrast relative to the
// strongest one's (in (0,1]) in `strength` and its labels (u16, 0 = none, k = the k-th structure) in `labels`
// when given. Structures touching two opposite borders are scenery. Throws Error(usage) for an empty photo or
// options out of range.
Image thin_structures(const Image& photo, const Image& tmask, const ThinStructureOptions& options = {},
                      std::vector<float>* strength = nullptr, Image* labels = nullptr);

}  // namespace retarget
