// Patch distinctness: how unlike the rest of the photo each place is. A texture repeats, so every
// patch of it has a close copy somewhere else; a distinct object (an insect on grass, a sign on a
// wall, a ball on gravel) has none. This finds objects the global saliency misses: objects inside
// a texture region, and objects near the photo's sides, where the saliency's border prior speaks
// against them. The measure is the patch distinctness of Goferman et al. 2010 ("Context-aware
// saliency detection", distance to the most similar patch) with the nearest patches excluded.
//
//   retarget::Image d = retarget::patch_distinctness(photo);            // f32, CIELAB units
//   retarget::Image objects = retarget::distinct_objects(d, {}, &strength, &labels);  // u8 0/255
#pragma once

#include <vector>

#include "retarget/image.hpp"
#include "retarget/progress.hpp"

namespace retarget {

struct DistinctnessOptions {
  // Working resolution: the photo is reduced so its long side is at most this. Objects smaller
  // than a few working pixels are specks at any photo size.
  int max_side = 256;
  int patch = 7;        // patch side at the working resolution (odd)
  int dimensions = 12;  // principal components of the patches' CIELAB values searched (at most 12)
  int stride = 2;       // queries and candidates on a grid of this step
  // Candidates closer than this (fraction of the working image's shorter side) are not copies:
  // they overlap the query or belong to the same thing.
  float exclusion = 0.25f;
};

// The distance (RMS CIELAB difference per pixel) from the patch around each pixel to the most
// similar patch at least `exclusion` away, as a 1-channel f32 map of the photo's size. `photo` is
// RGB or grey of any sample type. Throws Error(usage) for an empty photo or options out of range;
// Error(cancelled) when job.stop is triggered.
Image patch_distinctness(const Image& photo, const DistinctnessOptions& options = {},
                         const JobControl& job = {});

struct DistinctObjectOptions {
  // Candidate pixels are at least `candidate_ratio` times the map's median (the photo's typical
  // distinctness: a busy photo has a high one), and `min_distance` in absolute terms (noise).
  float candidate_ratio = 2.5f;
  float min_distance = 3.0f;
  // An object peaks at `min_peak_ratio` times the median and within `min_relative_peak` of the
  // photo's most distinct candidate: texture variations that merely stand out a little are not.
  float min_peak_ratio = 3.0f;
  float min_relative_peak = 0.7f;
  // Its mean distinctness is at least this times that of a ring around it (as wide as half its
  // smaller bounding-box side): a distinct thing, not the busy part of a photo.
  float min_ring_contrast = 1.5f;
  float min_area = 0.001f;  // fractions of the photo's area
  float max_area = 0.1f;
  float margin = 0.006f;  // growth of each object's mask, fraction of the longer side (at least 1 px)
  // A candidate larger than max_area or running across the photo is split at `core_fraction` of
  // its peak: when exactly one of its parts is at least min_area, that part is a candidate.
  // An object's cores (distinct_cores): its connected parts at least `core_fraction` of its peak
  // distinctness, each at most `max_core_share` of the object (else the core is the object) and
  // at least a quarter of min_area.
  float core_fraction = 0.6f;
  float max_core_share = 0.8f;
};

// The distinct objects of a distinctness map (1-channel f32, from patch_distinctness) as a u8 mask
// (255 = object) of the map's size, with each object's peak distinctness relative to the most
// distinct candidate's, at most 1, in `strength` (a part split off a larger region sets that bar
// only when no other candidate does) and the objects' labels (u16, 0 = none, k = the
// k-th object) in `labels` when given. Candidates touching two opposite borders are scenery, not
// objects, and neither are candidates larger than max_area; but a single object-sized part of
// one that stands out at core_fraction of its peak is (a ladybug on the rim of a bowl). Throws Error(usage)
// for a map that is not 1-channel f32 or options out of range.
Image distinct_objects(const Image& distinctness, const DistinctObjectOptions& options = {},
                       std::vector<float>* strength = nullptr, Image* labels = nullptr);

// The cores of the objects `labels` (u16, as distinct_objects gives them) of a distinctness map:
// where an object's candidate region also took in a neighbour (a disc touching a coin, a pole
// standing in the sun's glare), its most distinct parts are the thing itself. Returns u16 labels
// of the map's size (0 = none, k = the k-th core, grown by the margin as the objects are), with
// the label of the object each core lies in in `core_object`. Throws Error(usage) for a map that
// is not 1-channel f32, labels that are not u16 of its size, or options out of range.
Image distinct_cores(const Image& distinctness, const Image& labels,
                     const DistinctObjectOptions& options = {}, std::vector<int>* core_object = nullptr);

}  // namespace retarget
