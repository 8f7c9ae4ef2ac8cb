// JPEG I/O: lossy round trips within tolerance, the quality option, alpha dropped.
#include <gtest/gtest.h>

#include "io_fixtures.hpp"

TEST(IoRoundTrip, JpegGreyAndRgbWithinTolerance) {
  TempDir dir;
  for (int ch : {1, 3}) {
    const Image img = gradient(80, 48, ch, SampleType::u8);
    const fs::path p = dir / std::string("j").append(std::to_string(ch)).append(".jpg");
    retarget::save_photo(p, photo_of(img));  // default quality 95
    const Photo back = retarget::load_photo(p);
    ASSERT_EQ(back.pixels.channels(), ch);
    ASSERT_EQ(back.pixels.type(), SampleType::u8);
    const Diff d = diff(back.pixels, img, ch);
    EXPECT_LT(d.mean, 1.5) << ch;
    EXPECT_LE(d.max, 12) << ch;
  }
}

TEST(IoRoundTrip, JpegQualityOptionIsUsed) {
  TempDir dir;
  const Image img = noise(64, 64, 3, SampleType::u8, 5);
  retarget::save_photo(dir / "q30.jpg", photo_of(img), {30, false});
  retarget::save_photo(dir / "q95.jpg", photo_of(img), {95, false});
  EXPECT_LT(fs::file_size(dir / "q30.jpg") * 2, fs::file_size(dir / "q95.jpg"));
  EXPECT_GT(diff(retarget::load_photo(dir / "q30.jpg").pixels, img, 3).mean,
            diff(retarget::load_photo(dir / "q95.jpg").pixels, img, 3).mean);
}

TEST(IoConversions, AlphaIsDroppedForJpeg) {
  TempDir dir;
  Image rgba = gradient(64, 40, 4, SampleType::u8);
  for (int y = 0; y < 40; ++y)
    for (int x = 0; x < 64; ++x) rgba.row<std::uint8_t>(y)[x * 4 + 3] = static_cast<std::uint8_t>(x * 4);
  retarget::save_photo(dir / "a.jpg", photo_of(rgba));
  const Photo back = retarget::load_photo(dir / "a.jpg");
  ASSERT_EQ(back.pixels.channels(), 3);
  Image rgb(64, 40, 3, SampleType::u8);
  for (int y = 0; y < 40; ++y)
    for (int x = 0; x < 64; ++x)
      for (int c = 0; c < 3; ++c) rgb.row<std::uint8_t>(y)[x * 3 + c] = rgba.row<std::uint8_t>(y)[x * 4 + c];
  EXPECT_LT(diff(back.pixels, rgb, 3).mean, 1.5);  // colours kept as they are, not blended

  const Image grey_alpha = gradient(32, 16, 2, SampleType::u16);
  retarget::save_photo(dir / "ga.jpg", photo_of(grey_alpha));
  EXPECT_EQ(retarget::load_photo(dir / "ga.jpg").pixels.channels(), 1);
}
