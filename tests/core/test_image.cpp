// Image construction, validation and sample-type conversion.
#include <gtest/gtest.h>

#include <cstdint>

#include "retarget/error.hpp"
#include "retarget/image.hpp"

using retarget::Image;
using retarget::SampleType;

TEST(Image, ZeroFilledTightlyPacked) {
  Image img(5, 3, 3, SampleType::u16);
  EXPECT_EQ(img.stride(), 5u * 3u * 2u);
  EXPECT_EQ(img.size_bytes(), img.stride() * 3u);
  for (int y = 0; y < 3; ++y)
    for (int i = 0; i < 15; ++i) EXPECT_EQ(img.row<std::uint16_t>(y)[i], 0);
}

TEST(Image, RejectsInvalidSizes) {
  EXPECT_THROW(Image(0, 3, 1, SampleType::u8), retarget::Error);
  EXPECT_THROW(Image(3, -1, 1, SampleType::u8), retarget::Error);
  EXPECT_THROW(Image(3, 3, 5, SampleType::u8), retarget::Error);
}

TEST(Image, ConvertRoundTripsIntegerDepthsExactly) {
  Image img(256, 1, 1, SampleType::u8);
  for (int i = 0; i < 256; ++i) img.row<std::uint8_t>(0)[i] = static_cast<std::uint8_t>(i);
  const Image wide = retarget::convert(img, SampleType::u16);
  EXPECT_EQ(wide.row<std::uint16_t>(0)[255], 65535);
  EXPECT_EQ(wide.row<std::uint16_t>(0)[1], 257);
  const Image back = retarget::convert(wide, SampleType::u8);
  for (int i = 0; i < 256; ++i) EXPECT_EQ(back.row<std::uint8_t>(0)[i], i);
  const Image unit = retarget::convert(img, SampleType::f32);
  EXPECT_FLOAT_EQ(unit.row<float>(0)[255], 1.0f);
  EXPECT_EQ(retarget::convert(unit, SampleType::u8).row<std::uint8_t>(0)[128], 128);
}
