// Global saliency: both methods find a centred object on a plain background, the hierarchical one
// also in front of a texture, and the NT-area rule picks between them.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <random>
#include <vector>

#include "retarget/error.hpp"
#include "retarget/global_saliency.hpp"
#include "retarget/image.hpp"
#include "retarget/io.hpp"
#include "retarget/slic.hpp"
#include "support/samples.hpp"

using retarget::GlobalMethod;
using retarget::Image;
using retarget::SampleType;

namespace {

// A 320x240 RGB scene: a plain (slightly noisy) grey-beige background or the bundled grass, with a
// red-orange ellipse in the middle; `object` gets the ellipse's mask.
Image scene(bool textured_background, Image& object) {
  const int w = 320, h = 240;
  Image img(w, h, 3, SampleType::u8);
  object = Image(w, h, 1, SampleType::u8);
  std::mt19937 rng(7);
  std::normal_distribution<float> noise(0.0f, 3.0f);
  Image grass;
  if (textured_background) grass = retarget::load_photo(retarget::test::sample_path("grass.png")).pixels;
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      std::uint8_t* p = img.row<std::uint8_t>(y) + 3 * x;
      const double ex = (x - w / 2.0) / (w * 0.2), ey = (y - h / 2.0) / (h * 0.22);
      const bool in = ex * ex + ey * ey <= 1.0;
      object.row<std::uint8_t>(y)[x] = in ? 255 : 0;
      if (in) {
        p[0] = 210, p[1] = 70, p[2] = 40;
      } else if (textured_background) {
        // Greenish grass: the texture's grey tinted, as a meadow would be.
        const int g = grass.row<std::uint8_t>(y)[x * grass.channels()];
        p[0] = static_cast<std::uint8_t>(g * 0.6), p[1] = static_cast<std::uint8_t>(g),
        p[2] = static_cast<std::uint8_t>(g * 0.5);
      } else {
        const float n = noise(rng);
        p[0] = static_cast<std::uint8_t>(std::clamp(200.0f + n, 0.0f, 255.0f));
        p[1] = static_cast<std::uint8_t>(std::clamp(195.0f + n, 0.0f, 255.0f));
        p[2] = static_cast<std::uint8_t>(std::clamp(180.0f + n, 0.0f, 255.0f));
      }
    }
  return img;
}

// Area under the ROC curve of the map as a detector of the mask: the probability that a random
// object pixel scores above a random background pixel (ties count half), from 1024-bin histograms.
double auc(const Image& sal, const Image& mask) {
  std::vector<double> pos(1024, 0.0), neg(1024, 0.0);
  double np = 0.0, nn = 0.0;
  for (int y = 0; y < sal.height(); ++y)
    for (int x = 0; x < sal.width(); ++x) {
      const int b = std::clamp(static_cast<int>(sal.row<float>(y)[x] * 1023.0f + 0.5f), 0, 1023);
      if (mask.row<std::uint8_t>(y)[x])
        pos[static_cast<std::size_t>(b)] += 1.0, np += 1.0;
      else
        neg[static_cast<std::size_t>(b)] += 1.0, nn += 1.0;
    }
  double below = 0.0, a = 0.0;
  for (std::size_t b = 0; b < 1024; ++b) {
    a += pos[b] * (below + 0.5 * neg[b]);
    below += neg[b];
  }
  return a / (np * nn);
}

double mean_in(const Image& sal, const Image& mask, bool inside) {
  double s = 0.0;
  long n = 0;
  for (int y = 0; y < sal.height(); ++y)
    for (int x = 0; x < sal.width(); ++x)
      if ((mask.row<std::uint8_t>(y)[x] != 0) == inside) s += sal.row<float>(y)[x], ++n;
  return s / n;
}

// A mask whose first `t_pixels` pixels in scan order are T.
Image tmask_with(int w, int h, long t_pixels) {
  Image m(w, h, 1, SampleType::u8);
  for (long i = 0; i < t_pixels; ++i) m.row<std::uint8_t>(static_cast<int>(i / w))[i % w] = 255;
  return m;
}

void expect_object_found(const Image& sal, const Image& object) {
  ASSERT_EQ(sal.type(), SampleType::f32);
  const double a = auc(sal, object), in = mean_in(sal, object, true), out = mean_in(sal, object, false);
  EXPECT_GE(a, 0.9);
  EXPECT_GT(in, 3.0 * out) << "object " << in << " background " << out;
}

}  // namespace

TEST(GlobalSaliency, ManifoldRankingFindsACentredObject) {
  Image object;
  const Image img = scene(false, object);
  retarget::SlicOptions so;
  so.superpixels = 300;
  const Image sal = retarget::manifold_ranking_saliency(img, retarget::slic(img, so));
  expect_object_found(sal, object);
}

TEST(GlobalSaliency, HierarchicalFindsACentredObject) {
  Image object;
  const Image img = scene(false, object);
  std::vector<retarget::Superpixels> layers;
  for (int m : {1000, 500, 100}) {
    retarget::SlicOptions so;
    so.superpixels = m;
    layers.push_back(retarget::slic(img, so));
  }
  const Image sal = retarget::hierarchical_saliency(img, {&layers[0], &layers[1], &layers[2]});
  expect_object_found(sal, object);
}

TEST(GlobalSaliency, HierarchicalFindsAnObjectInFrontOfTexture) {
  // The case it is chosen for: a textured background covering most of the picture.
  Image object;
  const Image img = scene(true, object);
  Image tmask(img.width(), img.height(), 1, SampleType::u8);
  for (int y = 0; y < img.height(); ++y)
    for (int x = 0; x < img.width(); ++x)
      tmask.row<std::uint8_t>(y)[x] = object.row<std::uint8_t>(y)[x] ? 0 : 255;
  GlobalMethod used = GlobalMethod::manifold_ranking;
  const Image sal = retarget::global_saliency(img, tmask, {}, &used);
  EXPECT_EQ(used, GlobalMethod::hierarchical);
  expect_object_found(sal, object);
}

TEST(GlobalSaliency, WholeStageFindsTheObjectWithEitherMethod) {
  Image object;
  const Image img = scene(false, object);
  for (GlobalMethod m : {GlobalMethod::manifold_ranking, GlobalMethod::hierarchical}) {
    retarget::GlobalSaliencyOptions o;
    o.force = true;
    o.forced = m;
    GlobalMethod used =
        m == GlobalMethod::hierarchical ? GlobalMethod::manifold_ranking : GlobalMethod::hierarchical;
    const Image sal = retarget::global_saliency(img, Image(), o, &used);
    EXPECT_EQ(used, m);
    expect_object_found(sal, object);
    float lo = 1.0f, hi = 0.0f;
    for (int y = 0; y < sal.height(); ++y)
      for (int x = 0; x < sal.width(); ++x)
        lo = std::min(lo, sal.row<float>(y)[x]), hi = std::max(hi, sal.row<float>(y)[x]);
    EXPECT_GE(lo, 0.0f);
    EXPECT_LE(hi, 1.0f);
  }
}

TEST(GlobalSaliency, RankingWhenNTCoversAtLeast30Percent) {
  const int w = 100, h = 50;  // 5000 pixels
  EXPECT_EQ(retarget::choose_global_method(tmask_with(w, h, 3450)),
            GlobalMethod::manifold_ranking);  // NT 31%
  EXPECT_EQ(retarget::choose_global_method(tmask_with(w, h, 3500)),
            GlobalMethod::manifold_ranking);                                                      // NT 30%
  EXPECT_EQ(retarget::choose_global_method(tmask_with(w, h, 3550)), GlobalMethod::hierarchical);  // NT 29%
  EXPECT_EQ(retarget::choose_global_method(tmask_with(w, h, 5000)), GlobalMethod::hierarchical);  // all T
  EXPECT_EQ(retarget::choose_global_method(Image()), GlobalMethod::manifold_ranking);  // no mask: all NT
  // The rule is what global_saliency records.
  Image object;
  const Image img = scene(false, object);
  GlobalMethod used = GlobalMethod::hierarchical;
  retarget::global_saliency(img, tmask_with(img.width(), img.height(), 0), {}, &used);
  EXPECT_EQ(used, GlobalMethod::manifold_ranking);
  retarget::global_saliency(img, tmask_with(img.width(), img.height(), 320L * 240 * 8 / 10), {}, &used);
  EXPECT_EQ(used, GlobalMethod::hierarchical);
}

TEST(GlobalSaliency, RejectsBadInput) {
  const Image img(40, 30, 3, SampleType::u8);
  EXPECT_THROW(retarget::global_saliency(Image(), Image()), retarget::Error);
  EXPECT_THROW(retarget::global_saliency(img, Image(40, 31, 1, SampleType::u8)), retarget::Error);
  EXPECT_THROW(retarget::choose_global_method(Image(4, 4, 1, SampleType::f32)), retarget::Error);
  retarget::Superpixels one;
  one.labels = Image(40, 30, 1, SampleType::u16);
  one.count = 1;
  EXPECT_THROW(retarget::manifold_ranking_saliency(img, one), retarget::Error);
  EXPECT_THROW(retarget::hierarchical_saliency(img, {}), retarget::Error);
  retarget::Superpixels wrong;
  wrong.labels = Image(41, 30, 1, SampleType::u16);
  wrong.count = 2;
  EXPECT_THROW(retarget::hierarchical_saliency(img, {&wrong}), retarget::Error);
}
