// Coarse-to-fine seams (find_seams above SeamOptions::exact_max_side): connected seams of exactly
// the asked count, nearly as cheap as the exact search's on a photo, and the exact search's rules
// for protected, rigid and discarded pixels; cancellation.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <random>
#include <stop_token>
#include <vector>

#include "retarget/error.hpp"
#include "retarget/seam_carving.hpp"
#include "seam_kernels.hpp"
#include "support/images.hpp"
#include "support/samples.hpp"

using retarget::Error;
using retarget::ErrorKind;
using retarget::Image;
using retarget::SampleType;
using retarget::Seam;
using retarget::SeamOptions;

using retarget::test::noise_f32;

namespace {

SeamOptions coarse(int side) {
  SeamOptions o;
  o.exact_max_side = side;
  return o;
}

void expect_connected(const std::vector<Seam>& seams, int w, int h) {
  for (std::size_t i = 0; i < seams.size(); ++i) {
    ASSERT_EQ(seams[i].size(), static_cast<std::size_t>(h));
    for (int y = 0; y < h; ++y) {
      ASSERT_GE(seams[i][y], 0) << "seam " << i << " row " << y;
      ASSERT_LT(seams[i][y], w - static_cast<int>(i)) << "seam " << i << " row " << y;
      if (y > 0) {
        ASSERT_LE(std::abs(seams[i][y] - seams[i][y - 1]), 1) << "seam " << i << " row " << y;
      }
    }
  }
}

// Σ of `values` over the source pixels the seams remove.
double removed_sum(const std::vector<Seam>& seams, const Image& values) {
  double sum = 0.0;
  for (const Seam& s : retarget::seams_in_source(seams, values.width()))
    for (int y = 0; y < values.height(); ++y) sum += values.row<float>(y)[s[y]];
  return sum;
}

// The luminance gradient magnitude of a photo, scaled into [0.01, 0.99]: significance that keeps
// seams off edges.
Image gradient_significance(const Image& grey) {
  const int w = grey.width(), h = grey.height();
  Image g(w, h, 1, SampleType::f32);
  float top = 0.0f;
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      const auto at = [&](int xx, int yy) {
        return grey.row<float>(std::clamp(yy, 0, h - 1))[std::clamp(xx, 0, w - 1) * grey.channels()];
      };
      const float v = std::hypot(at(x + 1, y) - at(x - 1, y), at(x, y + 1) - at(x, y - 1));
      g.row<float>(y)[x] = v;
      top = std::max(top, v);
    }
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) g.row<float>(y)[x] = 0.01f + 0.98f * g.row<float>(y)[x] / top;
  return g;
}

}  // namespace

TEST(SeamRefinement, SeamsAreConnectedForEveryCount) {
  const int w = 300, h = 200;
  const Image img = noise_f32(w, h, 3);
  const Image sig = noise_f32(w, h, 4, 0.05f, 0.95f);
  for (const int count : {1, 37, 150, 299, 300}) {
    SCOPED_TRACE(count);
    const auto seams = retarget::find_seams(img, sig, count, coarse(64));
    ASSERT_EQ(static_cast<int>(seams.size()), count);
    expect_connected(seams, w, h);
    if (count < w) {
      EXPECT_EQ(retarget::remove_seams(img, seams).width(), w - count);
    }
  }
}

// On a real photo, with its gradient as significance, the corridors cost little more than the
// exact search and far less than removing evenly spread straight columns.
TEST(SeamRefinement, NearlyAsCheapAsTheExactSearchOnAPhoto) {
  const Image photo =
      retarget::convert(retarget::test::sample_at_width("coffee.jpg", 500).pixels, SampleType::f32);
  const Image sig = gradient_significance(photo);
  const int w = photo.width(), h = photo.height(), count = 150;
  const auto exact = retarget::find_seams(photo, sig, count, coarse(0));
  const auto refined = retarget::find_seams(photo, sig, count, coarse(128));
  expect_connected(refined, w, h);
  std::vector<Seam> straight;
  for (int i = 0; i < count; ++i) straight.emplace_back(h, i * (w - count) / count);
  const double e_exact = removed_sum(exact, sig), e_refined = removed_sum(refined, sig),
               e_straight = removed_sum(straight, sig);
  EXPECT_LE(e_refined, 1.25 * e_exact) << "exact " << e_exact << ", straight " << e_straight;
  EXPECT_LE(e_refined, 0.6 * e_straight) << "exact " << e_exact;
}

TEST(SeamRefinement, NeverCrossesAProtectedDiscWhileAnotherPathExists) {
  const int w = 240, h = 160;
  const Image img = noise_f32(w, h, 21);
  Image sig = noise_f32(w, h, 22, 0.004f, 0.05f);  // low significance: the disc would attract seams
  Image disc(w, h, 1, SampleType::f32);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x)
      if ((x - 120) * (x - 120) + (y - 80) * (y - 80) <= 40 * 40) {
        sig.row<float>(y)[x] = 1.0f;
        disc.row<float>(y)[x] = 1.0f;
      }
  // 159 columns never meet the disc.
  const auto seams = retarget::find_seams(img, sig, 120, coarse(60));
  expect_connected(seams, w, h);
  EXPECT_EQ(removed_sum(seams, disc), 0.0);
}

// Rigid pixels rank above protected ones here too: with a protected bar across every column, the
// seams cross the bar and never the rigid block.
TEST(SeamRefinement, CrossesProtectedPixelsBeforeRigidOnes) {
  const int w = 160, h = 120;
  const Image img = noise_f32(w, h, 51);
  Image sig = noise_f32(w, h, 52, 0.01f, 0.5f);
  Image rigid(w, h, 1, SampleType::f32);
  for (int y = 20; y < 100; ++y)
    for (int x = 0; x < w; ++x) sig.row<float>(y)[x] = 1.0f;
  for (int y = 48; y < 56; ++y)
    for (int x = 40; x < 120; ++x) {
      sig.row<float>(y)[x] = retarget::kRigidSignificance;
      rigid.row<float>(y)[x] = 1.0f;
    }
  const auto seams = retarget::find_seams(img, sig, 60, coarse(40));  // 80 columns miss the block
  expect_connected(seams, w, h);
  EXPECT_EQ(removed_sum(seams, rigid), 0.0);
}

TEST(SeamRefinement, DiscardedStripeVanishesFirst) {
  const int w = 200, h = 120, x0 = 80, stripe = 24;
  const Image img = noise_f32(w, h, 41);
  Image sig = noise_f32(w, h, 42, 0.2f, 0.9f);
  Image in_stripe(w, h, 1, SampleType::f32);
  for (int y = 0; y < h; ++y)
    for (int x = x0; x < x0 + stripe; ++x) {
      sig.row<float>(y)[x] = 0.0f;
      in_stripe.row<float>(y)[x] = 1.0f;
    }
  const auto seams = retarget::find_seams(img, sig, stripe, coarse(50));
  expect_connected(seams, w, h);
  EXPECT_EQ(removed_sum(seams, in_stripe), static_cast<double>(stripe) * h);
}

// Random sizes, counts and significance with blocks of protected, rigid and discarded pixels: every
// seam stays connected and inside the image, whatever the corridors run into.
TEST(SeamRefinement, ReservedBlocksNeverBreakASeam) {
  std::mt19937 rng(77);
  for (int trial = 0; trial < 40; ++trial) {
    const int w = 40 + static_cast<int>(rng() % 200), h = 30 + static_cast<int>(rng() % 150);
    SCOPED_TRACE(::testing::Message() << "trial " << trial << ": " << w << "x" << h);
    Image sig = noise_f32(w, h, 1000 + trial, 0.01f, 0.99f);
    for (int b = 0; b < 6; ++b) {
      const int bw = 1 + static_cast<int>(rng() % (w / 2)), bh = 1 + static_cast<int>(rng() % h);
      const int x0 = static_cast<int>(rng() % (w - bw + 1)), y0 = static_cast<int>(rng() % (h - bh + 1));
      const float v = std::array<float, 3>{0.0f, 1.0f, retarget::kRigidSignificance}[rng() % 3];
      for (int y = y0; y < y0 + bh; ++y)
        for (int x = x0; x < x0 + bw; ++x) sig.row<float>(y)[x] = v;
    }
    const int count = 1 + static_cast<int>(rng() % w);
    const int side = 8 + static_cast<int>(rng() % (std::max(w, h) - 8));
    const auto seams = retarget::find_seams(noise_f32(w, h, trial), sig, count, coarse(side));
    ASSERT_EQ(static_cast<int>(seams.size()), count);
    expect_connected(seams, w, h);
  }
}

TEST(SeamRefinement, HonoursCancellationBetweenSeams) {
  const Image img = noise_f32(400, 300, 2);
  const Image sig = noise_f32(400, 300, 5, 0.1f, 0.9f);
  std::stop_source stop;
  double last = 0.0;
  const retarget::JobControl job{stop.get_token(), [&](const retarget::Progress& p) {
                                   EXPECT_EQ(p.stage, "seams");
                                   EXPECT_GE(p.fraction, last);
                                   last = p.fraction;
                                   if (p.fraction >= 0.5) stop.request_stop();
                                 }};
  try {
    retarget::find_seams(img, sig, 200, coarse(100), job);
    FAIL();
  } catch (const Error& e) {
    EXPECT_EQ(e.kind(), ErrorKind::cancelled);
  }
  EXPECT_GE(last, 0.5);
  EXPECT_LT(last, 0.6);
}

// Seams following a reduced copy's seams (the editor's proxy plan carried to full size) stay in the
// corridors of those seams: straight coarse seams at columns 10 and 30 of a 50-px copy give
// full-resolution seams within a few pixels of columns 40 and 120 of the 200-px image.
TEST(SeamRefinement, GuidedSeamsFollowTheCopysSeams) {
  const int w = 200, h = 120;
  const Image img = noise_f32(w, h, 8);
  const Image sig = noise_f32(w, h, 9, 0.2f, 0.8f);
  // Sequential on the copy: column 30 first, then column 10 (still 10 after the first removal).
  const std::vector<Seam> coarse = {Seam(30, 30), Seam(30, 10)};
  const auto seams = retarget::detail::guided_seams(img, sig, 8, coarse, 50, {}, {});
  ASSERT_EQ(seams.size(), 8u);
  expect_connected(seams, w, h);
  const auto source = retarget::seams_in_source(seams, w);
  for (std::size_t i = 0; i < source.size(); ++i) {
    const int centre = i < 4 ? 122 : 42;  // the footprints: columns 120..123 and 40..43
    for (int y = 0; y < h; ++y) EXPECT_LE(std::abs(source[i][y] - centre), 8) << "seam " << i << " row " << y;
  }
  EXPECT_THROW(retarget::detail::guided_seams(img, sig, 8, coarse, 500, {}, {}), Error);
}
