// User corrections: every mask kind changes exactly the pixels it covers, with the documented
// precedence (remove over add, protect over discard) and nearest-neighbour resizing.
#include <gtest/gtest.h>

#include <cstdint>
#include <cstring>
#include <random>

#include "retarget/corrections.hpp"
#include "retarget/error.hpp"
#include "retarget/image.hpp"

using retarget::Corrections;
using retarget::Image;
using retarget::SampleType;

namespace {

constexpr int kW = 37, kH = 23;  // odd sizes catch off-by-one row/column mistakes

Image random_u8(unsigned seed, int w = kW, int h = kH, int density = 2) {
  std::mt19937 rng(seed);
  Image m(w, h, 1, SampleType::u8);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x)
      m.row<std::uint8_t>(y)[x] = rng() % density == 0 ? static_cast<std::uint8_t>(1 + rng() % 255) : 0;
  return m;
}

Image random_f32(unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> u(1.0f / 255.0f, 254.0f / 255.0f);
  Image m(kW, kH, 1, SampleType::f32);
  for (int y = 0; y < kH; ++y)
    for (int x = 0; x < kW; ++x) m.row<float>(y)[x] = u(rng);
  return m;
}

bool on(const Image& m, int x, int y) {
  return !m.empty() && m.row<std::uint8_t>(y)[x] != 0;
}

bool same_bits(float a, float b) {
  return std::memcmp(&a, &b, sizeof a) == 0;
}

}  // namespace

TEST(Corrections, TMaskAddSetsExactlyItsPixels) {
  const Image tmask = random_u8(1);
  Corrections c;
  c.tmask_add = random_u8(2);
  const Image out = retarget::apply_tmask_corrections(tmask, c);
  for (int y = 0; y < kH; ++y)
    for (int x = 0; x < kW; ++x)
      ASSERT_EQ(out.row<std::uint8_t>(y)[x], on(c.tmask_add, x, y) ? 255 : tmask.row<std::uint8_t>(y)[x])
          << x << "," << y;
}

TEST(Corrections, TMaskRemoveClearsExactlyItsPixels) {
  const Image tmask = random_u8(3);
  Corrections c;
  c.tmask_remove = random_u8(4);
  const Image out = retarget::apply_tmask_corrections(tmask, c);
  for (int y = 0; y < kH; ++y)
    for (int x = 0; x < kW; ++x)
      ASSERT_EQ(out.row<std::uint8_t>(y)[x], on(c.tmask_remove, x, y) ? 0 : tmask.row<std::uint8_t>(y)[x])
          << x << "," << y;
}

TEST(Corrections, TMaskRemoveWinsOverAdd) {
  const Image tmask = random_u8(5);
  Corrections c;
  c.tmask_add = random_u8(6);
  c.tmask_remove = random_u8(7);
  const Image out = retarget::apply_tmask_corrections(tmask, c);
  int both = 0;
  for (int y = 0; y < kH; ++y)
    for (int x = 0; x < kW; ++x) {
      const std::uint8_t want = on(c.tmask_remove, x, y) ? 0
                                : on(c.tmask_add, x, y)  ? 255
                                                         : tmask.row<std::uint8_t>(y)[x];
      ASSERT_EQ(out.row<std::uint8_t>(y)[x], want) << x << "," << y;
      both += on(c.tmask_remove, x, y) && on(c.tmask_add, x, y);
    }
  EXPECT_GT(both, 0);  // the precedence was actually exercised
}

TEST(Corrections, ProtectAndDiscardSetExactValuesAndNothingElse) {
  const Image before = random_f32(8);
  Corrections c;
  c.protect = random_u8(9, kW, kH, 3);
  c.discard = random_u8(10, kW, kH, 3);
  Image sig = before;
  retarget::apply_significance_corrections(sig, c);
  int both = 0, untouched = 0;
  for (int y = 0; y < kH; ++y)
    for (int x = 0; x < kW; ++x) {
      const float v = sig.row<float>(y)[x];
      if (on(c.protect, x, y)) {
        ASSERT_EQ(v, 1.0f) << x << "," << y;  // protect wins over discard
        both += on(c.discard, x, y);
      } else if (on(c.discard, x, y)) {
        ASSERT_EQ(v, 0.0f) << x << "," << y;
      } else {
        ASSERT_TRUE(same_bits(v, before.row<float>(y)[x])) << x << "," << y;
        ++untouched;
      }
    }
  EXPECT_GT(both, 0);
  EXPECT_GT(untouched, 0);
}

TEST(Corrections, EmptyCorrectionsChangeNothing) {
  const Image tmask = random_u8(11);
  const Image t = retarget::apply_tmask_corrections(tmask, {});
  ASSERT_EQ(std::memcmp(t.data(), tmask.data(), tmask.size_bytes()), 0);
  const Image before = random_f32(12);
  Image sig = before;
  retarget::apply_significance_corrections(sig, {});
  ASSERT_EQ(std::memcmp(sig.data(), before.data(), before.size_bytes()), 0);
}

TEST(Corrections, MasksOfAnotherSizeAreResizedByNearestNeighbour) {
  // A 2x mask (photo resolution) on a map at half size: target pixel x reads the mask pixel under
  // its centre, floor((x + 0.5) * 2) = 2x + 1.
  Corrections c;
  c.protect = random_u8(13, 2 * kW, 2 * kH);
  Image sig = random_f32(14);
  const Image before = sig;
  retarget::apply_significance_corrections(sig, c);
  for (int y = 0; y < kH; ++y)
    for (int x = 0; x < kW; ++x) {
      const bool covered = on(c.protect, 2 * x + 1, 2 * y + 1);
      if (covered)
        ASSERT_EQ(sig.row<float>(y)[x], 1.0f);
      else
        ASSERT_TRUE(same_bits(sig.row<float>(y)[x], before.row<float>(y)[x]));
    }
  // And a smaller mask on a larger T-mask: each mask pixel covers a block, binary values only.
  Corrections d;
  d.tmask_add = random_u8(15, 10, 5);
  const Image out = retarget::apply_tmask_corrections(Image(40, 20, 1, SampleType::u8), d);
  for (int y = 0; y < 20; ++y)
    for (int x = 0; x < 40; ++x)
      ASSERT_EQ(out.row<std::uint8_t>(y)[x], on(d.tmask_add, x / 4, y / 4) ? 255 : 0);
}

TEST(Corrections, RejectsWrongTypes) {
  Corrections c;
  c.protect = Image(kW, kH, 1, SampleType::f32);
  Image sig = random_f32(16);
  EXPECT_THROW(retarget::apply_significance_corrections(sig, c), retarget::Error);
  Corrections d;
  d.tmask_add = Image(kW, kH, 3, SampleType::u8);
  EXPECT_THROW(retarget::apply_tmask_corrections(random_u8(17), d), retarget::Error);
  EXPECT_THROW(retarget::apply_tmask_corrections(Image(kW, kH, 1, SampleType::f32), {}), retarget::Error);
  Image u8 = random_u8(18);
  EXPECT_THROW(retarget::apply_significance_corrections(u8, {}), retarget::Error);
}
