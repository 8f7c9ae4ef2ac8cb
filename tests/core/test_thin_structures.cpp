// Thin structures: a pole or a slanted tripod leg on grass is found; edges, wide bars, lines across
// the whole photo and textures of many lines are not; the pipeline moves a pole on grass through
// the whole-image synthesis pixel for pixel.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <cstring>
#include <string>
#include <vector>

#include "retarget/error.hpp"
#include "retarget/io.hpp"
#include "retarget/op_plan.hpp"
#include "retarget/pipeline.hpp"
#include "retarget/thin_structures.hpp"
#include "retarget/visualize.hpp"
#include "support/images.hpp"
#include "support/moved_whole.hpp"
#include "support/samples.hpp"

using retarget::Image;
using retarget::Resample;
using retarget::SampleType;

namespace {

Image grass_rgb(int width) {
  return retarget::test::grey_sample_as_rgb("grass.png", width);
}

// A line `width` pixels wide from (x0, y0) to (x1, y1), in bands of two colours along it (a
// painted post), drawn into an RGB u8 photo; returns its mask.
Image draw_post(Image& photo, float x0, float y0, float x1, float y1, float width) {
  Image mask(photo.width(), photo.height(), 1, SampleType::u8);
  const float dx = x1 - x0, dy = y1 - y0, length = std::hypot(dx, dy);
  for (int y = 0; y < photo.height(); ++y)
    for (int x = 0; x < photo.width(); ++x) {
      const float along = ((x - x0) * dx + (y - y0) * dy) / length;
      const float across = std::abs((x - x0) * dy - (y - y0) * dx) / length;
      if (along < 0.0f || along > length || across > width / 2.0f) continue;
      const bool yellow = static_cast<int>(along / 7.0f) % 2 == 0;
      std::uint8_t* p = photo.row<std::uint8_t>(y) + 3 * x;
      p[0] = yellow ? 235 : 200, p[1] = yellow ? 205 : 30, p[2] = yellow ? 30 : 40;
      mask.row<std::uint8_t>(y)[x] = 255;
    }
  return mask;
}

double covered(const Image& found, const Image& mask) {
  return retarget::test::coverage(found, mask);
}

int count_set(const Image& mask) {
  int n = 0;
  for (int y = 0; y < mask.height(); ++y)
    for (int x = 0; x < mask.width(); ++x) n += mask.row<std::uint8_t>(y)[x] != 0;
  return n;
}

Image grey_ground(int w, int h, std::uint8_t level) {
  Image img(w, h, 3, SampleType::u8);
  std::memset(img.data(), level, img.size_bytes());
  return img;
}

}  // namespace

TEST(ThinStructures, APoleAndASlantedLegOnGrassAreFound) {
  Image photo = grass_rgb(320);
  const float h = static_cast<float>(photo.height());
  const Image pole = draw_post(photo, 60.0f, 0.3f * h, 60.0f, 0.75f * h, 3.0f);
  const float lean = std::tan(18.0f * 3.14159265f / 180.0f) * 0.4f * h;  // 18 degrees off vertical
  const Image leg = draw_post(photo, 200.0f, 0.45f * h, 200.0f + lean, 0.85f * h, 3.0f);
  std::vector<float> strength;
  Image labels;
  const Image found = retarget::thin_structures(photo, Image(), {}, &strength, &labels);
  ASSERT_EQ(found.width(), photo.width());
  ASSERT_EQ(labels.height(), photo.height());
  EXPECT_GE(covered(found, pole), 0.9);
  EXPECT_GE(covered(found, leg), 0.8);
  EXPECT_LE(strength.size(), 4u) << "grass blades are no structures";
  const int pole_label = labels.row<std::uint16_t>(static_cast<int>(0.5f * h))[60];
  const int leg_label =
      labels.row<std::uint16_t>(static_cast<int>(0.65f * h))[static_cast<int>(200 + lean / 2)];
  EXPECT_GT(pole_label, 0);
  EXPECT_GT(leg_label, 0);
  EXPECT_NE(pole_label, leg_label) << "two structures, not one";
  for (float s : strength) EXPECT_TRUE(s > 0.0f && s <= 1.0f);
  // Most of the photo is left alone.
  EXPECT_LT(count_set(found), 6 * (count_set(pole) + count_set(leg)));

  // Inside the T-region (all of this photo) a structure must stand out from the texture's own
  // busiest lines: these do, by far; none would where the bar is set above them.
  Image all_texture(photo.width(), photo.height(), 1, SampleType::u8);
  std::memset(all_texture.data(), 255, all_texture.size_bytes());
  EXPECT_GE(covered(retarget::thin_structures(photo, all_texture, {}, &strength), pole), 0.9);
  retarget::ThinStructureOptions strict;
  strict.texture_ratio = 20.0f;
  retarget::thin_structures(photo, all_texture, strict, &strength);
  EXPECT_TRUE(strength.empty());
  retarget::thin_structures(photo, Image(), strict, &strength);
  EXPECT_FALSE(strength.empty()) << "the bar applies inside the T-region only";
}

TEST(ThinStructures, EdgesBarsWholeLinesAndTexturesOfLinesAreNone) {
  const int w = 240, h = 180;
  Image photo = grey_ground(w, h, 90);
  for (int y = 0; y < h; ++y) std::memset(photo.row<std::uint8_t>(y) + 3 * 120, 200, 3 * 120);  // an edge
  draw_post(photo, 60.0f, 40.0f, 60.0f, 130.0f, 24.0f);                 // a bar too wide to be thin
  draw_post(photo, 180.0f, 0.0f, 180.0f, static_cast<float>(h), 3.0f);  // a line across the photo
  std::vector<float> strength;
  retarget::thin_structures(photo, Image(), {}, &strength);
  EXPECT_TRUE(strength.empty()) << strength.size() << " structures";

  Image fence = grey_ground(w, h, 120);  // a texture of posts
  for (int k = 0; k < 12; ++k) draw_post(fence, 10.0f + 20.0f * k, 50.0f, 10.0f + 20.0f * k, 140.0f, 3.0f);
  retarget::thin_structures(fence, Image(), {}, &strength);
  EXPECT_TRUE(strength.empty()) << strength.size() << " structures";
  Image one_post = grey_ground(w, h, 120);
  const Image post = draw_post(one_post, 110.0f, 50.0f, 110.0f, 140.0f, 3.0f);
  EXPECT_GE(covered(retarget::thin_structures(one_post, Image(), {}, &strength), post), 0.95);
  EXPECT_EQ(strength.size(), 1u);
}

TEST(ThinStructures, RejectsBadInput) {
  EXPECT_THROW(retarget::thin_structures(Image(), Image()), retarget::Error);
  EXPECT_THROW(retarget::thin_structures(grey_ground(32, 32, 100), Image(16, 16, 1, SampleType::u8)),
               retarget::Error);
  const Image photo = grey_ground(32, 32, 100);
  retarget::ThinStructureOptions bad;
  bad.max_length = bad.min_length / 2;
  EXPECT_THROW(retarget::thin_structures(photo, Image(), bad), retarget::Error);
  bad = {};
  bad.max_offset = 0;
  EXPECT_THROW(retarget::thin_structures(photo, Image(), bad), retarget::Error);
  bad = {};
  bad.min_fill = std::nanf("");
  EXPECT_THROW(retarget::thin_structures(photo, Image(), bad), retarget::Error);
}

// A post on grass (the whole-image rule re-synthesizes everything else) comes out of the
// synthesis at half the width pixel for pixel, translated.
TEST(ThinStructures, ThePipelineKeepsAPostWhole) {
  const int w = 240;
  Image pixels = grass_rgb(w);
  const int h = pixels.height();
  const Image post = draw_post(pixels, 30.0f, 0.3f * h, 30.0f, 0.75f * h, 3.0f);
  const auto k = retarget::test::through_pipeline(pixels, post, retarget::ResizeMethod::synthesis, w / 2, h);
  ASSERT_TRUE(k.complete);
  EXPECT_GE(k.as_object, 0.95);
  ASSERT_GE(k.as_rigid, 0.95) << "the plan did not move the post as one piece";
  EXPECT_EQ(k.moved, "");
}
