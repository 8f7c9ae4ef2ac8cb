// Target-size arithmetic: pixels and percent, the aspect lock, clamping, the command line's specs.
#include <gtest/gtest.h>

#include "target_size.hpp"

namespace {

using studio::SizeSpec;
using studio::TargetSize;

TEST(TargetSize, StartsAtTheSourceSizeUnlocked) {
  TargetSize t(500, 281);
  EXPECT_EQ(t.width_px(), 500);
  EXPECT_EQ(t.height_px(), 281);
  EXPECT_FALSE(t.aspect_locked());  // retargeting changes the aspect ratio
  EXPECT_TRUE(t.is_identity());
}

TEST(TargetSize, AspectLockKeepsProportionsInPixels) {
  TargetSize t(500, 281);
  t.set_aspect_locked(true);
  t.set_width_px(400);
  EXPECT_EQ(t.height_px(), 225);  // 400 * 281 / 500 = 224.8
  t.set_height_px(562);
  EXPECT_EQ(t.width_px(), 1000);
  EXPECT_DOUBLE_EQ(t.width_percent(), 200.0);
}

TEST(TargetSize, UnlockedAxesAreIndependent) {
  TargetSize t(500, 281);
  t.set_aspect_locked(false);
  t.set_width_px(300);
  EXPECT_EQ(t.height_px(), 281);
  t.set_height_percent(50);
  EXPECT_EQ(t.width_px(), 300);
  EXPECT_EQ(t.height_px(), 141);  // 140.5 rounds up
}

TEST(TargetSize, PercentStaysAsTypedAndLockFollows) {
  TargetSize t(600, 400);
  t.set_aspect_locked(true);
  t.set_width_percent(33.3);
  EXPECT_DOUBLE_EQ(t.width_percent(), 33.3);
  EXPECT_DOUBLE_EQ(t.height_percent(), 33.3);
  EXPECT_EQ(t.width_px(), 200);   // 199.8
  EXPECT_EQ(t.height_px(), 133);  // 133.2
}

TEST(TargetSize, LockingSnapsHeightToWidth) {
  TargetSize t(400, 200);
  t.set_aspect_locked(false);
  t.set_width_px(200);
  t.set_height_px(180);
  t.set_aspect_locked(true);
  EXPECT_EQ(t.width_px(), 200);
  EXPECT_EQ(t.height_px(), 100);
}

TEST(TargetSize, ClampsToOneAndFourTimesTheSource) {
  TargetSize t(100, 50);
  t.set_aspect_locked(false);
  t.set_width_px(0);
  EXPECT_EQ(t.width_px(), 1);
  t.set_width_px(100000);
  EXPECT_EQ(t.width_px(), 400);
  t.set_height_percent(1000);
  EXPECT_EQ(t.height_px(), 200);
  EXPECT_DOUBLE_EQ(t.height_percent(), 400.0);
  t.set_height_percent(-5);
  EXPECT_EQ(t.height_px(), 1);
}

TEST(TargetSize, SetPixelsFromASessionKeepsLockOnlyWhenProportional) {
  TargetSize t(500, 281);
  t.set_pixels(400, 225);
  EXPECT_FALSE(t.aspect_locked());  // it was off and stays off
  t.set_aspect_locked(true);
  t.set_pixels(400, 225);
  EXPECT_TRUE(t.aspect_locked());
  t.set_pixels(400, 281);
  EXPECT_FALSE(t.aspect_locked());
  EXPECT_EQ(t.width_px(), 400);
  EXPECT_EQ(t.height_px(), 281);
}

TEST(TargetSize, ParseSizeSpec) {
  auto px = studio::parse_size_spec("1200");
  ASSERT_TRUE(px);
  EXPECT_FALSE(px->percent);
  EXPECT_EQ(px->value, 1200);
  auto pc = studio::parse_size_spec("80%");
  ASSERT_TRUE(pc);
  EXPECT_TRUE(pc->percent);
  EXPECT_EQ(pc->value, 80);
  EXPECT_TRUE(studio::parse_size_spec("12.5%"));
  for (const char* bad : {"", "%", "-3", "0", "12px", "1.5", "abc", "80%%", "nan%"})
    EXPECT_FALSE(studio::parse_size_spec(bad)) << bad;
}

TEST(TargetSize, ApplyCommandLineSpecs) {
  TargetSize t(500, 281);
  t.apply(SizeSpec{80, true}, std::nullopt);  // --width 80%: the height stays, as in the CLI
  EXPECT_EQ(t.width_px(), 400);
  EXPECT_EQ(t.height_px(), 281);
  EXPECT_EQ(t.unit(), studio::SizeUnit::percent);

  TargetSize u(500, 281);
  u.apply(SizeSpec{300, false}, SizeSpec{281, false});  // both given: exactly these
  EXPECT_EQ(u.width_px(), 300);
  EXPECT_EQ(u.height_px(), 281);
  EXPECT_FALSE(u.aspect_locked());
}

TEST(TargetSize, Describe) {
  TargetSize t(500, 200);
  EXPECT_EQ(t.describe(), "500 x 200 px (unchanged)");
  t.set_width_percent(50);
  EXPECT_EQ(t.describe(), "250 x 200 px (50% x 100%)");
  t.set_aspect_locked(true);
  EXPECT_EQ(t.describe(), "250 x 100 px (50%)");
}

}  // namespace
