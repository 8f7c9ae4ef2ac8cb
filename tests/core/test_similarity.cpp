// Bidirectional similarity: identical images score zero, a crop loses completeness but stays
// coherent, noise destroys coherence, and the PatchMatch search finds exact matches it should.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <random>

#include "retarget/error.hpp"
#include "retarget/similarity.hpp"
#include "support/images.hpp"

using retarget::Image;
using retarget::SampleType;

using retarget::test::crop;

namespace {

// Smooth colour blobs plus fine texture: distinctive patches everywhere.
Image test_image(int w, int h, std::uint32_t seed) {
  Image img(w, h, 3, SampleType::f32);
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> u(0.0f, 0.15f);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      float* p = img.row<float>(y) + 3 * x;
      p[0] = 0.4f + 0.4f * std::sin(x * 0.11f) + u(rng);
      p[1] = 0.4f + 0.4f * std::cos(y * 0.07f) + u(rng);
      p[2] = 0.5f + 0.3f * std::sin((x + y) * 0.05f);
    }
  return img;
}

}  // namespace

TEST(Similarity, IdenticalImagesScoreZero) {
  const Image a = test_image(120, 80, 1);
  const auto s = retarget::bidirectional_similarity(a, a);
  EXPECT_LT(s.coherence, 1e-4);
  EXPECT_LT(s.completeness, 1e-4);
}

TEST(Similarity, CropIsCoherentButIncomplete) {
  const Image a = test_image(160, 80, 2);
  const Image half = crop(a, 0, 0, 80, a.height());
  const auto s = retarget::bidirectional_similarity(a, half);
  EXPECT_LT(s.coherence, 1e-4);                        // every patch of the crop exists in the source
  EXPECT_GT(s.completeness, 20 * s.coherence + 1e-3);  // the other half's patches are gone
}

TEST(Similarity, NoiseIsIncoherent) {
  const Image a = test_image(120, 80, 3);
  Image noisy = a;
  std::mt19937 rng(7);
  std::normal_distribution<float> n(0.0f, 0.2f);
  for (int y = 0; y < noisy.height(); ++y)
    for (int i = 0; i < noisy.width() * 3; ++i) noisy.row<float>(y)[i] += n(rng);
  const auto clean = retarget::bidirectional_similarity(a, crop(a, 10, 0, 100, a.height()));
  const auto bad = retarget::bidirectional_similarity(a, crop(noisy, 10, 0, 100, noisy.height()));
  EXPECT_GT(bad.coherence, 10 * clean.coherence + 0.01);
}

TEST(Similarity, DeterministicForASeed) {
  const Image a = test_image(100, 70, 4);
  const Image b = test_image(60, 70, 5);
  const auto s1 = retarget::bidirectional_similarity(a, b);
  const auto s2 = retarget::bidirectional_similarity(a, b);
  EXPECT_EQ(s1.coherence, s2.coherence);
  EXPECT_EQ(s1.completeness, s2.completeness);
}

TEST(Similarity, RejectsTinyAndMismatchedImages) {
  const Image a = test_image(100, 70, 6);
  EXPECT_THROW(retarget::bidirectional_similarity(a, Image(4, 4, 3, SampleType::f32)), retarget::Error);
  EXPECT_THROW(retarget::bidirectional_similarity(a, Image(40, 40, 1, SampleType::f32)), retarget::Error);
}

// The coherence alone is the bidirectional similarity's coherence; its worst patches find a seam
// (a strip of noise across the crop) that barely moves the mean.
TEST(Similarity, CoherenceWorstPatchesFindASeam) {
  const Image a = test_image(160, 80, 8);
  const Image clean = crop(a, 20, 0, 100, a.height());
  const auto c = retarget::coherence(a, clean);
  EXPECT_EQ(c.mean, retarget::bidirectional_similarity(a, clean).coherence);
  EXPECT_GE(c.worst, c.mean);
  Image seam = clean;
  std::mt19937 rng(9);
  std::normal_distribution<float> n(0.0f, 0.3f);
  for (int y = 0; y < seam.height(); ++y)
    for (int x = 50; x < 52; ++x)
      for (int k = 0; k < 3; ++k) seam.row<float>(y)[3 * x + k] += n(rng);
  const auto s = retarget::coherence(a, seam);
  EXPECT_GT(s.worst, 10 * c.worst + 0.01);
  EXPECT_GT(s.worst, 2 * s.mean);
  EXPECT_THROW(retarget::coherence(a, Image(4, 4, 3, SampleType::f32)), retarget::Error);
}
