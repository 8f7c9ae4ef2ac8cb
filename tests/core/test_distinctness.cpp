// Patch distinctness and the distinct objects: a texture repeats, an object laid on it does not;
// the pipeline keeps such an object whole even near the photo's side, where the global saliency's
// border prior misses it.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <opencv2/imgproc.hpp>
#include <stop_token>
#include <string>
#include <tuple>
#include <variant>
#include <vector>

#include "cv_bridge.hpp"
#include "retarget/distinctness.hpp"
#include "retarget/error.hpp"
#include "retarget/io.hpp"
#include "retarget/op_plan.hpp"
#include "retarget/pipeline.hpp"
#include "retarget/visualize.hpp"
#include "support/images.hpp"
#include "support/moved_whole.hpp"
#include "support/samples.hpp"

using retarget::Error;
using retarget::ErrorKind;
using retarget::Image;
using retarget::Resample;
using retarget::SampleType;

namespace {

Image grass(int width) {  // the sample is grey; the objects are coloured
  return retarget::test::grey_sample_as_rgb("grass.png", width);
}

// A disc of diagonal red and blue stripes (an object with inner contrast) drawn into an RGB u8
// photo; returns its mask.
Image draw_striped_disc(Image& photo, float cx, float cy, float r) {
  Image mask(photo.width(), photo.height(), 1, SampleType::u8);
  for (int y = 0; y < photo.height(); ++y)
    for (int x = 0; x < photo.width(); ++x) {
      if (std::hypot(x - cx, y - cy) > r) continue;
      const bool red = static_cast<int>(std::floor((x + y) / 5.0)) % 2 == 0;
      std::uint8_t* p = photo.row<std::uint8_t>(y) + 3 * x;
      p[0] = red ? 220 : 30, p[1] = 40, p[2] = red ? 40 : 210;
      mask.row<std::uint8_t>(y)[x] = 255;
    }
  return mask;
}

float median_of(const Image& map) {
  std::vector<float> v;
  for (int y = 0; y < map.height(); ++y)
    v.insert(v.end(), map.row<float>(y), map.row<float>(y) + map.width());
  std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(v.size() / 2), v.end());
  return v[v.size() / 2];
}

double mean_in(const Image& map, const Image& mask) {
  double sum = 0.0;
  int n = 0;
  for (int y = 0; y < map.height(); ++y)
    for (int x = 0; x < map.width(); ++x)
      if (mask.row<std::uint8_t>(y)[x]) sum += map.row<float>(y)[x], ++n;
  return n ? sum / n : 0.0;
}

double covered(const Image& objects, const Image& mask) {
  return retarget::test::coverage(objects, mask);
}

}  // namespace

TEST(Distinctness, AnObjectOnATextureIsDistinctAndFoundNearTheSide) {
  Image photo = grass(256);
  const int h = photo.height();
  const Image disc = draw_striped_disc(photo, 22.0f, 0.55f * h, 0.08f * h);
  const Image map = retarget::patch_distinctness(photo);
  ASSERT_EQ(map.width(), photo.width());
  ASSERT_EQ(map.height(), h);
  EXPECT_GT(mean_in(map, disc), 3.0 * median_of(map));
  std::vector<float> strength;
  Image labels;
  const Image objects = retarget::distinct_objects(map, {}, &strength, &labels);
  ASSERT_FALSE(strength.empty());
  EXPECT_GE(covered(objects, disc), 0.95);
  EXPECT_LE(strength.size(), 3u) << "grass itself is no object";
  const int label = labels.row<std::uint16_t>(static_cast<int>(0.55f * h))[22];
  ASSERT_GT(label, 0);
  EXPECT_FLOAT_EQ(strength[static_cast<std::size_t>(label - 1)], 1.0f)
      << "the disc is the most distinct thing";
}

TEST(Distinctness, AnExactlyRepeatingTextureHasNothingDistinct) {
  const Image g = grass(256);
  Image tiled(240, 160, 3, SampleType::u8);
  for (int y = 0; y < tiled.height(); ++y)
    for (int x = 0; x < tiled.width(); ++x)
      std::memcpy(tiled.row<std::uint8_t>(y) + 3 * x, g.row<std::uint8_t>(40 + y % 40) + 3 * (60 + x % 40),
                  3);
  const Image map = retarget::patch_distinctness(tiled);
  float worst = 0.0f;
  for (int y = 8; y < tiled.height() - 8; ++y)
    for (int x = 8; x < tiled.width() - 8; ++x) worst = std::max(worst, map.row<float>(y)[x]);
  EXPECT_LT(worst, 0.5f) << "every patch has an exact copy one period away";
  std::vector<float> strength;
  const Image objects = retarget::distinct_objects(map, {}, &strength);
  EXPECT_TRUE(strength.empty());
}

TEST(Distinctness, RejectsBadInputAndStopsWhenCancelled) {
  EXPECT_THROW(retarget::patch_distinctness(Image()), Error);
  const Image photo = grass(64);
  retarget::DistinctnessOptions even;
  even.patch = 6;
  EXPECT_THROW(retarget::patch_distinctness(photo, even), Error);
  retarget::DistinctnessOptions wide;
  wide.exclusion = 0.9f;
  EXPECT_THROW(retarget::patch_distinctness(photo, wide), Error);
  EXPECT_THROW(retarget::distinct_objects(Image(8, 8, 1, SampleType::u8)), Error);
  retarget::DistinctObjectOptions bad;
  bad.max_area = bad.min_area / 2;
  EXPECT_THROW(retarget::distinct_objects(Image(8, 8, 1, SampleType::f32), bad), Error);

  std::stop_source stop;
  stop.request_stop();
  retarget::JobControl job;
  job.stop = stop.get_token();
  try {
    retarget::patch_distinctness(photo, {}, job);
    ADD_FAILURE() << "no cancellation";
  } catch (const Error& e) {
    EXPECT_EQ(e.kind(), ErrorKind::cancelled);
  }
}

// The disc near the left side of a grass photo (the whole-image rule re-synthesizes everything
// else) comes out of the synthesis pixel for pixel, translated.
TEST(Distinctness, ThePipelineKeepsADistinctObjectWhole) {
  const int w = 240;
  Image pixels = grass(w);
  const int h = pixels.height();
  const Image disc = draw_striped_disc(pixels, 20.0f, 0.5f * h, 0.08f * h);
  const auto k = retarget::test::through_pipeline(pixels, disc, retarget::ResizeMethod::synthesis, w / 2, h);
  ASSERT_TRUE(k.complete);
  EXPECT_GE(k.as_object, 0.95);
  EXPECT_GE(k.as_rigid, 0.95) << "the plan did not move the object as one piece";
  EXPECT_EQ(k.moved, "");
}

// A banded pole with a crossbar, 2 px wide, drawn into an RGB u8 photo; returns its mask.
Image draw_pole(Image& photo, int x, int y0, int y1, int bar_y, int bar_w) {
  Image mask(photo.width(), photo.height(), 1, SampleType::u8);
  const auto paint = [&](int px, int py) {
    const bool light = (py / 8) % 2 == 0;
    std::uint8_t* p = photo.row<std::uint8_t>(py) + 3 * px;
    p[0] = light ? 200 : 40, p[1] = light ? 180 : 40, p[2] = light ? 126 : 200;
    mask.row<std::uint8_t>(py)[px] = 255;
  };
  for (int y = y0; y < y1; ++y)
    for (int dx = 0; dx < 2; ++dx) paint(x + dx, y);
  for (int y = bar_y; y < bar_y + 4; ++y)
    for (int px = x + 1 - bar_w / 2; px < x + 1 + bar_w / 2; ++px) paint(px, y);
  return mask;
}

// The coffee's cup and saucer are one salient object, too wide to keep at half the width. A disc
// on the saucer and a pole standing on it are still kept: the pole joined the cup as a part of it
// and is kept in its place; the disc is kept before a wider thin highlight on the spoon.
TEST(Distinctness, ObjectsOnATooLargeObjectAreStillKept) {
  const Image coffee = retarget::test::sample_at_width("coffee.jpg", 500).pixels;
  const int w = coffee.width(), h = coffee.height();
  Image with_pole = coffee;
  const Image pole = draw_pole(with_pole, 107, 179, 329, 205, 32);
  Image with_disc = coffee;
  const Image disc = draw_striped_disc(with_disc, 0.15f * w, 0.62f * h, 0.06f * h);
  for (const auto& [pixels, mask, what] :
       {std::tuple{with_pole, pole, "pole"}, std::tuple{with_disc, disc, "disc"}}) {
    const auto k =
        retarget::test::through_pipeline(pixels, mask, retarget::ResizeMethod::synthesis, w / 2, h);
    ASSERT_TRUE(k.complete) << what;
    EXPECT_GE(k.as_object, 0.95) << what;
    EXPECT_GE(k.as_rigid, 0.95) << "the " << what << " was squeezed with the saucer";
    EXPECT_EQ(k.moved, "") << what;
  }
}

// Objects stay rigid only while the rest of the photo keeps a fair share of its width: two discs
// on grass both fit 150 of 240 columns and are both kept; in 120 columns the rest would be
// squeezed to a sixth beside them, so only one is kept rigid.
TEST(Distinctness, ObjectsLeaveTheRestOfThePhotoAShare) {
  const int w = 240;
  Image pixels = grass(w);
  const int h = pixels.height();
  const Image left = draw_striped_disc(pixels, 50.0f, 0.5f * h, 0.08f * h);
  Image right(w, h, 1, SampleType::u8);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      if (std::hypot(x - 185.0f, y - 0.4f * h) > 0.08f * h) continue;
      const bool green = static_cast<int>(std::floor((x - y) / 4.0)) % 2 == 0;
      std::uint8_t* p = pixels.row<std::uint8_t>(y) + 3 * x;
      p[0] = green ? 40 : 235, p[1] = green ? 200 : 215, p[2] = green ? 60 : 20;
      right.row<std::uint8_t>(y)[x] = 255;
    }
  retarget::Photo photo;
  photo.pixels = pixels;
  retarget::Pipeline p(photo);
  p.set_method(retarget::ResizeMethod::multiop);
  p.set_target(150, h);
  p.run({});
  ASSERT_TRUE(p.results().objects && p.results().rigid);
  ASSERT_GE(covered(*p.results().objects, left), 0.95);
  ASSERT_GE(covered(*p.results().objects, right), 0.95);
  EXPECT_GE(covered(*p.results().rigid, left), 0.95);
  EXPECT_GE(covered(*p.results().rigid, right), 0.95);
  p.set_target(120, h);
  p.run({});
  const Image& rigid = *p.results().rigid;
  EXPECT_EQ(static_cast<int>(covered(rigid, left) >= 0.95) + static_cast<int>(covered(rigid, right) >= 0.95),
            1)
      << "left " << covered(rigid, left) << ", right " << covered(rigid, right);
}

// Texels beside a plain sky and half texels at the sides are distinct, not salient: a crop may
// leave one out whole rather than scale the photo to keep them all, but never cuts one. Before,
// `--method crop` on this lattice cropped 26 columns and scaled the rest to half its width.
TEST(Distinctness, ACropLeavesAnObjectOutWholeRatherThanSqueezeThePhoto) {
  const Image pixels = retarget::test::sample_at_width("disc_lattice.jpg", 500).pixels;
  const int w = pixels.width(), h = pixels.height();
  retarget::Photo photo;
  photo.pixels = pixels;
  retarget::Pipeline pipeline(photo);
  pipeline.set_method(retarget::ResizeMethod::crop);
  pipeline.set_target(w / 2, h);
  pipeline.run({});
  const retarget::PipelineResults& r = pipeline.results();
  ASSERT_TRUE(r.objects && r.plan && r.result);
  ASSERT_GT(cv::countNonZero(retarget::detail::as_mat(*r.objects)), 0) << "no texel was taken as an object";
  for (const auto& op : r.plan->ops)
    EXPECT_FALSE(std::holds_alternative<retarget::ScaleOp>(op)) << "the crop scaled the photo";
  // Every object is in the result whole or not at all.
  cv::Mat labels;
  const int n = cv::connectedComponents(retarget::detail::as_mat(*r.objects), labels, 8, CV_32S);
  for (int k = 1; k < n; ++k) {
    Image object(w, h, 1, SampleType::u8);
    retarget::detail::as_mat(object).setTo(255, labels == k);
    const Image moved = retarget::apply_plan(*r.plan, object, Resample::nearest);
    if (cv::countNonZero(retarget::detail::as_mat(moved)) == 0) continue;
    EXPECT_EQ(retarget::test::moved_whole(pixels, object, *r.plan, *r.result), "") << "object " << k;
  }
}

// A shaded ball with two seams (as on a tennis ball) and a highlight, drawn into an RGB u8 photo
// in the colours given; returns its mask.
Image draw_ball(Image& photo, int cx, int cy, int r) {
  Image mask(photo.width(), photo.height(), 1, SampleType::u8);
  cv::Mat p = retarget::detail::as_mat(photo), m = retarget::detail::as_mat(mask);
  cv::Mat ball = p.clone();  // drawn whole, then copied inside the ball's outline
  cv::circle(m, {cx, cy}, r, 255, -1, cv::LINE_8);
  cv::circle(ball, {cx, cy}, r, cv::Scalar(185, 9, 131), -1, cv::LINE_8);
  cv::circle(ball, {cx - r / 6, cy - r / 6}, static_cast<int>(r * 0.8), cv::Scalar(247, 12, 175), -1,
             cv::LINE_8);
  for (const auto& [sx, a0] : {std::pair{cx + r, 90}, std::pair{cx - r, 270}})
    cv::ellipse(ball, {sx, cy}, {static_cast<int>(r * 0.6), static_cast<int>(r * 1.1)}, 0, a0, a0 + 180,
                cv::Scalar(188, 229, 89), std::max(1, r / 5), cv::LINE_8);
  cv::circle(ball, {cx - r * 2 / 5, cy - r * 2 / 5}, std::max(1, r / 5), cv::Scalar(245, 245, 245), -1,
             cv::LINE_8);
  ball.copyTo(p, m);
  return mask;
}

// A ball touching the coffee's saucer rim is one distinct candidate with the rim; its core, the
// most distinct part of that object, is the ball alone.
TEST(Distinctness, AnObjectsCoreIsItsMostDistinctPart) {
  Image photo = retarget::test::sample_at_width("coffee.jpg", 500).pixels;
  const int h = photo.height();
  const Image disc = draw_ball(photo, 77, 268, 11);
  const Image map = retarget::patch_distinctness(photo);
  std::vector<float> strength;
  Image labels;
  retarget::distinct_objects(map, {}, &strength, &labels);
  std::vector<int> core_object;
  const Image cores = retarget::distinct_cores(map, labels, {}, &core_object);
  ASSERT_EQ(cores.type(), SampleType::u16);
  ASSERT_EQ(cores.width(), photo.width());
  const int on = labels.row<std::uint16_t>(268)[77];
  const int core = cores.row<std::uint16_t>(268)[77];
  ASSERT_GT(on, 0) << "the ball is a distinct object";
  ASSERT_GT(core, 0) << "the ball is a core of it";
  ASSERT_LE(static_cast<std::size_t>(core), core_object.size());
  EXPECT_EQ(core_object[static_cast<std::size_t>(core - 1)], on);
  long in_core = 0, in_object = 0, disc_in_core = 0, disc_area = 0;
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < photo.width(); ++x) {
      const bool d = disc.row<std::uint8_t>(y)[x] != 0;
      in_core += cores.row<std::uint16_t>(y)[x] == core;
      in_object += labels.row<std::uint16_t>(y)[x] == on;
      disc_area += d;
      disc_in_core += d && cores.row<std::uint16_t>(y)[x] == core;
    }
  EXPECT_GE(static_cast<double>(disc_in_core) / disc_area, 0.95);
  EXPECT_LT(in_core, in_object / 2) << "the object took in the rim; its core did not";
  EXPECT_LT(in_core, 3 * disc_area);

  EXPECT_THROW(retarget::distinct_cores(map, Image(8, 8, 1, SampleType::u16)), Error);
  EXPECT_THROW(retarget::distinct_cores(map, Image(map.width(), h, 1, SampleType::u8)), Error);
  retarget::DistinctObjectOptions bad;
  bad.core_fraction = 1.5f;
  EXPECT_THROW(retarget::distinct_cores(map, labels, bad), Error);
  retarget::DistinctObjectOptions bad_share;
  bad_share.max_core_share = -0.1f;
  EXPECT_THROW(retarget::distinct_cores(map, labels, bad_share), Error);
}

// The same ball through the pipeline at half the width: the saucer rim it touches is too wide to
// keep, but the ball, its core, is kept rigid and moved pixel for pixel.
TEST(Distinctness, ACoreIsKeptWhenItsObjectIsTooLarge) {
  Image pixels = retarget::test::sample_at_width("coffee.jpg", 500).pixels;
  const int w = pixels.width(), h = pixels.height();
  const Image disc = draw_ball(pixels, 77, 268, 11);
  const auto k = retarget::test::through_pipeline(pixels, disc, retarget::ResizeMethod::synthesis, w / 2, h);
  ASSERT_TRUE(k.complete);
  EXPECT_GE(k.as_object, 0.95);
  EXPECT_GE(k.as_rigid, 0.95) << "the ball was squeezed with the rim";
  EXPECT_EQ(k.moved, "");
}

// The coffee photo laid on grass is distinct as a whole, but too large to be an object; a ball on
// its cup is the one object-sized part of it that stands out, and is found. Without the split
// (core_fraction 1) it is lost in the picture. The ball, more distinct than anything else, does
// not raise the bar for a fainter grey disc on the grass. Through the pipeline the ball is kept
// rigid and moved pixel for pixel.
TEST(Distinctness, AnObjectIsFoundInsideATooLargeDistinctRegion) {
  Image photo = grass(500);
  retarget::test::paste(photo, retarget::test::sample_at_width("coffee.jpg", 250).pixels, 125, 60);
  const int w = photo.width(), h = photo.height();
  const Image ball = draw_ball(photo, 244, 184, 11);
  cv::Mat pixels = retarget::detail::as_mat(photo);
  cv::circle(pixels, {70, 420}, 16, cv::Scalar(60, 60, 60), -1);
  cv::circle(pixels, {70, 420}, 8, cv::Scalar(195, 195, 195), -1);
  const Image map = retarget::patch_distinctness(photo);
  Image labels;
  retarget::distinct_objects(map, {}, nullptr, &labels);
  EXPECT_GT(labels.row<std::uint16_t>(420)[70], 0) << "the grey disc on the grass";
  const auto object_at_ball = [&](const retarget::DistinctObjectOptions& o) {
    Image labels;
    retarget::distinct_objects(map, o, nullptr, &labels);
    const int label = labels.row<std::uint16_t>(184)[244];
    long area = 0, on_ball = 0, ball_area = 0;
    for (int y = 0; y < h; ++y)
      for (int x = 0; x < w; ++x) {
        const bool b = ball.row<std::uint8_t>(y)[x] != 0;
        const bool l = label && labels.row<std::uint16_t>(y)[x] == label;
        area += l, ball_area += b, on_ball += b && l;
      }
    return std::pair{static_cast<double>(on_ball) / ball_area, static_cast<double>(area) / ball_area};
  };
  const auto [covered_ball, relative_area] = object_at_ball({});
  EXPECT_GE(covered_ball, 0.95);
  EXPECT_LT(relative_area, 4.0) << "the object is the ball, not the picture around it";
  retarget::DistinctObjectOptions unsplit;
  unsplit.core_fraction = 1.0f;
  EXPECT_LT(object_at_ball(unsplit).first, 0.5);

  const auto k = retarget::test::through_pipeline(photo, ball, retarget::ResizeMethod::synthesis, w / 2, h);
  ASSERT_TRUE(k.complete);
  EXPECT_GE(k.as_rigid, 0.95);
  EXPECT_EQ(k.moved, "");
}

// The coffee's cup, the photo's subject, is too wide to keep at half the width. Two balls on the
// table beside it, in its rows, would both fit the share the rest keeps elsewhere, but kept rigid
// both they would push the squeeze onto the cup: beside it the rest keeps 40% of its width, so
// one ball is kept and the cup keeps 40% of its width or more.
TEST(Distinctness, ObjectsBesideATooLargeSubjectLeaveItAShare) {
  Image pixels = retarget::test::sample_at_width("coffee.jpg", 500).pixels;
  const int w = pixels.width(), h = pixels.height();
  const Image left = draw_ball(pixels, 45, h * 35 / 100, 20);
  const Image right = draw_ball(pixels, 455, h * 40 / 100, 20);
  retarget::Photo photo;
  photo.pixels = pixels;
  retarget::Pipeline p(photo);
  p.set_method(retarget::ResizeMethod::multiop);
  p.set_target(w / 2, h);
  p.run({});
  const retarget::PipelineResults& r = p.results();
  ASSERT_TRUE(r.objects && r.rigid && r.plan);
  ASSERT_GE(covered(*r.objects, left), 0.95);
  ASSERT_GE(covered(*r.objects, right), 0.95);
  EXPECT_EQ(
      static_cast<int>(covered(*r.rigid, left) >= 0.95) + static_cast<int>(covered(*r.rigid, right) >= 0.95),
      1)
      << "left " << covered(*r.rigid, left) << ", right " << covered(*r.rigid, right);
  // The cup: the detected object under its centre, and its width in the result row by row.
  Image cup(w, h, 1, SampleType::u8);
  cv::Mat objects = retarget::detail::as_mat(*r.objects), component;
  cv::connectedComponents(objects, component, 8, CV_32S);
  const int cup_label = component.at<int>(h / 3, w / 2);
  ASSERT_GT(cup_label, 0) << "the cup is an object";
  retarget::detail::as_mat(cup).setTo(255, component == cup_label);
  ASSERT_LT(covered(*r.rigid, cup), 0.5) << "the cup is too large to keep";
  const Image moved = retarget::apply_plan(*r.plan, cup, Resample::nearest);
  long before = 0, after = 0;
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) before += cup.row<std::uint8_t>(y)[x] != 0;
  for (int y = 0; y < moved.height(); ++y)
    for (int x = 0; x < moved.width(); ++x) after += moved.row<std::uint8_t>(y)[x] != 0;
  EXPECT_GE(static_cast<double>(after) / before, 0.4) << "the cup was squeezed beside the discs";
}
