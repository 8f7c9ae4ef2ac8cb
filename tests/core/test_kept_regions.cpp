// Kept regions come out pixel for pixel: ScaleOp's kept spans, plan_retarget's rigid regions for
// every method and direction, the salient-object detector, and the whole pipeline with a Protect
// mask for every method, including the whole-image rule of the synthesis.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <cstring>
#include <random>
#include <string>
#include <variant>
#include <vector>

#include "retarget/error.hpp"
#include "retarget/io.hpp"
#include "retarget/multiop.hpp"
#include "retarget/objects.hpp"
#include "retarget/op_plan.hpp"
#include "retarget/pipeline.hpp"
#include "retarget/visualize.hpp"
#include "support/images.hpp"
#include "support/samples.hpp"

using retarget::Error;
using retarget::ErrorKind;
using retarget::Image;
using retarget::Method;
using retarget::OpPlan;
using retarget::Resample;
using retarget::ResizeMethod;
using retarget::SampleType;
using retarget::ScaleOp;
using retarget::Span;

using retarget::test::filled;
using retarget::test::noise_rgb8;
using retarget::test::sample_at_width;

namespace {

Image disc_mask(int w, int h, float cx, float cy, float r) {
  Image m(w, h, 1, SampleType::u8);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) m.row<std::uint8_t>(y)[x] = std::hypot(x - cx, y - cy) <= r ? 255 : 0;
  return m;
}

int count(const Image& mask) {
  int n = 0;
  for (int y = 0; y < mask.height(); ++y)
    for (int x = 0; x < mask.width(); ++x) n += mask.row<std::uint8_t>(y)[x] != 0;
  return n;
}

// The masked pixels of `source` appear in `result` translated by one offset, every one of them,
// byte for byte. `moved` is the mask replayed by the same plan (nearest).
void expect_translated(const Image& source, const Image& mask, const Image& result, const Image& moved,
                       const std::string& what) {
  SCOPED_TRACE(what);
  ASSERT_EQ(count(moved), count(mask)) << "the kept region was cut, carved or duplicated";
  // Translation keeps row-major order: the first masked pixel gives the offset.
  int sx = -1, sy = -1, rx = -1, ry = -1;
  for (int y = 0; y < mask.height() && sx < 0; ++y)
    for (int x = 0; x < mask.width(); ++x)
      if (mask.row<std::uint8_t>(y)[x]) {
        sx = x, sy = y;
        break;
      }
  for (int y = 0; y < moved.height() && rx < 0; ++y)
    for (int x = 0; x < moved.width(); ++x)
      if (moved.row<std::uint8_t>(y)[x]) {
        rx = x, ry = y;
        break;
      }
  ASSERT_GE(sx, 0);
  ASSERT_GE(rx, 0);
  const int dx = rx - sx, dy = ry - sy;
  const std::size_t px = static_cast<std::size_t>(source.channels()) * retarget::sample_size(source.type());
  int wrong = 0;
  for (int y = 0; y < mask.height(); ++y)
    for (int x = 0; x < mask.width(); ++x) {
      if (!mask.row<std::uint8_t>(y)[x]) continue;
      const int ox = x + dx, oy = y + dy;
      if (ox < 0 || oy < 0 || ox >= result.width() || oy >= result.height() ||
          !moved.row<std::uint8_t>(oy)[ox] ||
          std::memcmp(source.row<std::byte>(y) + px * x, result.row<std::byte>(oy) + px * ox, px) != 0)
        ++wrong;
    }
  EXPECT_EQ(wrong, 0) << "pixels not translated by (" << dx << ", " << dy << ")";
}

void expect_plan_keeps(const Image& photo, const Image& mask, const OpPlan& plan, const std::string& what) {
  expect_translated(photo, mask, retarget::apply_plan(plan, photo),
                    retarget::apply_plan(plan, mask, Resample::nearest), what);
}

OpPlan one_scale(int w, int h, ScaleOp op) {
  OpPlan p;
  p.source_width = w;
  p.source_height = h;
  p.target_width = op.width;
  p.target_height = op.height;
  p.method = "scale";
  p.ops = {std::move(op)};
  return p;
}

}  // namespace

TEST(KeptRegions, ScaleCopiesKeptColumnsAndRows) {
  const Image img = noise_rgb8(80, 60, 3);
  Image mask(80, 60, 1, SampleType::u8);
  for (int y = 12; y < 30; ++y)
    for (int x = 20; x < 41; ++x) mask.row<std::uint8_t>(y)[x] = 255;
  for (const auto& [tw, th] : {std::pair{40, 45}, std::pair{100, 50}, std::pair{30, 90}}) {
    const OpPlan plan = one_scale(80, 60, ScaleOp{tw, th, {{20, 41}}, {{12, 30}}});
    const Image out = retarget::apply_plan(plan, img);
    EXPECT_EQ(out.width(), tw);
    EXPECT_EQ(out.height(), th);
    expect_plan_keeps(img, mask, plan, std::to_string(tw) + "x" + std::to_string(th));
    // The backward map agrees: a kept pixel maps to its source exactly.
    const Image map = retarget::backward_map(plan);
    const Image moved = retarget::apply_plan(plan, mask, Resample::nearest);
    for (int y = 0; y < th; ++y)
      for (int x = 0; x < tw; ++x)
        if (moved.row<std::uint8_t>(y)[x]) {
          const float* m = map.row<float>(y) + 2 * x;
          EXPECT_EQ(m[0], std::round(m[0]));
          EXPECT_EQ(m[1], std::round(m[1]));
        }
  }
  // Without kept spans the same op scales everything, as before.
  const Image plain = retarget::apply_plan(one_scale(80, 60, ScaleOp{40, 45, {}, {}}), img);
  EXPECT_NE(std::memcmp(plain.data(),
                        retarget::apply_plan(one_scale(80, 60, ScaleOp{40, 45, {{20, 41}}, {}}), img).data(),
                        plain.size_bytes()),
            0);
}

TEST(KeptRegions, ScaleSpansSurviveJsonAndAreValidated) {
  const OpPlan plan = one_scale(80, 60, ScaleOp{40, 45, {{0, 5}, {20, 41}}, {{12, 30}}});
  const OpPlan back = retarget::plan_from_json(retarget::plan_to_json(plan));
  const auto& op = std::get<ScaleOp>(back.ops.at(0));
  EXPECT_EQ(op.keep_columns, (std::vector<Span>{{0, 5}, {20, 41}}));
  EXPECT_EQ(op.keep_rows, (std::vector<Span>{{12, 30}}));
  const Image img = noise_rgb8(80, 60, 4);
  const Image a = retarget::apply_plan(plan, img), b = retarget::apply_plan(back, img);
  EXPECT_EQ(std::memcmp(a.data(), b.data(), a.size_bytes()), 0);

  for (const auto& bad : {ScaleOp{40, 45, {{20, 41}, {30, 50}}, {}},  // overlapping
                          ScaleOp{40, 45, {{70, 90}}, {}},            // outside
                          ScaleOp{40, 45, {{10, 10}}, {}},            // empty
                          ScaleOp{40, 45, {{0, 50}}, {}},             // more than the target
                          ScaleOp{40, 45, {}, {{0, 60}}}}) {          // the whole axis, resized
    EXPECT_THROW(retarget::apply_plan(one_scale(80, 60, bad), img), Error);
    EXPECT_THROW(retarget::plan_from_json(retarget::plan_to_json(one_scale(80, 60, bad))), Error);
  }
}

TEST(KeptRegions, RigidRegionsCloseRowsAndColumnsOfEachPart) {
  Image keep(40, 30, 1, SampleType::u8);
  // A "C" open to the right and a separate dot: the C's opening is filled, the gap between the two is not.
  for (int y = 5; y < 20; ++y) keep.row<std::uint8_t>(y)[5] = 255;
  for (int x = 5; x < 15; ++x) keep.row<std::uint8_t>(5)[x] = keep.row<std::uint8_t>(19)[x] = 255;
  keep.row<std::uint8_t>(12)[30] = 255;
  const Image r = retarget::rigid_regions(keep);
  EXPECT_EQ(r.row<std::uint8_t>(12)[10], 255);  // inside the C
  EXPECT_EQ(r.row<std::uint8_t>(12)[22], 0);    // between the C and the dot
  EXPECT_EQ(r.row<std::uint8_t>(12)[30], 255);
  EXPECT_EQ(r.row<std::uint8_t>(12)[31], 255);  // grown by a pixel
  EXPECT_TRUE(retarget::rigid_regions(Image()).empty());
}

TEST(KeptRegions, EveryPlanMovesAKeptRegionAsOnePiece) {
  // A real photo, so seams have structure to follow, with a disc to keep off-centre.
  const Image photo = sample_at_width("coffee.jpg", 160).pixels;
  const int w = photo.width(), h = photo.height();
  Image significance(w, h, 1, SampleType::f32);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) significance.row<float>(y)[x] = 0.2f + 0.6f * ((x * 7 + y * 3) % 11) / 11.0f;
  const Image keep = disc_mask(w, h, 0.3f * w, 0.55f * h, 0.12f * h);
  const Image guide = retarget::convert(photo, SampleType::f32);
  struct Case {
    Method method;
    int tw, th;
  };
  for (const Case& c :
       {Case{Method::scale, w / 2, h}, Case{Method::scale, w * 3 / 2, h * 4 / 5},
        Case{Method::crop, w / 2, h * 4 / 5}, Case{Method::seam, w / 2, h}, Case{Method::seam, w * 3 / 2, h},
        Case{Method::seam, w * 3 / 4, h * 3 / 4}, Case{Method::multiop, w / 2, h},
        Case{Method::multiop, w * 3 / 5, h * 4 / 5}, Case{Method::multiop, w * 3 / 2, h}}) {
    const std::string what = std::string(retarget::to_string(c.method)) + " to " + std::to_string(c.tw) +
                             "x" + std::to_string(c.th);
    const OpPlan plan = retarget::plan_retarget(guide, significance, keep, Image(), c.tw, c.th, c.method);
    EXPECT_EQ(plan.target_width, c.tw);
    expect_plan_keeps(photo, keep, plan, what);
  }
}

// A whole region (an object too large to keep rigid) is neither cropped off nor carved: all of its
// rows are still in the result, its columns at most scaled.
TEST(KeptRegions, WholeRegionsAreNotCroppedOff) {
  const Image photo = sample_at_width("coffee.jpg", 160).pixels;
  const int w = photo.width(), h = photo.height();
  Image significance(w, h, 1, SampleType::f32);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) significance.row<float>(y)[x] = x < w / 2 ? 0.05f : 0.9f;  // crop the left
  Image whole(w, h, 1, SampleType::u8);
  for (int y = h / 3; y < 2 * h / 3; ++y)
    for (int x = 4; x < w / 4; ++x) whole.row<std::uint8_t>(y)[x] = 255;
  const Image guide = retarget::convert(photo, SampleType::f32);
  for (Method m : {Method::crop, Method::multiop}) {
    const OpPlan free_plan = retarget::plan_retarget(guide, significance, Image(), Image(), w / 2, h, m);
    EXPECT_LT(count(retarget::apply_plan(free_plan, whole, Resample::nearest)), count(whole) / 2)
        << "without the region the left side should be cropped";
    const OpPlan plan = retarget::plan_retarget(guide, significance, Image(), whole, w / 2, h, m);
    const Image moved = retarget::apply_plan(plan, whole, Resample::nearest);
    // Every row of the region still has pixels of it, and its columns are at most scaled by 1/2.
    int rows = 0;
    for (int y = 0; y < h; ++y) {
      int n = 0;
      for (int x = 0; x < moved.width(); ++x) n += moved.row<std::uint8_t>(y)[x] != 0;
      rows += n > 0;
      if (n > 0) {
        EXPECT_GE(n, (w / 4 - 4) / 2 - 1) << retarget::to_string(m) << " row " << y;
      }
    }
    EXPECT_EQ(rows, 2 * h / 3 - h / 3) << retarget::to_string(m);
  }
}

// Droppable regions (detected objects that are not salient): the crop may leave one out whole
// instead of scaling to keep it, never cut it; a region with any pixel that is not droppable must
// stay, as every kept region did before.
TEST(KeptRegions, TheCropLeavesOutADroppableRegionWholeButNeverCutsIt) {
  const Image photo = sample_at_width("coffee.jpg", 160).pixels;
  const int w = photo.width(), h = photo.height();
  const Image significance = filled(w, h, 0.3f);
  const Image left = disc_mask(w, h, 0.1f * w, 0.5f * h, 0.08f * h);
  const Image right = disc_mask(w, h, 0.9f * w, 0.4f * h, 0.08f * h);
  Image keep = left;
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x)
      if (right.row<std::uint8_t>(y)[x]) keep.row<std::uint8_t>(y)[x] = 255;
  const Image guide = retarget::convert(photo, SampleType::f32);
  const auto scaled = [](const OpPlan& plan) {
    for (const auto& op : plan.ops)
      if (std::holds_alternative<ScaleOp>(op)) return true;
    return false;
  };
  // Both must stay: the crop keeps them and scaling takes the rest.
  const OpPlan both = retarget::plan_retarget(guide, significance, keep, Image(), w / 2, h, Method::crop);
  EXPECT_TRUE(scaled(both));
  expect_plan_keeps(photo, left, both, "left, both kept");
  expect_plan_keeps(photo, right, both, "right, both kept");
  // The right one may go: a pure crop keeps the left one pixel for pixel and leaves the right out.
  const OpPlan one =
      retarget::plan_retarget(guide, significance, keep, Image(), right, Image(), w / 2, h, Method::crop);
  EXPECT_FALSE(scaled(one));
  expect_plan_keeps(photo, left, one, "left, right droppable");
  EXPECT_EQ(count(retarget::apply_plan(one, right, Resample::nearest)), 0);
  // Both may go, in multiop too: each is in the result whole or not at all.
  for (Method m : {Method::crop, Method::multiop}) {
    const OpPlan plan =
        retarget::plan_retarget(guide, significance, keep, Image(), keep, Image(), w / 2, h, m);
    for (const Image* disc : {&left, &right}) {
      const int n = count(retarget::apply_plan(plan, *disc, Resample::nearest));
      if (n > 0)
        expect_plan_keeps(photo, *disc, plan, std::string(retarget::to_string(m)) + ", both droppable");
    }
  }
  // A region only partly droppable stays.
  Image half = right;  // its upper half
  for (int y = static_cast<int>(0.4f * h); y < h; ++y)
    for (int x = 0; x < w; ++x) half.row<std::uint8_t>(y)[x] = 0;
  const OpPlan part =
      retarget::plan_retarget(guide, significance, keep, Image(), half, Image(), w / 2, h, Method::crop);
  expect_plan_keeps(photo, right, part, "right, partly droppable");
}

// A kept piece beside a whole region that spans the photo (a sign on a butterfly's wing: no seam
// can avoid the wing) still comes out pixel for pixel: seams cross the whole region, which may be
// carved, rather than the smaller kept piece.
TEST(KeptRegions, SeamsCrossAWholeRegionRatherThanAKeptPiece) {
  const Image photo = sample_at_width("coffee.jpg", 160).pixels;
  const int w = photo.width(), h = photo.height();
  const Image significance = filled(w, h, 0.3f);
  Image whole(w, h, 1, SampleType::u8);
  for (int y = h / 3; y < 2 * h / 3; ++y)
    for (int x = 0; x < w; ++x) whole.row<std::uint8_t>(y)[x] = 255;
  const Image keep = disc_mask(w, h, 0.8f * w, 0.5f * h, 0.1f * h);
  const Image guide = retarget::convert(photo, SampleType::f32);
  for (Method m : {Method::seam, Method::multiop}) {
    const OpPlan plan = retarget::plan_retarget(guide, significance, keep, whole, w / 2, h, m);
    expect_plan_keeps(photo, keep, plan, std::string(retarget::to_string(m)) + " beside a whole band");
  }
}

TEST(KeptRegions, RefusesKeptRegionsThatCannotFit) {
  const Image photo = noise_rgb8(60, 40, 5);
  Image significance(60, 40, 1, SampleType::f32);
  Image keep(60, 40, 1, SampleType::u8);
  for (int y = 10; y < 20; ++y)
    for (int x = 5; x < 50; ++x) keep.row<std::uint8_t>(y)[x] = 255;
  try {
    retarget::plan_retarget(retarget::convert(photo, SampleType::f32), significance, keep, Image(), 30, 40,
                            Method::multiop);
    FAIL() << "a 47-px kept region fitted in 30 px";
  } catch (const Error& e) {
    EXPECT_EQ(e.kind(), ErrorKind::usage);
  }
}

TEST(KeptRegions, SalientObjectsAreCompactBlobsThatStandOut) {
  Image s(200, 120, 1, SampleType::f32);
  for (int y = 0; y < 120; ++y)
    for (int x = 0; x < 200; ++x) {
      float v = 0.1f;
      if (std::hypot(x - 60.0f, y - 60.0f) < 15.0f) v = 0.9f;  // an object
      if (y < 8) v = 0.8f;                                     // a bright band across the top
      s.row<float>(y)[x] = v;
    }
  std::vector<float> strength;
  const Image grey = s;  // the photo: the map itself, as a grey image
  const Image objects = retarget::salient_objects(s, grey, Image(), {}, &strength);
  ASSERT_EQ(strength.size(), 1u);
  EXPECT_NEAR(strength[0], 0.9f, 1e-4f);
  EXPECT_EQ(objects.row<std::uint8_t>(60)[60], 255);
  EXPECT_EQ(objects.row<std::uint8_t>(60)[75], 255);  // the margin covers the soft edge
  EXPECT_EQ(objects.row<std::uint8_t>(60)[120], 0);
  EXPECT_EQ(objects.row<std::uint8_t>(2)[100], 0);  // the band is scenery

  Image flat(200, 120, 1, SampleType::f32);
  for (int y = 0; y < 120; ++y)
    for (int x = 0; x < 200; ++x) flat.row<float>(y)[x] = 0.5f;
  EXPECT_EQ(count(retarget::salient_objects(flat, flat, Image())), 0);
  EXPECT_THROW(retarget::salient_objects(Image(10, 10, 1, SampleType::u8), flat, Image()), Error);
}

// A textured patch on a plain background is salient, but it is that texture, not an object in it;
// a red disc inside a larger grey texture is an object even where the T-mask covers it.
TEST(KeptRegions, SalientTextureIsNoObjectButADistinctThingInItIs) {
  const int w = 200, h = 120;
  Image photo(w, h, 3, SampleType::f32), tmask(w, h, 1, SampleType::u8), s(w, h, 1, SampleType::f32);
  std::mt19937 rng(9);
  std::uniform_real_distribution<float> u(0.2f, 0.8f);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      float* p = photo.row<float>(y) + 3 * x;
      const bool patch = std::hypot(x - 50.0f, y - 60.0f) < 25.0f;   // texture on a plain host
      const bool field = x >= 110 && x < 190 && y >= 20 && y < 100;  // a larger texture region...
      const bool disc = std::hypot(x - 150.0f, y - 60.0f) < 12.0f;   // ...with a red disc in it
      const float v = patch || field ? u(rng) : 0.5f;
      p[0] = disc ? 0.9f : v, p[1] = disc ? 0.1f : v, p[2] = disc ? 0.1f : v;
      tmask.row<std::uint8_t>(y)[x] = patch || field ? 255 : 0;
      s.row<float>(y)[x] = patch || disc ? 0.9f : 0.1f;
    }
  std::vector<float> strength;
  const Image objects = retarget::salient_objects(s, photo, tmask, {}, &strength);
  EXPECT_EQ(strength.size(), 1u);
  EXPECT_EQ(objects.row<std::uint8_t>(60)[50], 0);
  EXPECT_EQ(objects.row<std::uint8_t>(60)[150], 255);
}

// A Protect mask over part of a pure texture (the whole-image rule re-synthesizes the rest) and
// over a photo with objects: every method returns the protected pixels translated, byte for byte.
TEST(KeptRegions, ProtectedPixelsSurviveEveryMethod) {
  struct Photo {
    const char* name;
    float cx, cy;
  };
  for (const Photo& ph : {Photo{"grass.png", 0.7f, 0.4f}, Photo{"dandelions.jpg", 0.75f, 0.6f}}) {
    const retarget::Photo photo = sample_at_width(ph.name, 200);
    const int w = photo.pixels.width(), h = photo.pixels.height();
    const Image protect = disc_mask(w, h, ph.cx * w, ph.cy * h, 0.1f * h);
    for (ResizeMethod m : {ResizeMethod::scale, ResizeMethod::crop, ResizeMethod::seam, ResizeMethod::multiop,
                           ResizeMethod::synthesis}) {
      for (const auto& [tw, th] : {std::pair{w / 2, h}, std::pair{w * 3 / 5, h * 4 / 5}}) {
        const std::string what = std::string(ph.name) + " " + retarget::to_string(m) + " to " +
                                 std::to_string(tw) + "x" + std::to_string(th);
        retarget::Pipeline p(photo);
        retarget::PipelineEdits edits;
        edits.protect = protect;
        p.set_edits(edits);
        p.set_method(m);
        p.set_target(tw, th);
        p.run({});
        const auto& r = p.results();
        if (m == ResizeMethod::synthesis && std::string(ph.name) == "grass.png") {
          ASSERT_TRUE(r.synthesis);
          EXPECT_TRUE(r.synthesis->whole_image) << "grass should fall under the whole-image rule";
        }
        ASSERT_TRUE(r.result);
        expect_translated(photo.pixels, protect, *r.result,
                          retarget::apply_plan(*r.plan, protect, Resample::nearest), what);
        if (r.tmask) {
          int t_in_protect = 0;
          for (int y = 0; y < h; ++y)
            for (int x = 0; x < w; ++x)
              t_in_protect += protect.row<std::uint8_t>(y)[x] && r.tmask->row<std::uint8_t>(y)[x];
          EXPECT_EQ(t_in_protect, 0) << what << ": protected pixels left in the T-region";
        }
      }
    }
  }
}

TEST(KeptRegions, AProtectedRegionWiderThanTheTargetIsAClearError) {
  const retarget::Photo photo = sample_at_width("dandelions.jpg", 200);
  const int w = photo.pixels.width(), h = photo.pixels.height();
  Image protect(w, h, 1, SampleType::u8);
  for (int y = h / 3; y < h / 2; ++y)
    for (int x = 10; x < w - 10; ++x) protect.row<std::uint8_t>(y)[x] = 255;
  retarget::Pipeline p(photo);
  retarget::PipelineEdits edits;
  edits.protect = protect;
  p.set_edits(edits);
  p.set_method(ResizeMethod::multiop);
  p.set_target(w / 2, h);
  try {
    p.run({});
    FAIL() << "a protected band wider than the target was accepted";
  } catch (const Error& e) {
    EXPECT_EQ(e.kind(), ErrorKind::usage);
    EXPECT_NE(std::string(e.what()).find("protect"), std::string::npos) << e.what();
  }
}
