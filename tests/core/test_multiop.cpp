// plan_retarget: exact sizes for every method and direction, F-MultiOp's choices on images where
// the right answer is clear, its cost against the single operators, replay consistency,
// determinism, validation, progress and cancellation.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <ctime>
#include <random>
#include <stop_token>
#include <string>
#include <vector>

#include "retarget/error.hpp"
#include "retarget/io.hpp"
#include "retarget/multiop.hpp"
#include "retarget/op_plan.hpp"
#include "retarget/significance.hpp"
#include "support/images.hpp"
#include "support/samples.hpp"

using retarget::Error;
using retarget::ErrorKind;
using retarget::Image;
using retarget::Method;
using retarget::OpPlan;
using retarget::SampleType;

using retarget::test::filled;
using retarget::test::smooth_rgb;

namespace {

// Colourful texture: a photo stand-in with uniform content everywhere.
Image texture(int w, int h, unsigned seed) {
  Image img(w, h, 3, SampleType::u8);
  std::mt19937 rng(seed);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      std::uint8_t* p = img.row<std::uint8_t>(y) + 3 * x;
      const int band = (x / 5 + y / 7) % 4;
      p[0] = static_cast<std::uint8_t>(60 * band + rng() % 40);
      p[1] = static_cast<std::uint8_t>(200 - 40 * band + rng() % 40);
      p[2] = static_cast<std::uint8_t>((x * 3 + y * 2) % 200 + rng() % 40);
    }
  return img;
}

// A smooth significance with a bright middle, so seams, crops and scaling all have a reason.
Image centre_significance(int w, int h) {
  Image s(w, h, 1, SampleType::f32);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      const float dx = (x - 0.5f * w) / w, dy = (y - 0.5f * h) / h;
      s.row<float>(y)[x] = std::clamp(0.9f * std::exp(-8.0f * (dx * dx + dy * dy)), 0.01f, 0.99f);
    }
  return s;
}

// Pixels each operator takes of the width change: crop, seams, and what scaling is left with.
struct WidthShare {
  int crop = 0, seams = 0, scale = 0;
};
WidthShare width_share(const OpPlan& plan) {
  WidthShare s;
  int w = plan.source_width;
  for (const auto& op : plan.ops) {
    if (const auto* c = std::get_if<retarget::CropOp>(&op)) {
      s.crop += w - c->width;
      w = c->width;
    } else if (const auto* m = std::get_if<retarget::SeamOp>(&op)) {
      if (m->axis != retarget::Axis::width) continue;
      const int n = static_cast<int>(m->seams.size());
      s.seams += n;
      w += m->insert ? n : -n;
    } else {
      s.scale += std::abs(w - std::get<retarget::ScaleOp>(op).width);
      w = std::get<retarget::ScaleOp>(op).width;
    }
  }
  return s;
}

}  // namespace

TEST(MultiOp, EveryMethodReachesTheExactSize) {
  const int w = 40, h = 30;
  const Image img = texture(w, h, 1);
  const Image sig = centre_significance(w, h);
  const std::pair<int, int> targets[] = {{20, 15},   {39, 30},  {40, 29}, {60, 45}, {120, 90},
                                         {160, 120}, {25, 100}, {1, 1},   {1, 30},  {160, 1}};
  for (Method m : {Method::scale, Method::crop, Method::seam, Method::multiop})
    for (const auto& [tw, th] : targets) {
      if (m == Method::crop && (tw > w || th > h)) {
        EXPECT_THROW(retarget::plan_retarget(img, sig, tw, th, m), Error);
        continue;
      }
      const OpPlan plan = retarget::plan_retarget(img, sig, tw, th, m);
      EXPECT_EQ(plan.method, retarget::to_string(m));
      const Image out = retarget::apply_plan(plan, img);
      EXPECT_EQ(out.width(), tw) << retarget::to_string(m) << " " << tw << "x" << th;
      EXPECT_EQ(out.height(), th) << retarget::to_string(m) << " " << tw << "x" << th;
      const Image map = retarget::backward_map(plan);
      EXPECT_EQ(map.width(), tw);
      EXPECT_EQ(map.height(), th);
      if (m == Method::seam) {
        // Seams only: no scaling at all, and enlarging by more than 2x takes several steps.
        for (const auto& op : plan.ops) EXPECT_FALSE(std::holds_alternative<retarget::ScaleOp>(op));
        if (tw > 2 * w) {
          EXPECT_GE(plan.ops.size(), 2u);
        }
      }
      if (m == Method::scale) {
        ASSERT_EQ(plan.ops.size(), 1u);
        EXPECT_TRUE(std::holds_alternative<retarget::ScaleOp>(plan.ops[0]));
      }
    }
}

// A reduced copy of the image (the structure smoothing's of a large photo) guides the plan as
// well as the image itself: the plan is of the significance's size and nearly as cheap; an image of
// another shape is refused.
TEST(MultiOp, AReducedGuidePlansAtTheSignificancesSize) {
  const int w = 240, h = 120;
  const Image img = texture(w, h, 6);
  Image sig = filled(w, h, 0.3f);
  for (int y = 0; y < h; ++y)
    for (int x = 150; x < 190; ++x) sig.row<float>(y)[x] = 0.9f;
  const Image reduced = retarget::resize_image(img, w / 2, h / 2, retarget::Resample::linear);
  const OpPlan full = retarget::plan_retarget(img, sig, 150, h, Method::seam);
  const OpPlan guided = retarget::plan_retarget(reduced, sig, 150, h, Method::seam);
  EXPECT_EQ(guided.source_width, w);
  EXPECT_EQ(guided.target_width, 150);
  EXPECT_EQ(retarget::apply_plan(guided, img).width(), 150);
  EXPECT_LE(guided.cost, 1.25 * full.cost) << full.cost;
  EXPECT_THROW(retarget::plan_retarget(retarget::resize_image(img, w / 2, h, retarget::Resample::linear), sig,
                                       150, h, Method::seam),
               Error);
  EXPECT_THROW(retarget::plan_retarget(texture(w + 1, h, 6), sig, 150, h, Method::seam), Error);
}

TEST(MultiOp, RejectsImpossibleTargets) {
  const Image img = texture(50, 20, 2);
  const Image sig = filled(50, 20, 0.5f);
  try {
    retarget::plan_retarget(img, sig, 0, 20, Method::multiop);
    FAIL();
  } catch (const Error& e) {
    EXPECT_EQ(e.kind(), ErrorKind::usage);
    EXPECT_STREQ(e.what(), "target width 0 is out of range 1..200 (4x the source width)");
  }
  EXPECT_THROW(retarget::plan_retarget(img, sig, 50, 81, Method::multiop), Error);
  EXPECT_THROW(retarget::plan_retarget(img, sig, 60, 20, Method::crop), Error);
  EXPECT_THROW(retarget::plan_retarget(img, filled(49, 20, 0.5f), 40, 20, Method::multiop), Error);
  retarget::MultiOpOptions bad;
  bad.search_steps = 0;
  EXPECT_THROW(retarget::plan_retarget(img, sig, 40, 20, Method::multiop, bad), Error);
}

TEST(MultiOp, CropsOrCarvesAWideFlatBorderInsteadOfScaling) {
  // A flat grey surround, 85% of the width, around an important colourful centre.
  const int w = 200, h = 80, c0 = 85, c1 = 115;
  Image img(w, h, 3, SampleType::u8);
  Image sig = filled(w, h, 1.0f / 255);
  const Image centre = texture(w, h, 3);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      std::uint8_t* p = img.row<std::uint8_t>(y) + 3 * x;
      const bool inside = x >= c0 && x < c1;
      for (int c = 0; c < 3; ++c) p[c] = inside ? centre.row<std::uint8_t>(y)[3 * x + c] : 128;
      if (inside) sig.row<float>(y)[x] = 0.9f;
    }
  const OpPlan plan = retarget::plan_retarget(img, sig, 130, h, Method::multiop);
  const WidthShare s = width_share(plan);
  EXPECT_EQ(s.crop + s.seams + s.scale, 70);
  EXPECT_GT(s.crop + s.seams, s.scale) << "crop " << s.crop << " seams " << s.seams << " scale " << s.scale;
  // And the centre survives whole: every centre column is still in the result.
  const Image map = retarget::backward_map(plan);
  int centre_columns = 0;
  for (int x = 0; x < map.width(); ++x) {
    const float sx = map.row<float>(h / 2)[2 * x];
    centre_columns += sx >= c0 && sx <= c1 - 1;
  }
  EXPECT_GE(centre_columns, (c1 - c0) * 9 / 10);
}

TEST(MultiOp, UniformSignificanceKeepsScalingInTheMix) {
  const int w = 120, h = 80;
  const OpPlan plan = retarget::plan_retarget(texture(w, h, 4), filled(w, h, 0.5f), 80, h, Method::multiop);
  const WidthShare s = width_share(plan);
  EXPECT_EQ(s.crop + s.seams + s.scale, 40);
  EXPECT_GT(s.scale, 0) << "crop " << s.crop << " seams " << s.seams;
}

// Squeezing a texture shows (its texels lose their shape), squeezing a sky does not: with the
// image marked as T-region, scaling costs texture_scale_distortion and the plan scales less; with
// that equal to scale_distortion the plan is the one without a T-region.
TEST(MultiOp, ScalingATextureCostsMoreThanScalingPlainContent) {
  const int w = 120, h = 80;
  const Image img = texture(w, h, 4), sig = filled(w, h, 0.5f);
  Image all_texture(w, h, 1, SampleType::u8);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) all_texture.row<std::uint8_t>(y)[x] = 255;
  retarget::MultiOpOptions o;
  o.texture_scale_distortion = 2.0;  // clearly above removing: at 1.0 scaling a third ties a crop
  const auto plan = [&](const Image& t) {
    return retarget::plan_retarget(img, sig, Image(), Image(), Image(), t, 80, h, Method::multiop, o);
  };
  const WidthShare plain = width_share(plan(Image()));
  const WidthShare textured = width_share(plan(all_texture));
  EXPECT_GT(plain.scale, 0);
  EXPECT_LT(textured.scale, plain.scale) << "crop " << textured.crop << " seams " << textured.seams;
  o.texture_scale_distortion = o.scale_distortion;
  EXPECT_EQ(retarget::plan_to_json(plan(all_texture)), retarget::plan_to_json(plan(Image())));
  o.texture_scale_distortion = -1.0;
  EXPECT_THROW(plan(all_texture), Error);
}

// Enlarging, the structure outside the T-region counts more: seams that would be inserted in its
// slightly lower significance go into the texture instead. Shrinking is unchanged.
TEST(MultiOp, EnlargingInsertsSeamsThroughTextureRatherThanStructure) {
  const int w = 120, h = 60;
  Image img(w, h, 3, SampleType::u8), left_texture(w, h, 1, SampleType::u8);
  Image sig = filled(w, h, 0.3f);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      for (int c = 0; c < 3; ++c) img.row<std::uint8_t>(y)[3 * x + c] = 128;
      left_texture.row<std::uint8_t>(y)[x] = x < w / 2 ? 255 : 0;
      if (x >= w / 2) sig.row<float>(y)[x] = 0.25f;  // structure, a little less significant
    }
  retarget::MultiOpOptions o;
  // The share of the columns added (removed) that are texture, from the replayed T-mask's middle row.
  const auto texture_share = [&](int tw) {
    const OpPlan plan =
        retarget::plan_retarget(img, sig, Image(), Image(), Image(), left_texture, tw, h, Method::seam, o);
    const Image out = retarget::apply_plan(plan, left_texture, retarget::Resample::nearest);
    int t = 0;
    for (int x = 0; x < out.width(); ++x) t += out.row<std::uint8_t>(h / 2)[x] != 0;
    return static_cast<double>(t - w / 2) / (tw - w);
  };
  EXPECT_GT(texture_share(150), 0.9);
  EXPECT_LT(texture_share(90), 0.1);  // removal still takes the least significant columns
  o.enlarging_structure_significance = 0.0;
  EXPECT_LT(texture_share(150), 0.1);
  o.enlarging_structure_significance = 2.0;
  EXPECT_THROW(texture_share(150), Error);
}

TEST(MultiOp, CostIsNoMoreThanAnySingleOperator) {
  const int w = 90, h = 60;
  const Image img = texture(w, h, 5);
  const Image sig = centre_significance(w, h);
  const std::pair<int, int> targets[] = {{60, 60}, {60, 45}, {130, 50}, {90, 100}};
  for (const auto& [tw, th] : targets) {
    const OpPlan best = retarget::plan_retarget(img, sig, tw, th, Method::multiop);
    EXPECT_GT(best.cost, 0.0);
    for (Method m : {Method::scale, Method::crop, Method::seam}) {
      if (m == Method::crop && (tw > w || th > h)) continue;
      const OpPlan single = retarget::plan_retarget(img, sig, tw, th, m);
      EXPECT_LE(best.cost, single.cost + 1e-12) << retarget::to_string(m) << " " << tw << "x" << th;
    }
  }
}

TEST(MultiOp, ReplayAgreesWithTheBackwardMap) {
  // Result pixels equal the source sampled (bilinearly) at the BackwardMap; tolerance as in
  // test_op_plan: area averaging on this smooth image stays within 2e-3 of the centre sample.
  const int w = 80, h = 60;
  const Image src = smooth_rgb(w, h);
  const Image sig = centre_significance(w, h);
  for (const auto& [tw, th] : {std::pair{50, 40}, std::pair{130, 70}, std::pair{60, 100}}) {
    const OpPlan plan = retarget::plan_retarget(src, sig, tw, th, Method::multiop);
    const Image out = retarget::apply_plan(plan, src);
    const Image map = retarget::backward_map(plan);
    float worst = 0.0f;
    for (int y = 0; y < th; ++y)
      for (int x = 0; x < tw; ++x) {
        const float mx = std::clamp(map.row<float>(y)[2 * x], 0.0f, w - 1.0f);
        const float my = std::clamp(map.row<float>(y)[2 * x + 1], 0.0f, h - 1.0f);
        const int x0 = static_cast<int>(mx), y0 = static_cast<int>(my);
        const int x1 = std::min(x0 + 1, w - 1), y1 = std::min(y0 + 1, h - 1);
        const float fx = mx - x0, fy = my - y0;
        for (int c = 0; c < 3; ++c) {
          const auto at = [&](int xx, int yy) { return src.row<float>(yy)[3 * xx + c]; };
          const float s = (1 - fy) * ((1 - fx) * at(x0, y0) + fx * at(x1, y0)) +
                          fy * ((1 - fx) * at(x0, y1) + fx * at(x1, y1));
          worst = std::max(worst, std::abs(out.row<float>(y)[3 * x + c] - s));
        }
      }
    EXPECT_LT(worst, 2e-3f) << tw << "x" << th;
  }
}

TEST(MultiOp, IsDeterministic) {
  const Image img = texture(70, 50, 6);
  const Image sig = centre_significance(70, 50);
  const OpPlan a = retarget::plan_retarget(img, sig, 45, 60, Method::multiop);
  const OpPlan b = retarget::plan_retarget(img, sig, 45, 60, Method::multiop);
  EXPECT_EQ(retarget::plan_to_json(a), retarget::plan_to_json(b));
}

TEST(MultiOp, ReportsPlanProgress) {
  int reports = 0;
  double last = -1.0;
  bool increasing = true;
  retarget::JobControl job{std::stop_token{}, [&](const retarget::Progress& p) {
                             EXPECT_EQ(p.stage, "plan");
                             increasing &= p.fraction >= last - 1e-12;
                             last = p.fraction;
                             ++reports;
                           }};
  retarget::plan_retarget(texture(60, 40, 7), centre_significance(60, 40), 40, 30, Method::multiop, {}, job);
  EXPECT_GE(reports, 5);
  EXPECT_TRUE(increasing);
  EXPECT_DOUBLE_EQ(last, 1.0);
}

TEST(MultiOp, StopsPromptlyWhenCancelled) {
  const int w = 600, h = 400;
  const Image img = texture(w, h, 8);
  const Image sig = centre_significance(w, h);
  std::stop_source before;
  before.request_stop();
  try {
    retarget::plan_retarget(img, sig, 300, 300, Method::multiop, {}, {before.get_token(), {}});
    FAIL();
  } catch (const Error& e) {
    EXPECT_EQ(e.kind(), ErrorKind::cancelled);
  }

  // Stopped from the progress callback during the search and again during the full-resolution
  // seams. Promptness is measured in CPU time (a seam of this image takes about a millisecond),
  // so a loaded machine that deschedules the test does not make it fail.
  for (double at : {0.1, 0.75}) {
    std::stop_source during;
    std::clock_t stopped = 0;
    retarget::JobControl job{during.get_token(), [&](const retarget::Progress& p) {
                               if (p.fraction >= at && !during.stop_requested()) {
                                 during.request_stop();
                                 stopped = std::clock();
                               }
                             }};
    try {
      retarget::plan_retarget(img, sig, 300, 300, Method::seam, {}, job);
      FAIL() << at;
    } catch (const Error& e) {
      EXPECT_EQ(e.kind(), ErrorKind::cancelled);
      const double cpu = static_cast<double>(std::clock() - stopped) / CLOCKS_PER_SEC;
      EXPECT_LT(cpu, 0.05) << at;
    }
  }
}

TEST(MultiOp, PlansARealPhotoConsistently) {
  // The bundled sample, when photo I/O can read it: every method, shrink and enlarge, the
  // replay and the BackwardMap agree on the size and seams never cut the protected face.
  retarget::Image photo;
  try {
    photo = retarget::load_photo(retarget::test::sample_path("chelsea_cat.png")).pixels;
  } catch (const std::exception& e) {
    GTEST_SKIP() << "load_photo: " << e.what();
  }
  Image sig = retarget::gradient_significance(photo);
  // Protect a box (the cat's head in the sample; any box will do for the check).
  const int bx = photo.width() / 3, by = photo.height() / 5, bw = photo.width() / 4, bh = photo.height() / 3;
  for (int y = by; y < by + bh; ++y)
    for (int x = bx; x < bx + bw; ++x) sig.row<float>(y)[x] = 1.0f;
  for (const auto& [tw, th] : {std::pair{photo.width() * 6 / 10, photo.height()},
                               std::pair{photo.width() * 13 / 10, photo.height() * 9 / 10}}) {
    const OpPlan plan = retarget::plan_retarget(photo, sig, tw, th, Method::seam);
    const Image map = retarget::backward_map(plan);
    ASSERT_EQ(map.width(), tw);
    ASSERT_EQ(map.height(), th);
    if (tw < photo.width()) {
      // Seams only: the map holds integer source pixels; every protected pixel is still there.
      std::vector<int> seen(static_cast<std::size_t>(bw) * bh, 0);
      for (int y = 0; y < th; ++y)
        for (int x = 0; x < tw; ++x) {
          const int sx = static_cast<int>(map.row<float>(y)[2 * x]),
                    sy = static_cast<int>(map.row<float>(y)[2 * x + 1]);
          if (sx >= bx && sx < bx + bw && sy >= by && sy < by + bh) seen[(sy - by) * bw + (sx - bx)] = 1;
        }
      EXPECT_EQ(std::count(seen.begin(), seen.end(), 1), static_cast<long>(seen.size()));
    }
    const OpPlan multi = retarget::plan_retarget(photo, sig, tw, th, Method::multiop);
    const Image out = retarget::apply_plan(multi, photo);
    EXPECT_EQ(out.width(), tw);
    EXPECT_EQ(out.height(), th);
    EXPECT_LE(multi.cost, plan.cost + 1e-12);
  }
}

TEST(MultiOp, PlansEveryPixelFormat) {
  const int w = 24, h = 16;
  const Image colour = texture(w, h, 9);
  for (SampleType t : {SampleType::u8, SampleType::u16, SampleType::f32})
    for (int c = 1; c <= 4; ++c) {
      Image img(w, h, c, t);
      for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x)
          for (int k = 0; k < c; ++k) {
            const int v = colour.row<std::uint8_t>(y)[3 * x + std::min(k, 2)];
            const int i = x * c + k;
            if (t == SampleType::u8) img.row<std::uint8_t>(y)[i] = static_cast<std::uint8_t>(v);
            if (t == SampleType::u16) img.row<std::uint16_t>(y)[i] = static_cast<std::uint16_t>(v * 257);
            if (t == SampleType::f32) img.row<float>(y)[i] = static_cast<float>(v) / 255.0f;
          }
      const OpPlan plan = retarget::plan_retarget(img, centre_significance(w, h), 15, 20, Method::multiop);
      const Image out = retarget::apply_plan(plan, img);
      EXPECT_EQ(out.width(), 15);
      EXPECT_EQ(out.height(), 20);
      EXPECT_EQ(out.channels(), c);
      EXPECT_EQ(out.type(), t);
    }
}
