// Tests of the T/NT merge (paper 3.6): the band is the boundary grown 4 px both ways, only the band
// changes, and re-synthesizing it lowers the jump a mismatched T-region leaves at the boundary.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <random>

#include "retarget/error.hpp"
#include "retarget/merge.hpp"

namespace retarget {
namespace {

// A photo-like picture: smooth colour ramps plus a faint seeded texture, continuous everywhere.
Image photo(int w, int h, unsigned seed) {
  Image img(w, h, 3, SampleType::f32);
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> u(-0.04f, 0.04f);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      float* p = img.row<float>(y) + 3 * x;
      p[0] = 0.3f + 0.4f * x / w + 0.05f * std::sin(0.4f * y) + u(rng);
      p[1] = 0.5f + 0.2f * std::cos(0.15f * x + 0.1f * y) + u(rng);
      p[2] = 0.25f + 0.3f * y / h + u(rng);
    }
  return img;
}

Image right_half_mask(int w, int h) {
  Image m(w, h, 1, SampleType::u8);
  for (int y = 0; y < h; ++y)
    for (int x = w / 2; x < w; ++x) m.row<std::uint8_t>(y)[x] = 255;
  return m;
}

Image identity_map(int w, int h) {
  Image m(w, h, 2, SampleType::f32);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      m.row<float>(y)[2 * x] = static_cast<float>(x);
      m.row<float>(y)[2 * x + 1] = static_cast<float>(y);
    }
  return m;
}

// The seam case: the T half (x >= w/2) of `original` replaced by its own content shifted down 9
// rows, as a synthesis that copied well-matching texture from elsewhere might leave it next to the
// NT half. (Every patch of it exists in the original, as in a real synthesis result.)
Image broken_result(const Image& original) {
  Image r = original;
  const int w = r.width(), h = r.height();
  for (int y = 0; y < h; ++y)
    for (int x = w / 2; x < w; ++x)
      for (int k = 0; k < 3; ++k) r.row<float>(y)[3 * x + k] = original.row<float>((y + 9) % h)[3 * x + k];
  return r;
}

// Mean over rows and channels of |I(x+1) − I(x)| for column x.
double column_jump(const Image& img, int x) {
  double s = 0;
  for (int y = 0; y < img.height(); ++y)
    for (int k = 0; k < 3; ++k)
      s += std::abs(img.row<float>(y)[3 * (x + 1) + k] - img.row<float>(y)[3 * x + k]);
  return s / (3.0 * img.height());
}

// Every pixel outside the merge band is the result's, bit for bit, and the band changed some
// (more than 4 per row).
void expect_only_the_band_changed(const MergeResult& m, const Image& result) {
  const int w = result.width(), h = result.height();
  int changed = 0;
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      const bool same = std::memcmp(m.output.row<float>(y) + 3 * x, result.row<float>(y) + 3 * x, 12) == 0;
      if (m.band.row<std::uint8_t>(y)[x] == 0)
        ASSERT_TRUE(same) << "pixel (" << x << ", " << y << ") outside the band changed";
      else
        changed += !same;
    }
  EXPECT_GT(changed, h * 4);
}

double largest_jump(const Image& img, int x0, int x1) {
  double m = 0;
  for (int x = x0; x < x1; ++x) m = std::max(m, column_jump(img, x));
  return m;
}

TEST(Merge, BandIsTheBoundaryGrownFourPixelsBothWays) {
  const Image band = boundary_band(right_half_mask(64, 40), 4);
  for (int y = 0; y < 40; ++y)
    for (int x = 0; x < 64; ++x) {
      const bool expected = x >= 32 - 4 && x < 32 + 4;  // 4 NT columns and 4 T columns
      ASSERT_EQ(band.row<std::uint8_t>(y)[x] != 0, expected) << "(" << x << ", " << y << ")";
    }
  Image all(64, 40, 1, SampleType::u8);
  const Image none = boundary_band(all, 4);
  for (int y = 0; y < 40; ++y)
    for (int x = 0; x < 64; ++x) ASSERT_EQ(none.row<std::uint8_t>(y)[x], 0);
}

TEST(Merge, LowersTheDiscontinuityAtTheBoundary) {
  const int w = 96, h = 64;
  const Image original = photo(w, h, 1);
  const Image result = broken_result(original);
  auto cpu = make_cpu_backend(2);
  const MergeResult m = merge({original, result, right_half_mask(w, h), identity_map(w, h)}, {}, *cpu);
  // Across the boundary column itself, and the largest across any column near it (the band must
  // not just move the seam to its own edge).
  const double at_natural = column_jump(original, w / 2 - 1), at_before = column_jump(result, w / 2 - 1);
  const double at_after = column_jump(m.output, w / 2 - 1);
  const double natural = largest_jump(original, 40, 56);
  const double before = largest_jump(result, 40, 56);
  const double after = largest_jump(m.output, 40, 56);
  std::printf("jump across the boundary: original %.4f, broken %.4f, merged %.4f\n", at_natural, at_before,
              at_after);
  std::printf("largest jump near it:     original %.4f, broken %.4f, merged %.4f\n", natural, before, after);
  ASSERT_GT(at_before, 2 * at_natural);  // the case has a seam to fix
  EXPECT_LT(at_after, 0.5 * at_before);
  EXPECT_LT(after, 0.6 * before);
  ASSERT_EQ(m.synthesis.levels.size(), 1u);
  EXPECT_FALSE(m.synthesis.whole_image);
}

TEST(Merge, OnlyTheBandChanges) {
  const int w = 96, h = 64;
  const Image original = photo(w, h, 2);
  const Image result = broken_result(original);
  auto cpu = make_cpu_backend(2);
  const MergeResult m = merge({original, result, right_half_mask(w, h), identity_map(w, h)}, {}, *cpu);
  ASSERT_NO_FATAL_FAILURE(expect_only_the_band_changed(m, result));
}

TEST(Merge, LargePhotoBandFollowsTheLargePhotoRule) {
  // The band's one level runs at the working resolution (exhaustive_max_side 64: a 50x32 exemplar)
  // and two refinement levels with local windows bring it to 200x128: the band's search never
  // scans the whole full-resolution original. The seam is still fixed and only the band changes.
  const int w = 200, h = 128;
  const Image original = photo(w, h, 4);
  const Image result = broken_result(original);
  MergeOptions o;
  o.synthesis.exhaustive_max_side = 64;
  auto cpu = make_cpu_backend(2);
  const MergeResult m = merge({original, result, right_half_mask(w, h), identity_map(w, h)}, o, *cpu);
  ASSERT_EQ(m.synthesis.levels.size(), 3u);
  const int widths[] = {50, 100, 200};
  for (std::size_t l = 0; l < 3; ++l) {
    EXPECT_EQ(m.synthesis.levels[l].exemplar_width, widths[l]);
    EXPECT_EQ(m.synthesis.levels[l].refinement, l > 0);
    EXPECT_GT(m.synthesis.levels[l].sites, 0) << "level " << l;
  }
  ASSERT_NO_FATAL_FAILURE(expect_only_the_band_changed(m, result));
  const double at_before = column_jump(result, w / 2 - 1), at_after = column_jump(m.output, w / 2 - 1);
  const double before = largest_jump(result, w / 2 - 8, w / 2 + 8);
  const double after = largest_jump(m.output, w / 2 - 8, w / 2 + 8);
  std::printf("large-photo rule: jump across the boundary %.4f -> %.4f, largest near it %.4f -> %.4f\n",
              at_before, at_after, before, after);
  EXPECT_LT(at_after, 0.5 * at_before);
  EXPECT_LT(after, 0.6 * before);
}

TEST(Merge, NoBoundaryLeavesTheResultAsItIs) {
  const int w = 48, h = 32;
  const Image original = photo(w, h, 3);
  Image all(w, h, 1, SampleType::u8);
  for (int y = 0; y < h; ++y) std::fill_n(all.row<std::uint8_t>(y), w, 255);
  auto cpu = make_cpu_backend(1);
  const MergeResult m = merge({original, original, all, identity_map(w, h)}, {}, *cpu);
  EXPECT_TRUE(m.synthesis.levels.empty());
  ASSERT_EQ(m.output.size_bytes(), original.size_bytes());
  EXPECT_EQ(std::memcmp(m.output.data(), original.data(), original.size_bytes()), 0);
}

TEST(Merge, RejectsMismatchedInput) {
  const Image original = photo(48, 32, 4);
  auto cpu = make_cpu_backend(1);
  try {
    merge({original, original, right_half_mask(40, 32), identity_map(48, 32)}, {}, *cpu);
    ADD_FAILURE() << "no error";
  } catch (const Error& e) {
    EXPECT_EQ(e.kind(), ErrorKind::usage) << e.what();
  }
  MergeOptions bad;
  bad.band_radius = 65;
  EXPECT_THROW(merge({original, original, right_half_mask(48, 32), identity_map(48, 32)}, bad, *cpu), Error);
}

}  // namespace
}  // namespace retarget
