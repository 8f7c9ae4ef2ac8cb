// The Gabor bank: each filter answers most strongly to the grating of its own frequency and
// orientation, magnitudes have the documented scale, and per-patch statistics are exact.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <numbers>
#include <vector>

#include "retarget/error.hpp"
#include "retarget/gabor.hpp"
#include "retarget/image.hpp"

using retarget::GaborBank;
using retarget::Image;
using retarget::SampleType;

namespace {

// 0.5 + amplitude * cos(2 pi f (x cos t + y sin t)): a grating whose wave vector points along t.
Image grating(int size, float frequency, float theta, float amplitude) {
  Image img(size, size, 1, SampleType::f32);
  const double w = 2.0 * std::numbers::pi * frequency;
  for (int y = 0; y < size; ++y)
    for (int x = 0; x < size; ++x)
      img.row<float>(y)[x] =
          static_cast<float>(0.5 + amplitude * std::cos(w * (x * std::cos(theta) + y * std::sin(theta))));
  return img;
}

// Mean of a map over its central half (away from the borders' reflections).
double centre_mean(const Image& m) {
  double s = 0.0;
  int n = 0;
  for (int y = m.height() / 4; y < 3 * m.height() / 4; ++y)
    for (int x = m.width() / 4; x < 3 * m.width() / 4; ++x, ++n) s += m.row<float>(y)[x];
  return s / n;
}

}  // namespace

TEST(Gabor, DefaultBankIsFourOctavesBySixOrientations) {
  const GaborBank bank = retarget::make_gabor_bank();
  ASSERT_EQ(bank.size(), 24);
  EXPECT_FLOAT_EQ(bank.frequencies[0], 0.25f);
  EXPECT_FLOAT_EQ(bank.frequencies[3], 0.25f / 8.0f);
  EXPECT_NEAR(bank.orientations[1], std::numbers::pi / 6.0, 1e-6);
  EXPECT_EQ(bank.index(2, 3), 15);
  // One octave: sigma is about 0.56 wavelengths.
  EXPECT_NEAR(bank.sigma(0) * bank.frequencies[0], 0.562, 0.01);
}

TEST(Gabor, StrongestResponseFollowsGratingFrequencyAndOrientation) {
  const GaborBank bank = retarget::make_gabor_bank();
  for (int k = 0; k < 4; ++k) {
    for (int o = 0; o < 6; ++o) {
      const Image img = grating(256, bank.frequencies[k], bank.orientations[o], 0.4f);
      const std::vector<Image> r = retarget::gabor_responses(img, bank);
      ASSERT_EQ(r.size(), 24u);
      int best = -1;
      double best_v = -1.0;
      for (int i = 0; i < 24; ++i) {
        const double v = centre_mean(r[i]);
        if (v > best_v) best_v = v, best = i;
      }
      EXPECT_EQ(best, bank.index(k, o)) << "grating f=" << bank.frequencies[k] << " orientation " << o;
      // Documented scale: a matched sinusoid of amplitude a gives a magnitude of about a.
      EXPECT_NEAR(best_v, 0.4, 0.06) << "grating f=" << bank.frequencies[k] << " orientation " << o;
    }
  }
}

TEST(Gabor, OrientationBetweenFiltersPicksANeighbour) {
  // A grating at 45 degrees lies between the 30 and 60 degree filters: either may win, nothing else.
  const GaborBank bank = retarget::make_gabor_bank();
  const Image img = grating(256, bank.frequencies[1], static_cast<float>(std::numbers::pi / 4.0), 0.3f);
  const std::vector<Image> r = retarget::gabor_responses(img, bank);
  int best = 0;
  for (int i = 1; i < 24; ++i)
    if (centre_mean(r[i]) > centre_mean(r[best])) best = i;
  EXPECT_TRUE(best == bank.index(1, 1) || best == bank.index(1, 2)) << best;
}

TEST(Gabor, ConstantImageHasNoResponse) {
  // The filters are zero-mean, so flat areas (sky, walls) have no texture energy at any scale.
  Image flat(128, 96, 1, SampleType::f32);
  for (int y = 0; y < 96; ++y)
    for (int x = 0; x < 128; ++x) flat.row<float>(y)[x] = 0.8f;
  for (const Image& m : retarget::gabor_responses(flat, retarget::make_gabor_bank(4, 6, 0.25f, 2.5f)))
    for (int y = 0; y < 96; ++y)
      for (int x = 0; x < 128; ++x) ASSERT_LT(m.row<float>(y)[x], 1e-4f);
}

TEST(Gabor, PatchFeaturesAreMaskedMeansAndDeviations) {
  // Two patches (left/right halves) over two hand-made maps; the mask drops the first column.
  const int w = 6, h = 2;
  retarget::Superpixels sp;
  sp.labels = Image(w, h, 1, SampleType::u16);
  sp.count = 2;
  Image mask(w, h, 1, SampleType::u8);
  retarget::GaborResponses r;
  r.width = w;
  r.height = h;
  r.maps = {Image(w, h, 1, SampleType::f32), Image(w, h, 1, SampleType::f32)};
  r.octave = {0, 0};
  std::vector<Image>& maps = r.maps;
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      sp.labels.row<std::uint16_t>(y)[x] = x < 3 ? 0 : 1;
      mask.row<std::uint8_t>(y)[x] = x == 0 ? 0 : 255;
      maps[0].row<float>(y)[x] = static_cast<float>(x);
      maps[1].row<float>(y)[x] = static_cast<float>(y);
    }
  const retarget::PatchFeatures f = retarget::gabor_patch_features(r, sp, mask);
  ASSERT_EQ(f.dims, 4);
  EXPECT_EQ(f.pixels[0], 4);
  EXPECT_EQ(f.pixels[1], 6);
  EXPECT_FLOAT_EQ(f[0][0], 1.5f);  // mean of x over {1,2}
  EXPECT_FLOAT_EQ(f[0][2], 0.5f);  // standard deviation of {1,2}
  EXPECT_FLOAT_EQ(f[1][0], 4.0f);
  EXPECT_NEAR(f[1][2], std::sqrt(2.0f / 3.0f), 1e-6);
  EXPECT_FLOAT_EQ(f[1][1], 0.5f);  // mean of y
  EXPECT_FLOAT_EQ(f[1][3], 0.5f);  // standard deviation of y in {0,1}
}

TEST(Gabor, RejectsBadArguments) {
  EXPECT_THROW(retarget::make_gabor_bank(0), retarget::Error);
  EXPECT_THROW(retarget::make_gabor_bank(4, 17), retarget::Error);
  EXPECT_THROW(retarget::make_gabor_bank(4, 6, 0.6f), retarget::Error);
  EXPECT_THROW(retarget::gabor_responses(Image(8, 8, 3, SampleType::f32), retarget::make_gabor_bank()),
               retarget::Error);
  EXPECT_THROW(retarget::gabor_responses(Image(8, 8, 1, SampleType::u8), retarget::make_gabor_bank()),
               retarget::Error);
}
