// OpPlan: replay of every op type, the BackwardMap against the photo, validation, JSON.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <random>
#include <set>
#include <string>
#include <vector>

#include "retarget/error.hpp"
#include "retarget/op_plan.hpp"
#include "retarget/seam_carving.hpp"
#include "support/images.hpp"

using retarget::Axis;
using retarget::CropOp;
using retarget::Error;
using retarget::ErrorKind;
using retarget::Image;
using retarget::OpPlan;
using retarget::Resample;
using retarget::SampleType;
using retarget::ScaleOp;
using retarget::Seam;
using retarget::SeamOp;

using retarget::test::noise_f32;
using retarget::test::smooth_rgb;

namespace {

// Bilinear sample of a 3-channel f32 image at (x, y) in pixel-centre coordinates, clamped.
void bilinear(const Image& img, float x, float y, float out[3]) {
  x = std::clamp(x, 0.0f, static_cast<float>(img.width() - 1));
  y = std::clamp(y, 0.0f, static_cast<float>(img.height() - 1));
  const int x0 = static_cast<int>(std::floor(x)), y0 = static_cast<int>(std::floor(y));
  const int x1 = std::min(x0 + 1, img.width() - 1), y1 = std::min(y0 + 1, img.height() - 1);
  const float fx = x - x0, fy = y - y0;
  for (int c = 0; c < 3; ++c) {
    const float a = img.row<float>(y0)[3 * x0 + c], b = img.row<float>(y0)[3 * x1 + c];
    const float d = img.row<float>(y1)[3 * x0 + c], e = img.row<float>(y1)[3 * x1 + c];
    out[c] = (1 - fy) * ((1 - fx) * a + fx * b) + fy * ((1 - fx) * d + fx * e);
  }
}

// The largest difference between the replayed photo and the source sampled at the BackwardMap.
float replay_error(const OpPlan& plan, const Image& source) {
  const Image result = retarget::apply_plan(plan, source);
  const Image map = retarget::backward_map(plan);
  EXPECT_EQ(result.width(), plan.target_width);
  EXPECT_EQ(result.height(), plan.target_height);
  EXPECT_EQ(map.width(), plan.target_width);
  EXPECT_EQ(map.height(), plan.target_height);
  EXPECT_EQ(map.channels(), 2);
  float worst = 0.0f;
  for (int y = 0; y < result.height(); ++y)
    for (int x = 0; x < result.width(); ++x) {
      const float* m = map.row<float>(y) + 2 * x;
      float s[3];
      bilinear(source, m[0], m[1], s);
      for (int c = 0; c < 3; ++c) worst = std::max(worst, std::abs(result.row<float>(y)[3 * x + c] - s[c]));
    }
  return worst;
}

OpPlan plan_of(int sw, int sh, std::vector<retarget::Op> ops, int tw, int th) {
  OpPlan p;
  p.source_width = sw;
  p.source_height = sh;
  p.target_width = tw;
  p.target_height = th;
  p.method = "multiop";
  p.ops = std::move(ops);
  return p;
}

// Seam ops found on real data, so they have the shape a plan has.
SeamOp removal(int w, int h, int k, Axis axis, unsigned seed) {
  const int along = axis == Axis::width ? w : h, across = axis == Axis::width ? h : w;
  return SeamOp{axis, false,
                retarget::find_seams(noise_f32(along, across, seed, 0.05f, 0.95f),
                                     noise_f32(along, across, seed + 1, 0.05f, 0.95f), k)};
}
SeamOp insertion(int w, int h, int k, Axis axis, unsigned seed) {
  SeamOp op = removal(w, h, k, axis, seed);
  op.insert = true;
  op.seams = retarget::seams_in_source(op.seams, axis == Axis::width ? w : h);
  return op;
}

void expect_same(const OpPlan& a, const OpPlan& b) {
  EXPECT_EQ(a.source_width, b.source_width);
  EXPECT_EQ(a.source_height, b.source_height);
  EXPECT_EQ(a.target_width, b.target_width);
  EXPECT_EQ(a.target_height, b.target_height);
  EXPECT_EQ(a.method, b.method);
  EXPECT_DOUBLE_EQ(a.cost, b.cost);
  ASSERT_EQ(a.ops.size(), b.ops.size());
  for (std::size_t i = 0; i < a.ops.size(); ++i) {
    ASSERT_EQ(a.ops[i].index(), b.ops[i].index());
    if (const auto* c = std::get_if<CropOp>(&a.ops[i])) {
      const auto& d = std::get<CropOp>(b.ops[i]);
      EXPECT_EQ(c->x, d.x);
      EXPECT_EQ(c->y, d.y);
      EXPECT_EQ(c->width, d.width);
      EXPECT_EQ(c->height, d.height);
    } else if (const auto* s = std::get_if<SeamOp>(&a.ops[i])) {
      const auto& t = std::get<SeamOp>(b.ops[i]);
      EXPECT_EQ(s->axis, t.axis);
      EXPECT_EQ(s->insert, t.insert);
      EXPECT_EQ(s->seams, t.seams);
    } else {
      EXPECT_EQ(std::get<ScaleOp>(a.ops[i]).width, std::get<ScaleOp>(b.ops[i]).width);
      EXPECT_EQ(std::get<ScaleOp>(a.ops[i]).height, std::get<ScaleOp>(b.ops[i]).height);
    }
  }
}

template <class F>
void expect_error(ErrorKind kind, F&& f, const std::string& what) {
  try {
    f();
    ADD_FAILURE() << what << ": no error";
  } catch (const Error& e) {
    EXPECT_EQ(e.kind(), kind) << what << ": " << e.what();
    EXPECT_EQ(std::string(e.what()).find('\n'), std::string::npos) << "one line: " << e.what();
  }
}

}  // namespace

// Tolerance: seam ops and crops copy or average two neighbours, which the bilinear sample of the
// map reproduces to rounding; area averaging differs from a sample at the box centre by about
// box^2/24 * f'', below 1e-3 for this image; 2e-3 leaves room for float rounding.
constexpr float kReplayTolerance = 2e-3f;

TEST(OpPlan, EveryOpTypeAgreesWithItsBackwardMap) {
  const int w = 60, h = 40;
  const Image src = smooth_rgb(w, h);
  struct Case {
    const char* name;
    OpPlan plan;
  };
  const Case cases[] = {
      {"crop", plan_of(w, h, {CropOp{7, 5, 30, 20}}, 30, 20)},
      {"remove width", plan_of(w, h, {removal(w, h, 25, Axis::width, 1)}, w - 25, h)},
      {"remove height", plan_of(w, h, {removal(w, h, 15, Axis::height, 3)}, w, h - 15)},
      {"insert width", plan_of(w, h, {insertion(w, h, 30, Axis::width, 5)}, w + 30, h)},
      {"insert height", plan_of(w, h, {insertion(w, h, 40, Axis::height, 7)}, w, h + 40)},
      {"shrink", plan_of(w, h, {ScaleOp{23, 17}}, 23, 17)},
      {"enlarge", plan_of(w, h, {ScaleOp{150, 90}}, 150, 90)},
      {"mixed scale", plan_of(w, h, {ScaleOp{25, 100}}, 25, 100)},
      {"sequence",
       plan_of(w, h, {CropOp{4, 0, 50, 40}, removal(50, 40, 10, Axis::width, 9), ScaleOp{55, 30}}, 55, 30)},
  };
  for (const Case& c : cases) EXPECT_LT(replay_error(c.plan, src), kReplayTolerance) << c.name;
}

TEST(OpPlan, SeamRemovalMapHoldsTheSurvivingPixelsExactly) {
  const int w = 50, h = 30;
  const SeamOp op = removal(w, h, 20, Axis::width, 11);
  const Image map = retarget::backward_map(plan_of(w, h, {op}, w - 20, h));
  const auto source = retarget::seams_in_source(op.seams, w);
  for (int y = 0; y < h; ++y) {
    std::set<int> removed;
    for (const Seam& s : source) removed.insert(s[y]);
    int x = 0;
    for (int sx = 0; sx < w; ++sx) {
      if (removed.count(sx)) continue;
      const float* m = map.row<float>(y) + 2 * x++;
      EXPECT_EQ(m[0], static_cast<float>(sx));
      EXPECT_EQ(m[1], static_cast<float>(y));
    }
  }
}

TEST(OpPlan, NearestReplayMakesNoNewValues) {
  const int w = 40, h = 30;
  Image labels(w, h, 1, SampleType::u8);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x)
      labels.row<std::uint8_t>(y)[x] = static_cast<std::uint8_t>(((x / 7) % 2) * 200 + 10);
  const OpPlan plan = plan_of(w, h, {insertion(w, h, 13, Axis::width, 2), ScaleOp{97, 71}}, 97, 71);
  const Image out = retarget::apply_plan(plan, labels, Resample::nearest);
  for (int y = 0; y < out.height(); ++y)
    for (int x = 0; x < out.width(); ++x) {
      const int v = out.row<std::uint8_t>(y)[x];
      EXPECT_TRUE(v == 10 || v == 210) << v;
    }
}

TEST(OpPlan, JsonRoundTripIsExact) {
  const int w = 40, h = 30;
  OpPlan plan = plan_of(w, h,
                        {CropOp{3, 2, 35, 26}, removal(35, 26, 5, Axis::width, 4),
                         insertion(30, 26, 9, Axis::height, 6), ScaleOp{61, 20}},
                        61, 20);
  plan.cost = 0.123456789012345;
  const std::string json = retarget::plan_to_json(plan);
  const OpPlan back = retarget::plan_from_json(json);
  expect_same(plan, back);
  EXPECT_EQ(retarget::plan_to_json(back), json);
}

TEST(OpPlan, MalformedOrInconsistentJsonIsBadInput) {
  const int w = 10, h = 4;
  const auto doc = [&](const std::string& ops,
                       const std::string& target = "\"target\":{\"width\":10,\"height\":4}",
                       const std::string& version = "1") {
    return "{\"version\":" + version + ",\"source\":{\"width\":" + std::to_string(w) +
           ",\"height\":" + std::to_string(h) + "}," + target + ",\"method\":\"seam\",\"cost\":0,\"ops\":[" +
           ops + "]}";
  };
  // The well-formed baseline loads.
  EXPECT_NO_THROW(retarget::plan_from_json(doc("")));
  EXPECT_NO_THROW(retarget::plan_from_json(
      doc("{\"op\":\"seams\",\"axis\":\"width\",\"insert\":false,\"seams\":[[1,2,2,3]]}",
          "\"target\":{\"width\":9,\"height\":4}")));
  const std::pair<const char*, std::string> bad[] = {
      {"not JSON", "{\"version\":1,"},
      {"not an object", "[1,2,3]"},
      {"wrong version", doc("", "\"target\":{\"width\":10,\"height\":4}", "2")},
      {"missing target", doc("", "\"targets\":{}")},
      {"unknown method",
       "{\"version\":1,\"source\":{\"width\":10,\"height\":4},\"target\":{\"width\":10,\"height\":4},"
       "\"method\":\"warp\",\"ops\":[]}"},
      {"non-integer size", doc("", "\"target\":{\"width\":10.5,\"height\":4}")},
      {"target mismatch", doc("", "\"target\":{\"width\":9,\"height\":4}")},
      {"unknown op", doc("{\"op\":\"rotate\"}")},
      {"crop outside", doc("{\"op\":\"crop\",\"x\":5,\"y\":0,\"width\":6,\"height\":4}",
                           "\"target\":{\"width\":6,\"height\":4}")},
      {"negative crop", doc("{\"op\":\"crop\",\"x\":-1,\"y\":0,\"width\":5,\"height\":4}",
                            "\"target\":{\"width\":5,\"height\":4}")},
      {"seam too short", doc("{\"op\":\"seams\",\"axis\":\"width\",\"insert\":false,\"seams\":[[1,2,2]]}",
                             "\"target\":{\"width\":9,\"height\":4}")},
      {"seam jumps", doc("{\"op\":\"seams\",\"axis\":\"width\",\"insert\":false,\"seams\":[[1,3,3,3]]}",
                         "\"target\":{\"width\":9,\"height\":4}")},
      {"seam outside",
       doc("{\"op\":\"seams\",\"axis\":\"width\",\"insert\":false,\"seams\":[[9,9,9,9],[9,9,9,9]]}",
           "\"target\":{\"width\":8,\"height\":4}")},
      {"insert overlap",
       doc("{\"op\":\"seams\",\"axis\":\"width\",\"insert\":true,\"seams\":[[1,2,3,4],[5,2,7,8]]}",
           "\"target\":{\"width\":12,\"height\":4}")},
      {"bad axis", doc("{\"op\":\"seams\",\"axis\":\"depth\",\"insert\":false,\"seams\":[]}")},
      {"insert not bool", doc("{\"op\":\"seams\",\"axis\":\"width\",\"insert\":1,\"seams\":[]}")},
      {"seam entry", doc("{\"op\":\"seams\",\"axis\":\"width\",\"insert\":false,\"seams\":[[1,2,\"x\",3]]}",
                         "\"target\":{\"width\":9,\"height\":4}")},
      {"huge scale", doc("{\"op\":\"scale\",\"width\":2000000000,\"height\":2000000000}",
                         "\"target\":{\"width\":2000000000,\"height\":2000000000}")},
      {"zero scale",
       doc("{\"op\":\"scale\",\"width\":0,\"height\":4}", "\"target\":{\"width\":0,\"height\":4}")},
  };
  for (const auto& [name, text] : bad)
    expect_error(
        ErrorKind::bad_input, [&] { retarget::plan_from_json(text); }, name);
}

TEST(OpPlan, ApplyRejectsInconsistentPlansAndWrongImages) {
  const int w = 20, h = 10;
  const Image img = smooth_rgb(w, h);
  expect_error(
      ErrorKind::usage, [&] { retarget::apply_plan(plan_of(w, h, {}, w, h), smooth_rgb(w + 1, h)); }, "size");
  expect_error(
      ErrorKind::usage,
      [&] {
        retarget::apply_plan(plan_of(w, h, {CropOp{15, 0, 10, 10}}, 10, 10), img);
      },
      "crop outside");
  expect_error(
      ErrorKind::usage,
      [&] {
        retarget::apply_plan(plan_of(w, h, {ScaleOp{5, 5}}, 6, 5), img);
      },
      "target mismatch");
  SeamOp broken{Axis::width, false, {Seam(h, 0)}};
  broken.seams[0][4] = 2;
  expect_error(
      ErrorKind::usage, [&] { retarget::apply_plan(plan_of(w, h, {broken}, w - 1, h), img); },
      "discontinuous");
  SeamOp too_many{Axis::height, true, std::vector<Seam>(11, Seam(w, 0))};
  expect_error(
      ErrorKind::usage, [&] { retarget::apply_plan(plan_of(w, h, {too_many}, w, h + 11), img); },
      "more than 2x");
  expect_error(
      ErrorKind::usage,
      [&] {
        retarget::backward_map(plan_of(w, h, {ScaleOp{5, 5}}, 6, 5));
      },
      "map");
}

TEST(OpPlan, ReplaysEveryTypeAndChannelCount) {
  const int w = 30, h = 20;
  const OpPlan plan = plan_of(w, h,
                              {CropOp{1, 1, 28, 18}, removal(28, 18, 4, Axis::width, 3),
                               insertion(24, 18, 6, Axis::height, 8), ScaleOp{40, 15}},
                              40, 15);
  for (SampleType t : {SampleType::u8, SampleType::u16, SampleType::f32})
    for (int c = 1; c <= 4; ++c) {
      const Image out = retarget::apply_plan(plan, Image(w, h, c, t));
      EXPECT_EQ(out.width(), 40);
      EXPECT_EQ(out.height(), 15);
      EXPECT_EQ(out.channels(), c);
      EXPECT_EQ(out.type(), t);
    }
}
