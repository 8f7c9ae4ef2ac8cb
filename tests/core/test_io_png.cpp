// PNG I/O: layouts our writer never produces (palettes, low bit depths, transparency), built by
// hand, and the plain metadata-free PNGs of save_png.
#include <gtest/gtest.h>

#include "io_fixtures.hpp"

namespace {

// A PNG with an uncompressed (stored) zlib stream, so tests can make any colour type and depth.
Bytes make_png(int w, int h, int depth, int colour_type, const Bytes& rows, const Bytes& plte = {},
               const Bytes& trns = {}) {
  Bytes png = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1A, '\n'};
  const auto chunk = [&](const char* type, const Bytes& data) {
    Bytes c(4);
    put_be32(c.data(), static_cast<std::uint32_t>(data.size()));
    c.insert(c.end(), type, type + 4);
    c.insert(c.end(), data.begin(), data.end());
    Bytes crc(4);
    put_be32(crc.data(), crc32(c.data() + 4, data.size() + 4));
    c.insert(c.end(), crc.begin(), crc.end());
    png.insert(png.end(), c.begin(), c.end());
  };
  Bytes ihdr(13);
  put_be32(&ihdr[0], static_cast<std::uint32_t>(w)), put_be32(&ihdr[4], static_cast<std::uint32_t>(h));
  ihdr[8] = static_cast<std::uint8_t>(depth), ihdr[9] = static_cast<std::uint8_t>(colour_type);
  chunk("IHDR", ihdr);
  if (!plte.empty()) chunk("PLTE", plte);
  if (!trns.empty()) chunk("tRNS", trns);
  Bytes z = {0x78, 0x01, 0x01};  // zlib header, then one final stored block
  z.push_back(static_cast<std::uint8_t>(rows.size())),
      z.push_back(static_cast<std::uint8_t>(rows.size() >> 8));
  z.push_back(static_cast<std::uint8_t>(~rows.size())),
      z.push_back(static_cast<std::uint8_t>(~rows.size() >> 8));
  z.insert(z.end(), rows.begin(), rows.end());
  std::uint32_t a = 1, b = 0;
  for (std::uint8_t v : rows) a = (a + v) % 65521, b = (b + a) % 65521;
  Bytes adler(4);
  put_be32(adler.data(), (b << 16) | a);
  z.insert(z.end(), adler.begin(), adler.end());
  chunk("IDAT", z);
  chunk("IEND", {});
  return png;
}

}  // namespace

TEST(IoPngLayouts, PaletteLowBitGreyAndTransparencyAreExpanded) {
  TempDir dir;
  // 2-bit palette, entry 0 transparent: RGBA.
  const Bytes plte = {10, 20, 30, 200, 100, 50, 0, 255, 0, 9, 9, 9};
  write_bytes(dir / "p.png", make_png(4, 1, 2, 3, {0, 0b00011011}, plte, {0}));
  const Photo p = retarget::load_photo(dir / "p.png");
  ASSERT_EQ(p.pixels.channels(), 4);
  EXPECT_EQ(sample(p.pixels, 0, 0, 3), 0);
  EXPECT_EQ(sample(p.pixels, 1, 0, 0), 200);
  EXPECT_EQ(sample(p.pixels, 2, 0, 1), 255);
  EXPECT_EQ(sample(p.pixels, 3, 0, 3), 255);
  // 1-bit grey: 0 and 255.
  write_bytes(dir / "b.png", make_png(9, 1, 1, 0, {0, 0b10100000, 0b10000000}));
  const Photo b = retarget::load_photo(dir / "b.png");
  ASSERT_EQ(b.pixels.channels(), 1);
  EXPECT_EQ(sample(b.pixels, 0, 0, 0), 255);
  EXPECT_EQ(sample(b.pixels, 1, 0, 0), 0);
  EXPECT_EQ(sample(b.pixels, 8, 0, 0), 255);
  // 16-bit grey with a transparent grey level: grey+alpha, 16-bit, host byte order.
  write_bytes(dir / "g.png", make_png(2, 1, 16, 0, {0, 0x03, 0xE8, 0x12, 0x34}, {}, {0x03, 0xE8}));
  const Photo g = retarget::load_photo(dir / "g.png");
  ASSERT_EQ(g.pixels.channels(), 2);
  ASSERT_EQ(g.pixels.type(), SampleType::u16);
  EXPECT_EQ(sample(g.pixels, 0, 0, 0), 1000);
  EXPECT_EQ(sample(g.pixels, 0, 0, 1), 0);
  EXPECT_EQ(sample(g.pixels, 1, 0, 0), 0x1234);
  EXPECT_EQ(sample(g.pixels, 1, 0, 1), 65535);
}

TEST(IoSavePng, WritesPlainPngsReplacingExistingFiles) {
  TempDir dir;
  write_bytes(dir / "mask.png", {'o', 'l', 'd'});
  Image f(3, 1, 1, SampleType::f32);
  f.row<float>(0)[0] = -0.5f, f.row<float>(0)[1] = 0.5f, f.row<float>(0)[2] = 1.5f;
  retarget::save_png(dir / "mask.png", f);
  const Photo back = retarget::load_photo(dir / "mask.png");
  ASSERT_EQ(back.pixels.type(), SampleType::u8);
  EXPECT_EQ(sample(back.pixels, 0, 0, 0), 0);
  EXPECT_EQ(sample(back.pixels, 1, 0, 0), 128);
  EXPECT_EQ(sample(back.pixels, 2, 0, 0), 255);
  const Image deep = noise(9, 7, 4, SampleType::u16, 3);
  retarget::save_png(dir / "deep.png", deep);
  EXPECT_TRUE(identical(retarget::load_photo(dir / "deep.png").pixels, deep));
  const Bytes b = read_bytes(dir / "deep.png");
  EXPECT_EQ(png_chunk(b, "iCCP"), std::string::npos);
  EXPECT_EQ(png_chunk(b, "eXIf"), std::string::npos);
  EXPECT_EQ(dir.listing(), (std::vector<std::string>{"deep.png", "mask.png"}));
}
