// Tests of T-region detection: the reliability R, the iterative threshold, the super-pixel vote,
// the graph cut, and the whole detection on composites (a real texture pasted into a smooth field,
// so the true mask is known exactly), at analysis and at full resolution.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <opencv2/imgproc.hpp>
#include <random>
#include <stop_token>
#include <string>
#include <vector>

#include "cv_bridge.hpp"
#include "retarget/error.hpp"
#include "retarget/io.hpp"
#include "retarget/texture.hpp"

namespace retarget {
namespace {

namespace fs = std::filesystem;

// ---- helpers ------------------------------------------------------------------------------------

Image to_rgb8(const Image& img) {
  const Image u8 = convert(img, SampleType::u8);
  Image out(u8.width(), u8.height(), 3, SampleType::u8);
  for (int y = 0; y < u8.height(); ++y) {
    const std::uint8_t* s = u8.row<std::uint8_t>(y);
    std::uint8_t* d = out.row<std::uint8_t>(y);
    const int c = u8.channels();
    for (int x = 0; x < u8.width(); ++x)
      for (int k = 0; k < 3; ++k) d[3 * x + k] = s[x * c + (c < 3 ? 0 : k)];
  }
  return out;
}

Image load_rgb(const fs::path& p) {
  return to_rgb8(load_photo(p).pixels);
}

Image crop(const Image& img, int w, int h) {
  return detail::to_image(
      detail::as_mat(img)(cv::Rect(0, 0, std::min(w, img.width()), std::min(h, img.height()))));
}

Image blurred(const Image& img, double sigma) {
  Image out = img;
  cv::Mat m = detail::as_mat(out);
  cv::GaussianBlur(m, m, cv::Size(), sigma);
  return out;
}

// A sky-like colour ramp with mild sensor noise (sigma 0.8 grey levels), seeded.
Image smooth_field(int w, int h, unsigned seed) {
  Image img(w, h, 3, SampleType::u8);
  std::mt19937 rng(seed);
  std::normal_distribution<float> noise(0.0f, 0.8f);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      const float t = static_cast<float>(y) / h, u = static_cast<float>(x) / w;
      const float c[3] = {90 + 120 * t + 20 * u, 140 + 80 * t, 220 + 25 * t - 10 * u};
      for (int k = 0; k < 3; ++k)
        img.row<std::uint8_t>(y)[3 * x + k] =
            static_cast<std::uint8_t>(std::clamp(c[k] + noise(rng), 0.0f, 255.0f));
    }
  return img;
}

// Region shapes: an ellipse, a rectangle, a field below a wavy horizon, a blob of three discs.
Image shape_mask(int w, int h, int kind) {
  Image m(w, h, 1, SampleType::u8);
  cv::Mat M = detail::as_mat(m);
  const cv::Scalar on(255);
  switch (kind % 4) {
    case 0:
      cv::ellipse(M, cv::Point(w * 55 / 100, h / 2), cv::Size(w * 3 / 10, h * 32 / 100), 20, 0, 360, on, -1);
      break;
    case 1: cv::rectangle(M, cv::Point(w / 5, h / 4), cv::Point(w * 3 / 4, h * 4 / 5), on, -1); break;
    case 2:
      for (int x = 0; x < w; ++x) {
        const int top =
            static_cast<int>(h * (0.55 + 0.08 * std::sin(x * 0.025) + 0.04 * std::sin(x * 0.07 + 1)));
        cv::line(M, cv::Point(x, top), cv::Point(x, h - 1), on);
      }
      break;
    default:
      cv::circle(M, cv::Point(w * 35 / 100, h * 45 / 100), h * 22 / 100, on, -1);
      cv::circle(M, cv::Point(w * 6 / 10, h * 55 / 100), h / 4, on, -1);
      cv::circle(M, cv::Point(w / 2, h * 3 / 10), h * 15 / 100, on, -1);
  }
  return m;
}

// The background with the texture (tiled if smaller) wherever the mask is set.
Image paste(const Image& bg, const Image& tex, const Image& mask) {
  Image out = bg;
  for (int y = 0; y < bg.height(); ++y)
    for (int x = 0; x < bg.width(); ++x)
      if (mask.row<std::uint8_t>(y)[x])
        for (int k = 0; k < 3; ++k)
          out.row<std::uint8_t>(y)[3 * x + k] =
              tex.row<std::uint8_t>(y % tex.height())[3 * (x % tex.width()) + k];
  return out;
}

struct Score {
  double iou = 0, precision = 0, recall = 0;
};

Score score(const Image& pred, const Image& truth) {
  double tp = 0, fp = 0, fn = 0;
  for (int y = 0; y < truth.height(); ++y)
    for (int x = 0; x < truth.width(); ++x) {
      const bool p = pred.row<std::uint8_t>(y)[x] != 0, t = truth.row<std::uint8_t>(y)[x] != 0;
      tp += p && t;
      fp += p && !t;
      fn += !p && t;
    }
  return {tp / std::max(1.0, tp + fp + fn), tp / std::max(1.0, tp + fp), tp / std::max(1.0, tp + fn)};
}

float median(const Image& f, cv::Rect r) {
  std::vector<float> v;
  for (int y = r.y; y < r.y + r.height; ++y)
    for (int x = r.x; x < r.x + r.width; ++x) v.push_back(f.row<float>(y)[x]);
  std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
  return v[v.size() / 2];
}

Image grey_f32(int w, int h) {
  return Image(w, h, 1, SampleType::f32);
}

// ---- reliability --------------------------------------------------------------------------------

TEST(TextureReliability, HighOnStochasticTextureLowOnGradientAndEdge) {
  const int w = 240, h = 80;
  Image img = grey_f32(w, h);
  std::mt19937 rng(5);
  std::uniform_real_distribution<float> u(0.3f, 0.7f);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      float v;
      if (x < 80)
        v = u(rng);  // stochastic texture
      else if (x < 160)
        v = 0.2f + 0.6f * (x - 80) / 80.0f;  // smooth ramp
      else
        v = x < 200 ? 0.1f : 0.9f;  // one strong step edge
      img.row<float>(y)[x] = v;
    }
  const Image r = rtv_reliability(img);
  ASSERT_EQ(r.width(), w);
  ASSERT_EQ(r.type(), SampleType::f32);
  const float texture = median(r, {15, 15, 50, 50});
  const float ramp = median(r, {95, 15, 50, 50});
  const float edge = median(r, {195, 15, 10, 50});  // right on the step
  EXPECT_GT(texture, 8.0f);
  EXPECT_LT(ramp, 2.5f);
  EXPECT_LT(edge, 2.5f);
  EXPECT_GT(texture, 4.0f * std::max(ramp, edge));
}

TEST(TextureReliability, ContrastFloorSilencesFaintNoiseOnly) {
  // Faint noise (1 grey level) scores like a texture in the paper's R, which is contrast-invariant:
  // against a strong texture, the threshold cannot tell them apart. With the floor it can.
  const int w = 160, h = 60;
  Image img = grey_f32(w, h);
  std::mt19937 rng(9);
  std::normal_distribution<float> faint(0.0f, 1.0f / 255.0f), strong(0.0f, 0.1f);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) img.row<float>(y)[x] = 0.5f + (x < 80 ? faint(rng) : strong(rng));
  auto above = [&](const Image& r, int x0) {
    const float t = iterative_threshold(r);
    int n = 0, on = 0;
    for (int y = 10; y < 50; ++y)
      for (int x = x0; x < x0 + 60; ++x, ++n) on += r.row<float>(y)[x] >= t;
    return static_cast<double>(on) / n;
  };
  const Image plain = rtv_reliability(img, 3.0f, 1e-5f, 0.0f);
  const Image gated = rtv_reliability(img, 3.0f, 1e-5f, 0.015f);
  EXPECT_GT(above(plain, 10), 0.3);  // without the floor, much of the faint noise is "texture"
  EXPECT_LT(above(gated, 10), 0.1);
  EXPECT_GT(above(gated, 90), 0.9);
}

TEST(TextureReliability, SumsColourChannelsAndRejectsBadInput) {
  Image rgb(32, 32, 3, SampleType::f32);
  EXPECT_EQ(rtv_reliability(rgb).channels(), 1);
  EXPECT_THROW(rtv_reliability(Image(8, 8, 1, SampleType::u8)), Error);
  EXPECT_THROW(rtv_reliability(grey_f32(8, 8), 0.0f), Error);
  EXPECT_THROW(rtv_reliability(grey_f32(8, 8), 3.0f, 0.0f), Error);
}

// ---- threshold ----------------------------------------------------------------------------------

TEST(TextureThreshold, PaperRuleOnTwoLevels) {
  // Half the pixels at 1, half at 9: mean 5 splits them, then R_T = a*9 + (1-a)*1 and stays.
  Image r = grey_f32(10, 10);
  for (int y = 0; y < 10; ++y)
    for (int x = 0; x < 10; ++x) r.row<float>(y)[x] = y < 5 ? 1.0f : 9.0f;
  EXPECT_NEAR(iterative_threshold(r, 0.5f, 1e-5f, false), 5.0f, 1e-4f);
  EXPECT_NEAR(iterative_threshold(r, 0.25f, 1e-5f, false), 3.0f, 1e-4f);
  // In the log domain the split is at the mean of log(1+R): sqrt(2*10) - 1.
  EXPECT_NEAR(iterative_threshold(r, 0.5f, 1e-5f, true), std::sqrt(20.0f) - 1.0f, 1e-3f);
}

TEST(TextureThreshold, LogDomainResistsAHeavyTail) {
  // 60% structure (R ~ 1.5), 40% texture (R ~ 12) and 2% of wild values (R ~ 1e4), as near-flat
  // windows produce. The plain rule lands above the texture; the log rule between the modes.
  Image r = grey_f32(100, 100);
  std::mt19937 rng(3);
  std::lognormal_distribution<float> lo(std::log(1.5f), 0.3f), hi(std::log(12.0f), 0.4f);
  for (int i = 0; i < 10000; ++i) {
    float v = i % 5 < 3 ? lo(rng) : hi(rng);
    if (i % 50 == 7) v = 1e4f;
    r.row<float>(i / 100)[i % 100] = v;
  }
  const float plain = iterative_threshold(r, 0.5f, 1e-5f, false);
  const float logt = iterative_threshold(r, 0.5f, 1e-5f, true);
  EXPECT_GT(plain, 30.0f);
  EXPECT_GT(logt, 2.5f);
  EXPECT_LT(logt, 8.0f);
  EXPECT_THROW(iterative_threshold(r, 1.5f), Error);
}

// ---- vote ---------------------------------------------------------------------------------------

TEST(TextureVote, MoreThanHalfOfASuperPixel) {
  Superpixels sp;
  sp.count = 3;
  sp.labels = Image(10, 1, 1, SampleType::u16);
  Image mask(10, 1, 1, SampleType::u8);
  // Labels 0 (4 px: 3 set), 1 (4 px: exactly 2 set), 2 (2 px: none set).
  const int label[10] = {0, 0, 0, 0, 1, 1, 1, 1, 2, 2};
  const int on[10] = {1, 1, 1, 0, 1, 0, 1, 0, 0, 0};
  for (int x = 0; x < 10; ++x) {
    sp.labels.row<std::uint16_t>(0)[x] = static_cast<std::uint16_t>(label[x]);
    mask.row<std::uint8_t>(0)[x] = on[x] ? 255 : 0;
  }
  const Image v = superpixel_vote(mask, sp);
  const int expect[10] = {255, 255, 255, 255, 0, 0, 0, 0, 0, 0};
  for (int x = 0; x < 10; ++x) EXPECT_EQ(v.row<std::uint8_t>(0)[x], expect[x]) << x;
  EXPECT_THROW(superpixel_vote(Image(9, 1, 1, SampleType::u8), sp), Error);
}

// ---- graph cut ----------------------------------------------------------------------------------

TEST(TextureGraphCut, SnapsAShiftedVoteToTheTextureEdge) {
  // A noise texture square, brighter on average than the flat field around it; the vote is the
  // square shifted by 6 px. The cut must move the boundary back onto the texture's edge.
  const int w = 160, h = 120;
  Image img(w, h, 3, SampleType::f32);
  Image truth(w, h, 1, SampleType::u8), vote(w, h, 1, SampleType::u8);
  std::mt19937 rng(11);
  std::uniform_real_distribution<float> u(0.0f, 1.0f);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      const bool in = x >= 40 && x < 120 && y >= 30 && y < 90;
      const bool shifted = x >= 46 && x < 126 && y >= 36 && y < 96;
      const float v = in ? 0.45f + 0.55f * u(rng) : 0.2f;
      for (int k = 0; k < 3; ++k) img.row<float>(y)[3 * x + k] = v;
      truth.row<std::uint8_t>(y)[x] = in ? 255 : 0;
      vote.row<std::uint8_t>(y)[x] = shifted ? 255 : 0;
    }
  Image luma = grey_f32(w, h);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) luma.row<float>(y)[x] = img.row<float>(y)[3 * x];
  const Image r = rtv_reliability(luma, 3.0f, 1e-5f, 0.015f);
  const float t = iterative_threshold(r);
  const Image cut = graph_cut_refine(r, t, vote, img, 16.0f);
  const double before = score(vote, truth).iou, after = score(cut, truth).iou;
  std::printf("graph cut: IoU %.3f -> %.3f\n", before, after);
  EXPECT_GT(after, 0.97);
  EXPECT_GT(after, before + 0.1);
}

// ---- whole detection ----------------------------------------------------------------------------

struct Composite {
  std::string name;
  Image image, truth;
};

void expect_good_masks(const std::vector<Composite>& set, double min_mean, double min_each) {
  double iou = 0, precision = 0, recall = 0, worst = 1;
  for (const Composite& c : set) {
    const TextureMaps t = detect_texture(c.image);
    ASSERT_EQ(t.tmask.width(), c.truth.width());
    ASSERT_EQ(t.tmask.height(), c.truth.height());
    const Score s = score(t.tmask, c.truth), raw = score(t.tmask_raw, c.truth),
                vote = score(t.tmask_vote, c.truth);
    std::printf("%-44s IoU %.3f (raw %.3f, vote %.3f)  P %.3f  R %.3f  %.0f ms\n", c.name.c_str(), s.iou,
                raw.iou, vote.iou, s.precision, s.recall, t.ms.total);
    EXPECT_GE(s.iou, min_each) << c.name;
    iou += s.iou;
    precision += s.precision;
    recall += s.recall;
    worst = std::min(worst, s.iou);
  }
  const double n = static_cast<double>(set.size());
  std::printf(
      "%zu composites: mean IoU %.3f (worst %.3f), precision %.3f, recall %.3f (paper: 86.5%% / 91.7%%)\n",
      set.size(), iou / n, worst, precision / n, recall / n);
  EXPECT_GE(iou / n, min_mean);
}

TEST(TextureDetect, CompositesFromBundledSamples) {
  // Runs on a fresh clone: the bundled grass pasted into smooth fields (a sky-like ramp, and the
  // bundled cat and coffee photos blurred beyond any texture).
  const fs::path dir = RETARGET_SAMPLES_DIR;
  const Image grass = load_rgb(dir / "grass.png");
  const std::vector<std::pair<std::string, Image>> fields = {
      {"ramp", smooth_field(500, 333, 1)},
      {"blurred chelsea_cat", blurred(crop(load_rgb(dir / "chelsea_cat.png"), 500, 333), 10.0)},
      {"blurred coffee", blurred(crop(load_rgb(dir / "coffee.jpg"), 500, 333), 10.0)}};
  std::vector<Composite> set;
  int kind = 0;
  for (const auto& [name, field] : fields) {
    const Image m = shape_mask(field.width(), field.height(), kind++);
    set.push_back({"grass in " + name, paste(field, grass, m), m});
  }
  expect_good_masks(set, 0.85, 0.7);
}

TEST(TextureDetect, CompositesFromSharedPhotos) {
  const fs::path dir = fs::path(RETARGET_SHARED_DATA_DIR) / "photos" / "small";
  if (!fs::exists(dir)) GTEST_SKIP() << dir << " is absent";
  // Pure textures (MANIFEST.tsv: pure_texture) pasted into fields with no texture at all.
  const std::vector<std::string> textures = {"grass_skimage", "gravel_skimage", "brick_skimage",
                                             "frosted_analogpattern_lomiri", "stream_life_lomiri"};
  const std::vector<std::pair<std::string, Image>> fields = {
      {"ramp", smooth_field(500, 333, 2)},
      {"blurred meadow", blurred(crop(load_rgb(dir / "meadow_mountains_lomiri.png"), 500, 333), 8.0)},
      {"blurred sunset", blurred(crop(load_rgb(dir / "sunset_hill_lomiri.png"), 500, 333), 8.0)},
      {"blurred astronaut", blurred(crop(load_rgb(dir / "astronaut_skimage.png"), 500, 333), 10.0)}};
  std::vector<Composite> set;
  for (std::size_t f = 0; f < fields.size(); ++f)
    for (std::size_t t = 0; t < textures.size(); ++t) {
      const Image& field = fields[f].second;
      const Image m = shape_mask(field.width(), field.height(), static_cast<int>(f + t));
      set.push_back({textures[t] + " in " + fields[f].first,
                     paste(field, load_rgb(dir / (textures[t] + ".png")), m), m});
    }
  expect_good_masks(set, 0.85, 0.7);
}

// A composite bigger than the analysis size: 1500x999 grass-in-a-ramp.
Composite big_composite() {
  const Image grass = load_rgb(fs::path(RETARGET_SAMPLES_DIR) / "grass.png");
  Image big_grass(1500, 1500, 3, SampleType::u8);
  cv::Mat g = detail::as_mat(big_grass);
  cv::resize(detail::as_mat(grass), g, g.size(), 0, 0, cv::INTER_CUBIC);
  const Image field = smooth_field(1500, 999, 4);
  const Image m = shape_mask(1500, 999, 0);
  return {"big", paste(field, big_grass, m), m};
}

TEST(TextureDetect, FullResolutionMaskAgreesWithAnalysisMask) {
  const Composite c = big_composite();
  TextureOptions o;
  o.analysis_max_side = 600;
  const TextureMaps t = detect_texture(c.image, o);
  EXPECT_EQ(t.reliability.width(), 600);
  EXPECT_EQ(t.reliability.height(), 400);
  ASSERT_EQ(t.tmask_cut.width(), 600);
  ASSERT_EQ(t.tmask.width(), 1500);
  ASSERT_EQ(t.tmask.height(), 999);
  ASSERT_EQ(t.tmask.type(), SampleType::u8);
  // Back at analysis size, the full mask must be the analysis mask except along its boundary.
  cv::Mat down;
  cv::resize(detail::as_mat(t.tmask), down, cv::Size(600, 400), 0, 0, cv::INTER_AREA);
  int differ = 0, mask_px = 0;
  for (int y = 0; y < 400; ++y)
    for (int x = 0; x < 600; ++x) {
      differ += (down.at<std::uint8_t>(y, x) >= 128) != (t.tmask_cut.row<std::uint8_t>(y)[x] != 0);
      mask_px += t.tmask_cut.row<std::uint8_t>(y)[x] != 0;
    }
  std::printf("full vs analysis mask: %d of %d mask pixels differ\n", differ, mask_px);
  EXPECT_LT(differ, mask_px / 50);
  const Score s = score(t.tmask, c.truth);
  std::printf("full-resolution IoU %.3f P %.3f R %.3f (%.0f ms, upsample %.1f ms)\n", s.iou, s.precision,
              s.recall, t.ms.total, t.ms.upsample);
  EXPECT_GE(s.iou, 0.9);
  EXPECT_GE(s.iou, score(upsample_mask(t.tmask_cut, c.image), c.truth).iou - 1e-9);
}

TEST(TextureDetect, UpsampleSnapsToFullResolutionEdges) {
  // A sharp disc edge at full size; a 4x smaller blocky mask of it comes back within a pixel or so.
  const int W = 800, H = 600;
  Image full(W, H, 1, SampleType::u8), truth(W, H, 1, SampleType::u8);
  cv::circle(detail::as_mat(full), cv::Point(410, 290), 170, cv::Scalar(230), -1);
  cv::circle(detail::as_mat(truth), cv::Point(410, 290), 170, cv::Scalar(255), -1);
  cv::Mat small;
  cv::resize(detail::as_mat(truth), small, cv::Size(200, 150), 0, 0, cv::INTER_NEAREST);
  const Image up = upsample_mask(detail::to_image(small), full);
  ASSERT_EQ(up.width(), W);
  Image nearest(W, H, 1, SampleType::u8);
  cv::Mat nm = detail::as_mat(nearest);
  cv::resize(small, nm, nm.size(), 0, 0, cv::INTER_NEAREST);
  const double guided = score(up, truth).iou, plain = score(nearest, truth).iou;
  std::printf("upsample IoU: guided %.4f, nearest %.4f\n", guided, plain);
  EXPECT_GT(guided, 0.995);
  EXPECT_GT(guided, plain);
}

TEST(TextureDetect, DeterministicAndAcceptsGreyU16) {
  const Image grass = load_photo(fs::path(RETARGET_SAMPLES_DIR) / "grass.png").pixels;
  const Image g16 = convert(crop(grass, 300, 200), SampleType::u16);
  ASSERT_EQ(g16.channels(), 1);
  const TextureMaps a = detect_texture(g16), b = detect_texture(g16);
  ASSERT_EQ(a.tmask.width(), 300);
  EXPECT_TRUE(std::equal(a.tmask.data(), a.tmask.data() + a.tmask.size_bytes(), b.tmask.data()));
  EXPECT_EQ(a.threshold, b.threshold);
  // Pure grass: nearly all texture.
  double t = 0;
  for (int y = 0; y < 200; ++y)
    for (int x = 0; x < 300; ++x) t += a.tmask.row<std::uint8_t>(y)[x] != 0;
  EXPECT_GT(t / (300.0 * 200.0), 0.9);
}

TEST(TextureDetect, ReportsProgressAndHonoursCancel) {
  const Image field = smooth_field(200, 150, 5);
  std::vector<double> seen;
  JobControl job;
  job.on_progress = [&](const Progress& p) {
    EXPECT_EQ(p.stage, "texture");
    seen.push_back(p.fraction);
  };
  detect_texture(field, {}, job);
  ASSERT_GE(seen.size(), 5u);
  EXPECT_TRUE(std::is_sorted(seen.begin(), seen.end()));
  EXPECT_EQ(seen.back(), 1.0);

  // Cancel after the second report: the next checkpoint throws Error(cancelled).
  std::stop_source stop;
  int reports = 0;
  JobControl cancel{stop.get_token(), [&](const Progress&) {
                      if (++reports == 2) stop.request_stop();
                    }};
  try {
    detect_texture(field, {}, cancel);
    ADD_FAILURE() << "not cancelled";
  } catch (const Error& e) {
    EXPECT_EQ(e.kind(), ErrorKind::cancelled);
  }
  EXPECT_EQ(reports, 2);
}

TEST(TextureDetect, RejectsBadInput) {
  const Image field = smooth_field(64, 64, 6);
  EXPECT_THROW(detect_texture(Image{}), Error);
  TextureOptions o;
  o.analysis_max_side = 0;
  EXPECT_THROW(detect_texture(field, o), Error);
  o = {};
  o.alpha = 2.0f;
  EXPECT_THROW(detect_texture(field, o), Error);
  o = {};
  o.superpixels = 0;
  EXPECT_THROW(detect_texture(field, o), Error);
  try {
    detect_texture(Image{});
  } catch (const Error& e) {
    EXPECT_EQ(e.kind(), ErrorKind::usage);
    EXPECT_EQ(std::string(e.what()).find('\n'), std::string::npos);
  }
}

}  // namespace
}  // namespace retarget
