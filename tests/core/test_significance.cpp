// Significance maps: the gradient stand-in (range, percentile scaling, every input type) and the
// exact conversion of 8-bit user maps that keeps the protect/discard values.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdint>
#include <vector>

#include "retarget/error.hpp"
#include "retarget/significance.hpp"

using retarget::Error;
using retarget::ErrorKind;
using retarget::Image;
using retarget::SampleType;

namespace {

constexpr float kLo = 1.0f / 255.0f, kHi = 254.0f / 255.0f;

// A vertical step edge at x = 32 in a 64x16 image of the given type and channel count.
Image step_edge(SampleType type, int channels) {
  Image img(64, 16, channels, type);
  for (int y = 0; y < 16; ++y)
    for (int x = 0; x < 64; ++x)
      for (int c = 0; c < channels; ++c) {
        const int i = x * channels + c;
        const bool alpha = (channels == 2 && c == 1) || (channels == 4 && c == 3);
        const double v = alpha ? 1.0 : (x >= 32 ? 0.8 : 0.2);
        switch (type) {
          case SampleType::u8: img.row<std::uint8_t>(y)[i] = static_cast<std::uint8_t>(v * 255); break;
          case SampleType::u16: img.row<std::uint16_t>(y)[i] = static_cast<std::uint16_t>(v * 65535); break;
          case SampleType::f32: img.row<float>(y)[i] = static_cast<float>(v); break;
        }
      }
  return img;
}

}  // namespace

TEST(Significance, FlatImageIsUniformlyMinimal) {
  Image img(20, 10, 3, SampleType::u8);
  std::fill_n(img.data(), img.size_bytes(), std::byte{90});
  const Image s = retarget::gradient_significance(img);
  ASSERT_EQ(s.width(), 20);
  ASSERT_EQ(s.height(), 10);
  ASSERT_EQ(s.channels(), 1);
  ASSERT_EQ(s.type(), SampleType::f32);
  for (int y = 0; y < 10; ++y)
    for (int x = 0; x < 20; ++x) EXPECT_FLOAT_EQ(s.row<float>(y)[x], kLo);
}

TEST(Significance, EdgesAreHighAndTheRangeAvoidsReservedValues) {
  for (SampleType t : {SampleType::u8, SampleType::u16, SampleType::f32})
    for (int c = 1; c <= 4; ++c) {
      const Image s = retarget::gradient_significance(step_edge(t, c));
      for (int y = 0; y < 16; ++y) {
        const float* r = s.row<float>(y);
        EXPECT_FLOAT_EQ(r[31], kHi) << "type " << static_cast<int>(t) << " channels " << c;
        EXPECT_FLOAT_EQ(r[32], kHi);
        EXPECT_FLOAT_EQ(r[5], kLo);
        EXPECT_FLOAT_EQ(r[60], kLo);
        for (int x = 0; x < 64; ++x) {
          EXPECT_GE(r[x], kLo);
          EXPECT_LE(r[x], kHi);
        }
      }
    }
}

TEST(Significance, ScaleComesFromThe99thPercentileNotTheMaximum) {
  // A gentle ramp everywhere and one very bright pixel: with the maximum as scale the ramp would
  // look unimportant; with the 99th percentile it is near the top of the range.
  Image img(100, 100, 1, SampleType::f32);
  for (int y = 0; y < 100; ++y)
    for (int x = 0; x < 100; ++x) img.row<float>(y)[x] = 0.001f * static_cast<float>(x);
  img.row<float>(50)[50] = 1.0f;
  const Image s = retarget::gradient_significance(img);
  std::vector<float> v(s.row<float>(0), s.row<float>(0) + 100 * 100);
  std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
  EXPECT_GT(v[v.size() / 2], 0.9f);
}

TEST(Significance, RejectsAnEmptyImage) {
  try {
    retarget::gradient_significance(Image{});
    FAIL();
  } catch (const Error& e) {
    EXPECT_EQ(e.kind(), ErrorKind::usage);
  }
}

TEST(Significance, MapConversionIsExactAndKeepsReservedValues) {
  Image map(256, 1, 1, SampleType::u8);
  for (int i = 0; i < 256; ++i) map.row<std::uint8_t>(0)[i] = static_cast<std::uint8_t>(i);
  const Image s = retarget::significance_from_map(map);
  EXPECT_EQ(s.row<float>(0)[0], 0.0f);
  EXPECT_EQ(s.row<float>(0)[255], 1.0f);
  for (int i = 0; i < 256; ++i) EXPECT_EQ(s.row<float>(0)[i], static_cast<float>(i) / 255.0f);
  EXPECT_THROW(retarget::significance_from_map(Image(4, 4, 3, SampleType::u8)), Error);
  EXPECT_THROW(retarget::significance_from_map(Image(4, 4, 1, SampleType::u16)), Error);
}
