// Texture saliency (a different texture inserted into a uniform one is found) and the combination
// of texture and global saliency into one significance map (balance rule and reserved range).
#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <numbers>
#include <random>
#include <stop_token>
#include <string>
#include <vector>

#include "retarget/error.hpp"
#include "retarget/image.hpp"
#include "retarget/io.hpp"
#include "retarget/saliency.hpp"
#include "support/cpu_time.hpp"
#include "support/images.hpp"
#include "support/samples.hpp"

using retarget::Image;
using retarget::SampleType;

using retarget::test::paste;

namespace {

struct Rect {
  int x, y, w, h;
  bool contains(int px, int py) const { return px >= x && px < x + w && py >= y && py < y + h; }
};

Image full_mask(int w, int h) {
  Image m(w, h, 1, SampleType::u8);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) m.row<std::uint8_t>(y)[x] = 255;
  return m;
}

Image load_grey(const std::filesystem::path& path) {
  Image px = retarget::load_photo(path).pixels;
  if (px.channels() >= 3) {  // the tests want one grey texture: average the colour channels
    Image g(px.width(), px.height(), 1, SampleType::u8);
    for (int y = 0; y < px.height(); ++y)
      for (int x = 0; x < px.width(); ++x) {
        const std::uint8_t* p = px.row<std::uint8_t>(y) + x * px.channels();
        g.row<std::uint8_t>(y)[x] = static_cast<std::uint8_t>((p[0] + p[1] + p[2] + 1) / 3);
      }
    return g;
  }
  return px;
}

// A grey grating of the given period and angle, with the mean and contrast of `like` (so only
// its texture differs, not its brightness).
Image stripes_like(const Image& like, int w, int h, double period, double angle) {
  double sum = 0.0, sq = 0.0;
  const int n = like.width() * like.height();
  for (int y = 0; y < like.height(); ++y)
    for (int x = 0; x < like.width(); ++x) {
      const double v = like.row<std::uint8_t>(y)[x];
      sum += v, sq += v * v;
    }
  const double mean = sum / n, sd = std::sqrt(std::max(0.0, sq / n - mean * mean));
  Image s(w, h, 1, SampleType::u8);
  const double c = std::cos(angle), sn = std::sin(angle);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      const double v =
          mean + std::sqrt(2.0) * sd * std::sin(2.0 * std::numbers::pi * (x * c + y * sn) / period);
      s.row<std::uint8_t>(y)[x] = static_cast<std::uint8_t>(std::clamp(v, 0.0, 255.0));
    }
  return s;
}

struct Contrast {
  double inside = 0.0, outside = 0.0;
  double ratio() const { return inside / outside; }
};

Contrast contrast(const Image& sal, const Rect& r) {
  double si = 0.0, so = 0.0;
  long ni = 0, no = 0;
  for (int y = 0; y < sal.height(); ++y)
    for (int x = 0; x < sal.width(); ++x) {
      const double v = sal.row<float>(y)[x];
      if (r.contains(x, y))
        si += v, ++ni;
      else
        so += v, ++no;
    }
  return {si / ni, so / no};
}

// True when no other window of r's size on a grid of r-sized steps has a higher mean than r.
bool highest_window(const Image& sal, const Rect& r) {
  const double own = contrast(sal, r).inside;
  for (int y = 0; y + r.h <= sal.height(); y += r.h / 2)
    for (int x = 0; x + r.w <= sal.width(); x += r.w / 2) {
      const Rect o{x, y, r.w, r.h};
      const bool overlaps = std::abs(o.x - r.x) < r.w && std::abs(o.y - r.y) < r.h;
      if (!overlaps && contrast(sal, o).inside > own) return false;
    }
  return true;
}

const std::filesystem::path kGrass = retarget::test::sample_path("grass.png");

}  // namespace

// The inserted patches are off-centre, where the paper's centre prior (lambda = 9) gives them no
// advantage over the average pixel (exp(-9 * 0.125) = 0.32 against a mean of 0.33), so only
// their uniqueness can lift them: with the defaults they must stand out by more than 1.5x, and
// the uniqueness alone (lambda = 0) must rank them above every other window of their size.
void expect_found(const Image& img, const Rect& patch) {
  const Image mask = full_mask(img.width(), img.height());
  const Contrast c = contrast(retarget::texture_saliency(img, mask), patch);
  EXPECT_GT(c.ratio(), 1.5) << "patch " << c.inside << " rest " << c.outside;
  retarget::TextureSaliencyOptions no_prior;
  no_prior.lambda = 0.0f;
  EXPECT_TRUE(highest_window(retarget::texture_saliency(img, mask, no_prior), patch));
}

TEST(Saliency, InsertedStripesInGrassRankHighest) {
  // A grating with the grass's mean and contrast: only its texture differs.
  Image grass = load_grey(kGrass);
  ASSERT_EQ(grass.width(), 500);
  const Rect patch{75, 75, 100, 100};
  Image img = grass;
  paste(img, stripes_like(grass, patch.w, patch.h, 9.0, std::numbers::pi / 4.0), patch.x, patch.y);
  expect_found(img, patch);
  // Control: without the insert the same place is not special.
  const Contrast ctl = contrast(retarget::texture_saliency(grass, full_mask(500, 500)), patch);
  EXPECT_LT(ctl.ratio(), 1.2) << "patch " << ctl.inside << " rest " << ctl.outside;
}

TEST(Saliency, InsertedOrientedGrassRanksHighest) {
  // The same grass stretched 4x vertically: its blades all stand upright, a differently oriented
  // texture of the same brightness.
  Image grass = load_grey(kGrass);
  const Rect patch{75, 75, 100, 100};
  Image crop(patch.w, patch.h, 1, SampleType::u8);
  for (int y = 0; y < patch.h; ++y)
    for (int x = 0; x < patch.w; ++x) {
      const int y0 = 300 + y / 4, f = y % 4;  // linear between rows, so no blocks appear
      crop.row<std::uint8_t>(y)[x] =
          static_cast<std::uint8_t>(((4 - f) * grass.row<std::uint8_t>(y0)[200 + x] +
                                     f * grass.row<std::uint8_t>(y0 + 1)[200 + x] + 2) /
                                    4);
    }
  Image img = grass;
  paste(img, crop, patch.x, patch.y);
  expect_found(img, patch);
}

TEST(Saliency, InsertedTextureInSharedPhotosRanksHighest) {
  // Gravel in a brick wall (both pure textures of the shared evaluation set); skipped without it.
  const std::filesystem::path dir = std::filesystem::path(RETARGET_SHARED_DATA_DIR) / "photos" / "small";
  if (!std::filesystem::exists(dir / "brick_skimage.png") ||
      !std::filesystem::exists(dir / "gravel_skimage.png"))
    GTEST_SKIP() << "shared photos not found in " << dir;
  Image brick = load_grey(dir / "brick_skimage.png");
  const Image gravel = load_grey(dir / "gravel_skimage.png");
  const Rect patch{brick.width() / 6, brick.height() / 6, brick.width() / 5, brick.height() / 5};
  Image crop(patch.w, patch.h, 1, SampleType::u8);
  for (int y = 0; y < patch.h; ++y)
    for (int x = 0; x < patch.w; ++x) crop.row<std::uint8_t>(y)[x] = gravel.row<std::uint8_t>(y)[x];
  paste(brick, crop, patch.x, patch.y);
  expect_found(brick, patch);
}

TEST(Saliency, ScoresOnlyTheTRegion) {
  Image grass = load_grey(kGrass);
  Image mask(grass.width(), grass.height(), 1, SampleType::u8);
  for (int y = 0; y < mask.height(); ++y)
    for (int x = 0; x < mask.width(); ++x) mask.row<std::uint8_t>(y)[x] = x >= 200 ? 255 : 0;
  const Image sal = retarget::texture_saliency(grass, mask);
  ASSERT_EQ(sal.width(), grass.width());
  ASSERT_EQ(sal.type(), SampleType::f32);
  float lo = 1.0f, hi = 0.0f;
  for (int y = 0; y < sal.height(); ++y)
    for (int x = 0; x < sal.width(); ++x) {
      const float v = sal.row<float>(y)[x];
      if (x < 200) {
        ASSERT_EQ(v, 0.0f) << x << "," << y;
      } else {
        lo = std::min(lo, v), hi = std::max(hi, v);
      }
    }
  EXPECT_FLOAT_EQ(lo, 0.0f);  // rescaled to [0,1] over the T-region
  EXPECT_FLOAT_EQ(hi, 1.0f);
}

TEST(Saliency, EmptyTRegionGivesZeros) {
  const Image grass = load_grey(kGrass);
  const Image sal =
      retarget::texture_saliency(grass, Image(grass.width(), grass.height(), 1, SampleType::u8));
  for (int y = 0; y < sal.height(); ++y)
    for (int x = 0; x < sal.width(); ++x) ASSERT_EQ(sal.row<float>(y)[x], 0.0f);
}

TEST(Saliency, SharedSuperpixelsGiveTheSameMap) {
  const Image grass = load_grey(kGrass);
  const Image mask = full_mask(grass.width(), grass.height());
  const retarget::SuperpixelSet set = retarget::make_superpixel_set(grass, {100, 500, 1000});
  const Image a = retarget::texture_saliency(grass, mask, set);
  const Image b = retarget::texture_saliency(grass, mask);
  for (int y = 0; y < a.height(); ++y)
    for (int x = 0; x < a.width(); ++x) ASSERT_EQ(a.row<float>(y)[x], b.row<float>(y)[x]);
}

TEST(Saliency, StopsWhenCancelled) {
  const Image grass = load_grey(kGrass);
  std::stop_source stop;
  stop.request_stop();
  retarget::JobControl job;
  job.stop = stop.get_token();
  const double cpu0 = retarget::test::process_cpu_ms();
  try {
    retarget::saliency_significance(grass, full_mask(grass.width(), grass.height()), {}, job);
    FAIL() << "a cancelled job ran to the end";
  } catch (const retarget::Error& e) {
    EXPECT_EQ(e.kind(), retarget::ErrorKind::cancelled);
  }
  // Promptly: the stop is seen before any SLIC run starts (processor time, which load does not
  // inflate; one SLIC run costs several times this).
  EXPECT_LT(retarget::test::process_cpu_ms() - cpu0, 100.0);
}

TEST(Saliency, RejectsBadInput) {
  const Image img(32, 32, 3, SampleType::u8);
  EXPECT_THROW(retarget::texture_saliency(Image(), Image()), retarget::Error);
  EXPECT_THROW(retarget::texture_saliency(img, Image(31, 32, 1, SampleType::u8)), retarget::Error);
  EXPECT_THROW(retarget::texture_saliency(img, Image(32, 32, 1, SampleType::f32)), retarget::Error);
  retarget::TextureSaliencyOptions o;
  o.scales = {};
  EXPECT_THROW(retarget::texture_saliency(img, full_mask(32, 32), o), retarget::Error);
  try {
    retarget::texture_saliency(img, full_mask(32, 32), retarget::SuperpixelSet{});
    FAIL() << "missing super-pixels accepted";
  } catch (const retarget::Error& e) {
    EXPECT_EQ(e.kind(), retarget::ErrorKind::usage);
    EXPECT_EQ(std::string(e.what()).find('\n'), std::string::npos);
  }
}

// --- Combination -----------------------------------------------------------------------------

namespace {

// A left-T / right-NT mask with `t_columns` T columns.
Image split_mask(int w, int h, int t_columns) {
  Image m(w, h, 1, SampleType::u8);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) m.row<std::uint8_t>(y)[x] = x < t_columns ? 255 : 0;
  return m;
}

Image random_map(int w, int h, unsigned seed, float lo, float hi) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> u(lo, hi);
  Image m(w, h, 1, SampleType::f32);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) m.row<float>(y)[x] = u(rng);
  return m;
}

// Undoes the final affine map into [1/255, 254/255].
double unmap(float v) {
  return (v - 1.0 / 255.0) * 255.0 / 253.0;
}

}  // namespace

TEST(SaliencyCombine, BalancesTAgainstNTByArea) {
  const int w = 200, h = 50;
  const retarget::CombineOptions opt;  // rho = 0.5 + 0.5 a_T
  for (int t_cols : {50, 100, 150}) {
    const Image mask = split_mask(w, h, t_cols);
    const Image tex = random_map(w, h, 1, 0.0f, 0.6f);   // mean 0.3: k = rho <= 1/0.6, not capped
    const Image glob = random_map(w, h, 2, 0.1f, 0.5f);  // mean 0.3
    const Image sig = retarget::combine_significance(tex, glob, mask, opt);
    double st = 0.0, snt = 0.0;
    for (int y = 0; y < h; ++y)
      for (int x = 0; x < w; ++x) (x < t_cols ? st : snt) += unmap(sig.row<float>(y)[x]);
    const double a_t = static_cast<double>(t_cols) / w;
    const double rho = 0.5 + 0.5 * a_t;
    const double ratio = (st / (t_cols * h)) / (snt / ((w - t_cols) * h));
    EXPECT_NEAR(ratio, rho, 1e-3) << "a_T = " << a_t;
  }
}

TEST(SaliencyCombine, NearlyEmptyGlobalMapDoesNotFlattenTexture) {
  const int w = 100, h = 20;
  const Image mask = split_mask(w, h, 50);
  const Image tex = random_map(w, h, 6, 0.0f, 0.6f);
  const Image glob = random_map(w, h, 7, 0.0f, 0.002f);  // manifold ranking on a plain background
  const Image sig = retarget::combine_significance(tex, glob, mask);
  double st = 0.0;
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < 50; ++x) st += unmap(sig.row<float>(y)[x]);
  // rho = 0.75 at a_T = 0.5, against the 0.1 floor of the NT reference.
  EXPECT_NEAR(st / (50 * h), 0.75 * 0.1, 1e-3);
}

TEST(SaliencyCombine, KeepsNTAndTheOrderOfT) {
  const int w = 64, h = 32;
  const Image mask = split_mask(w, h, 32);
  const Image tex = random_map(w, h, 3, 0.0f, 1.0f);
  const Image glob = random_map(w, h, 4, 0.0f, 1.0f);
  const Image sig = retarget::combine_significance(tex, glob, mask);
  double k = -1.0;
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      const double v = unmap(sig.row<float>(y)[x]);
      if (x >= 32) {
        ASSERT_NEAR(v, glob.row<float>(y)[x], 1e-6);  // NT: the global map as it is
      } else if (tex.row<float>(y)[x] > 0.01f) {
        const double kk = v / tex.row<float>(y)[x];  // T: one common scale factor
        if (k < 0.0) k = kk;
        ASSERT_NEAR(kk, k, 1e-4);
      }
    }
  EXPECT_GT(k, 0.0);
  EXPECT_LE(k, 1.0 + 1e-6);  // texture max is ~1: capped so that T stays <= 1
}

TEST(SaliencyCombine, StaysInsideTheReservedRange) {
  const int w = 40, h = 20;
  Image tex(w, h, 1, SampleType::f32), glob(w, h, 1, SampleType::f32);
  const float specials[] = {0.0f, 1.0f, -3.0f, 7.0f, std::nanf(""), 0.5f};
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      tex.row<float>(y)[x] = specials[(x + y) % 6];
      glob.row<float>(y)[x] = specials[(x + 2 * y) % 6];
    }
  for (int t_cols : {0, 13, 40}) {
    const Image sig = retarget::combine_significance(tex, glob, split_mask(w, h, t_cols));
    float lo = 1.0f, hi = 0.0f;
    for (int y = 0; y < h; ++y)
      for (int x = 0; x < w; ++x) {
        const float v = sig.row<float>(y)[x];
        ASSERT_FALSE(std::isnan(v));
        lo = std::min(lo, v), hi = std::max(hi, v);
      }
    EXPECT_GE(lo, 1.0f / 255.0f);
    EXPECT_LE(hi, 254.0f / 255.0f);
    EXPECT_NEAR(hi, 254.0f / 255.0f, 1e-6);  // the full automatic range is used
  }
}

TEST(SaliencyCombine, RejectsMismatchedInput) {
  const Image m = split_mask(8, 8, 4), a = random_map(8, 8, 5, 0.0f, 1.0f);
  EXPECT_THROW(retarget::combine_significance(random_map(7, 8, 5, 0.0f, 1.0f), a, m), retarget::Error);
  EXPECT_THROW(retarget::combine_significance(a, Image(8, 8, 1, SampleType::u8), m), retarget::Error);
  EXPECT_THROW(retarget::combine_significance(a, a, Image(8, 8, 1, SampleType::f32)), retarget::Error);
}

TEST(SaliencyCombine, WholeStageOnAPhoto) {
  // End to end on a bundled photo: a right-half T-mask (NT = 50% -> manifold ranking).
  const Image photo = retarget::load_photo(retarget::test::sample_path("coffee.jpg")).pixels;
  const Image mask = split_mask(photo.width(), photo.height(), photo.width() / 2);
  int reports = 0;
  retarget::JobControl job;
  job.on_progress = [&](const retarget::Progress& p) {
    EXPECT_EQ(p.stage, "significance");
    ++reports;
  };
  const retarget::SaliencyResult r = retarget::saliency_significance(photo, mask, {}, job);
  EXPECT_EQ(r.method, retarget::GlobalMethod::manifold_ranking);
  EXPECT_GT(reports, 2);
  ASSERT_EQ(r.significance.width(), photo.width());
  for (int y = 0; y < photo.height(); ++y)
    for (int x = 0; x < photo.width(); ++x) {
      const float v = r.significance.row<float>(y)[x];
      ASSERT_GE(v, 1.0f / 255.0f);
      ASSERT_LE(v, 254.0f / 255.0f);
    }
}
