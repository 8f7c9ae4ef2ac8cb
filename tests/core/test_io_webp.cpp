// WebP I/O: lossless and lossy round trips, grey expanded to RGB, animations refused.
#include <gtest/gtest.h>

#include "io_fixtures.hpp"

TEST(IoRoundTrip, WebpLosslessIsExactForRgbAndRgba) {
  TempDir dir;
  for (int ch : {3, 4}) {
    Image img = noise(41, 19, ch, SampleType::u8, static_cast<std::uint32_t>(ch));
    if (ch == 4)  // colours under fully transparent pixels must survive too ("exact")
      for (int x = 0; x < 41; x += 3) img.row<std::uint8_t>(5)[x * 4 + 3] = 0;
    retarget::SaveOptions o;
    o.jpeg_quality = 100;
    retarget::save_photo(dir / std::string("l").append(std::to_string(ch)).append(".webp"), photo_of(img), o);
    const Photo back =
        retarget::load_photo(dir / std::string("l").append(std::to_string(ch)).append(".webp"));
    EXPECT_EQ(back.format, FileFormat::webp);
    EXPECT_TRUE(identical(back.pixels, img)) << ch;
  }
}

TEST(IoRoundTrip, WebpExpandsGreyToRgbAndGreyAlphaToRgba) {
  TempDir dir;
  retarget::SaveOptions lossless;
  lossless.jpeg_quality = 100;
  for (int ch : {1, 2}) {
    const Image img = noise(16, 9, ch, SampleType::u8, 77);
    retarget::save_photo(dir / "g.webp", photo_of(img), {lossless.jpeg_quality, true});
    const Photo back = retarget::load_photo(dir / "g.webp");
    ASSERT_EQ(back.pixels.channels(), ch + 2);
    for (int y = 0; y < 9; ++y)
      for (int x = 0; x < 16; ++x) {
        for (int c = 0; c < 3; ++c) ASSERT_EQ(sample(back.pixels, x, y, c), sample(img, x, y, 0));
        if (ch == 2) {
          ASSERT_EQ(sample(back.pixels, x, y, 3), sample(img, x, y, 1));
        }
      }
  }
}

TEST(IoRoundTrip, WebpLossyIsCloseAndSmallerThanLossless) {
  TempDir dir;
  const Image img = gradient(96, 64, 3, SampleType::u8);
  retarget::save_photo(dir / "lossy.webp", photo_of(img), {80, false});
  retarget::save_photo(dir / "lossless.webp", photo_of(img), {100, false});
  const Photo back = retarget::load_photo(dir / "lossy.webp");
  ASSERT_EQ(back.pixels.channels(), 3);
  EXPECT_LT(diff(back.pixels, img, 3).mean, 3.0);
  EXPECT_FALSE(identical(back.pixels, img));  // it really was lossy
  EXPECT_LT(fs::file_size(dir / "lossy.webp"), fs::file_size(dir / "lossless.webp"));
}

TEST(IoErrors, AnimatedWebpIsRefused) {
  TempDir dir;
  retarget::save_photo(dir / "frame.webp", photo_of(noise(8, 8, 3, SampleType::u8, 4)), {100, false});
  const Bytes still = read_bytes(dir / "frame.webp");
  const Bytes frame(still.begin() + 12, still.end());  // the VP8L chunk
  Bytes anim = {'R', 'I', 'F', 'F', 0, 0, 0, 0, 'W', 'E', 'B', 'P'};
  const auto chunk = [&](const char* fourcc, const Bytes& payload) {
    anim.insert(anim.end(), fourcc, fourcc + 4);
    append_le(anim, payload.size(), 4);
    anim.insert(anim.end(), payload.begin(), payload.end());
    if (payload.size() % 2) anim.push_back(0);
  };
  Bytes vp8x = {0x02, 0, 0, 0};  // animation flag
  append_le(vp8x, 7, 3), append_le(vp8x, 7, 3);
  chunk("VP8X", vp8x);
  chunk("ANIM", Bytes{0, 0, 0, 0, 0, 0});
  for (int i = 0; i < 2; ++i) {
    Bytes anmf;
    append_le(anmf, 0, 3), append_le(anmf, 0, 3), append_le(anmf, 7, 3), append_le(anmf, 7, 3);
    append_le(anmf, 100, 3), anmf.push_back(0);
    anmf.insert(anmf.end(), frame.begin(), frame.end());
    chunk("ANMF", anmf);
  }
  put_le(anim, 4, anim.size() - 8, 4);
  write_bytes(dir / "anim.webp", anim);
  expect_bad_input(dir / "anim.webp", "animated WebP is not supported");
}
