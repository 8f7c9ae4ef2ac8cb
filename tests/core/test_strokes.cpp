// Stroke rasterization: the brush profile, resolution independence, tool semantics and order.
#include <gtest/gtest.h>

#include <cstdint>

#include "retarget/error.hpp"
#include "retarget/strokes.hpp"
#include "support/images.hpp"

using retarget::Image;
using retarget::SampleType;
using retarget::Stroke;
using retarget::StrokeTool;

using retarget::test::filled;

namespace {

Stroke line(StrokeTool tool, float x0, float y0, float x1, float y1, float radius, float hardness = 1.0f) {
  Stroke s;
  s.tool = tool;
  s.radius = radius;
  s.hardness = hardness;
  s.points = {{x0, y0}, {x1, y1}};
  return s;
}

}  // namespace

TEST(Strokes, CoverageFollowsHardnessProfile) {
  const Stroke s = line(StrokeTool::protect, 10, 10, 10, 10, 10.0f, 0.5f);
  EXPECT_FLOAT_EQ(retarget::stroke_coverage(s, 10, 10, 1.0f), 1.0f);
  EXPECT_FLOAT_EQ(retarget::stroke_coverage(s, 14, 10, 1.0f), 1.0f);       // inside the hard core (5 px)
  EXPECT_NEAR(retarget::stroke_coverage(s, 17.5f, 10, 1.0f), 0.5f, 1e-5);  // half way through the falloff
  EXPECT_FLOAT_EQ(retarget::stroke_coverage(s, 21, 10, 1.0f), 0.0f);
}

TEST(Strokes, TAddPaintsExactlyTheBrushFootprint) {
  Image tmask(60, 40, 1, SampleType::u8);
  const Stroke s = line(StrokeTool::tmask_add, 10, 20, 50, 20, 5.0f);
  retarget::apply_strokes({s}, 1.0f, &tmask, nullptr);
  for (int y = 0; y < 40; ++y)
    for (int x = 0; x < 60; ++x) {
      const float c = retarget::stroke_coverage(s, x, y, 1.0f);
      EXPECT_EQ(tmask.row<std::uint8_t>(y)[x], c >= 0.5f ? 255 : 0) << x << "," << y;
    }
  EXPECT_EQ(tmask.row<std::uint8_t>(20)[30], 255);
  EXPECT_EQ(tmask.row<std::uint8_t>(10)[30], 0);
}

TEST(Strokes, LaterStrokesWinAndToolsTouchOnlyTheirMap) {
  Image tmask(40, 40, 1, SampleType::u8);
  Image sig = filled(40, 40, 0.3f);
  const std::vector<Stroke> strokes = {line(StrokeTool::tmask_add, 5, 20, 35, 20, 6.0f),
                                       line(StrokeTool::tmask_remove, 20, 5, 20, 35, 3.0f)};
  retarget::apply_strokes(strokes, 1.0f, &tmask, &sig);
  EXPECT_EQ(tmask.row<std::uint8_t>(20)[10], 255);
  EXPECT_EQ(tmask.row<std::uint8_t>(20)[20], 0);  // erased by the later stroke
  for (int y = 0; y < 40; ++y)
    for (int x = 0; x < 40; ++x) EXPECT_FLOAT_EQ(sig.row<float>(y)[x], 0.3f);
}

TEST(Strokes, ProtectAndDiscardReachExactValuesInTheCore) {
  Image sig = filled(50, 50, 0.4f);
  retarget::apply_strokes({line(StrokeTool::protect, 10, 10, 10, 10, 6.0f, 0.5f),
                           line(StrokeTool::discard, 40, 40, 40, 40, 6.0f, 0.5f)},
                          1.0f, nullptr, &sig);
  EXPECT_EQ(sig.row<float>(10)[10], 1.0f);
  EXPECT_EQ(sig.row<float>(40)[40], 0.0f);
  const float edge_protect = sig.row<float>(10)[14];  // in the falloff: between 0.4 and 1
  EXPECT_GT(edge_protect, 0.4f);
  EXPECT_LT(edge_protect, 1.0f);
  EXPECT_FLOAT_EQ(sig.row<float>(25)[25], 0.4f);  // untouched between the dabs
}

TEST(Strokes, ResolutionIndependent) {
  const Stroke s = line(StrokeTool::tmask_add, 100, 100, 300, 180, 24.0f);
  Image full(400, 300, 1, SampleType::u8), quarter(100, 75, 1, SampleType::u8);
  retarget::apply_strokes({s}, 1.0f, &full, nullptr);
  retarget::apply_strokes({s}, 0.25f, &quarter, nullptr);
  int agree = 0, total = 0;
  for (int y = 0; y < 75; ++y)
    for (int x = 0; x < 100; ++x) {
      ++total;
      agree += (quarter.row<std::uint8_t>(y)[x] != 0) == (full.row<std::uint8_t>(4 * y)[4 * x] != 0);
    }
  EXPECT_GT(agree, total * 0.98);
}

TEST(Strokes, RasterizeAndValidate) {
  const Image cov = retarget::rasterize_strokes({line(StrokeTool::protect, 5, 5, 5, 5, 3.0f)}, 20, 20, 1.0f);
  EXPECT_EQ(cov.row<std::uint8_t>(5)[5], 255);
  EXPECT_EQ(cov.row<std::uint8_t>(15)[15], 0);
  Image wrong(10, 10, 3, SampleType::u8);
  EXPECT_THROW(retarget::apply_strokes({}, 1.0f, &wrong, nullptr), retarget::Error);
}
