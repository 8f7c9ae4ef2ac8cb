// Private to core: the dominant colour descriptor (in the style of MPEG-7's DCD) with which
// F-MultiOp compares the colours of a candidate resize with those of the source.
#pragma once

#include <array>
#include <vector>

#include "retarget/image.hpp"
#include "retarget/progress.hpp"

namespace retarget::detail {

// Two palette colours further apart than this (CIELAB units) are unrelated (T_d); d_max = 1.2 T_d.
constexpr double kDcdThreshold = 20.0;

struct Palette {
  std::vector<std::array<float, 3>> lab;  // CIELAB (L in 0..100), at most 255 colours
  std::vector<double> similarity;  // size x size, row-major: a_ij = 1 - d_ij/d_max if d_ij <= T_d, else 0
  int size() const { return static_cast<int>(lab.size()); }
};

// Converts an image (1-4 channels, grey or sRGB, any sample type; alpha ignored) to 3-channel f32
// CIELAB.
Image to_lab(const Image& image);

// The `count` dominant colours of a Lab image: k-means with k-means++ seeding from a fixed seed
// (deterministic), Lloyd iterations until no pixel changes colour (at most 30). Fewer colours come
// back when the image has fewer distinct ones. Checks job cancellation once per iteration.
Palette dominant_colours(const Image& lab, int count, const JobControl& job = {});

// The index of the nearest palette colour of every pixel: a 1-channel u8 image.
Image palette_labels(const Image& lab, const Palette& palette);

// Pixel counts per palette colour.
std::vector<double> colour_histogram(const Image& labels, int palette_size);

// D = sqrt((p-q)^T A (p-q)) over the percentages p, q (the counts are normalized here); 0 for
// identical distributions, at most sqrt(2).
double dcd_distance(const std::vector<double>& p, const std::vector<double>& q, const Palette& palette);

}  // namespace retarget::detail
