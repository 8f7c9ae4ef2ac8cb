// Photo I/O across the formats: format detection, exact and lossy round trips of every depth and
// channel count, the bundled samples, files other programs wrote, the conversions a format forces
// and significance maps.
#include <gtest/gtest.h>

#include "io_fixtures.hpp"

TEST(IoDetect, SniffsMagicBytesNotTheName) {
  TempDir dir;
  retarget::save_photo(dir / "a.png", photo_of(noise(8, 6, 3, SampleType::u8, 1)));
  fs::copy_file(dir / "a.png", dir / "really_png.jpg");
  EXPECT_EQ(retarget::detect_format(dir / "really_png.jpg"), FileFormat::png);
  const Photo p = retarget::load_photo(dir / "really_png.jpg");
  EXPECT_EQ(p.format, FileFormat::png);
  EXPECT_TRUE(identical(p.pixels, noise(8, 6, 3, SampleType::u8, 1)));
  for (const std::string ext : {".jpg", ".tif", ".webp"}) {
    retarget::save_photo(dir / ("b" + ext), photo_of(noise(8, 6, 3, SampleType::u8, 2)));
    EXPECT_EQ(retarget::detect_format(dir / ("b" + ext)), retarget::format_from_extension(dir / ("b" + ext)));
  }
}

TEST(IoDetect, OutputFormatFromExtension) {
  EXPECT_EQ(retarget::format_from_extension("x.jpg"), FileFormat::jpeg);
  EXPECT_EQ(retarget::format_from_extension("x.JPEG"), FileFormat::jpeg);
  EXPECT_EQ(retarget::format_from_extension("dir.d/x.Png"), FileFormat::png);
  EXPECT_EQ(retarget::format_from_extension("x.tif"), FileFormat::tiff);
  EXPECT_EQ(retarget::format_from_extension("x.TIFF"), FileFormat::tiff);
  EXPECT_EQ(retarget::format_from_extension("x.webp"), FileFormat::webp);
  for (const char* bad : {"x.bmp", "x", "x.jpg.txt"}) {
    try {
      retarget::format_from_extension(bad);
      ADD_FAILURE() << bad;
    } catch (const Error& e) {
      EXPECT_EQ(e.kind(), ErrorKind::usage);
      EXPECT_NE(std::string(e.what()).find(bad), std::string::npos) << e.what();
    }
  }
  EXPECT_EQ(retarget::to_string(FileFormat::jpeg), "JPEG");
  EXPECT_EQ(retarget::to_string(FileFormat::webp), "WebP");
}

TEST(IoRoundTrip, PngAndTiffAreExactForEveryDepthAndChannelCount) {
  TempDir dir;
  for (const std::string ext : {".png", ".tif"})
    for (SampleType type : {SampleType::u8, SampleType::u16})
      for (int ch = 1; ch <= 4; ++ch) {
        SCOPED_TRACE(ext + " " + std::to_string(ch) + "ch " + (type == SampleType::u8 ? "8" : "16") + "-bit");
        const Image img =
            noise(37, 23, ch, type, static_cast<std::uint32_t>(ch * 10 + (type == SampleType::u8)));
        const fs::path p = dir / ("rt" + std::to_string(ch) + (type == SampleType::u8 ? "_8" : "_16") + ext);
        retarget::save_photo(p, photo_of(img));
        const Photo back = retarget::load_photo(p);
        EXPECT_EQ(back.format, retarget::format_from_extension(p));
        EXPECT_TRUE(identical(back.pixels, img));
        EXPECT_TRUE(back.icc.empty());
        EXPECT_TRUE(back.exif.empty());
      }
}

TEST(IoRoundTrip, BundledSamplesLoadAndSurviveEveryFormat) {
  TempDir dir;
  const fs::path samples = retarget::test::sample_path("");
  const Photo coffee = retarget::load_photo(samples / "coffee.jpg");
  EXPECT_EQ(coffee.format, FileFormat::jpeg);
  EXPECT_EQ(coffee.pixels.width(), 500);
  EXPECT_EQ(coffee.pixels.height(), 333);
  EXPECT_EQ(coffee.pixels.channels(), 3);
  const Photo dandelions = retarget::load_photo(samples / "dandelions.jpg");
  EXPECT_EQ(dandelions.pixels.width(), 500);
  EXPECT_EQ(dandelions.pixels.height(), 281);
  const Photo grass = retarget::load_photo(samples / "grass.png");
  EXPECT_EQ(grass.pixels.channels(), 1);
  EXPECT_EQ(grass.pixels.width(), 500);
  const Photo cat = retarget::load_photo(samples / "chelsea_cat.png");
  EXPECT_EQ(cat.pixels.channels(), 3);
  ASSERT_GE(cat.icc.size(), 132u);
  EXPECT_EQ(0, std::memcmp(cat.icc.data() + 36, "acsp", 4));  // an ICC profile's signature
  EXPECT_EQ(be32(cat.icc.data()), cat.icc.size());            // its header states its own size
  for (const std::string& ext : kExtensions) {
    SCOPED_TRACE(ext);
    retarget::save_photo(dir / ("cat" + ext), cat, {100, false});
    const Photo back = retarget::load_photo(dir / ("cat" + ext));
    EXPECT_EQ(back.pixels.width(), 500);
    EXPECT_EQ(back.pixels.height(), 333);
    EXPECT_EQ(back.icc, cat.icc);
    if (ext == ".jpg")
      EXPECT_LT(diff(back.pixels, cat.pixels, 3).mean, 2.0);
    else
      EXPECT_TRUE(identical(back.pixels, cat.pixels));
  }
}

TEST(IoForeignFiles, ReadsWhatImageMagickWrites) {
  if (std::system("convert -version > /dev/null 2>&1") != 0)
    GTEST_SKIP() << "ImageMagick's convert is not on PATH";
  TempDir dir;
  const Image src = gradient(64, 48, 3, SampleType::u8);
  retarget::save_photo(dir / "src.png", photo_of(src));
  struct Variant {
    std::string options, name;
    double tolerance;  // mean absolute difference from the source, per sample
  };
  const std::vector<Variant> variants = {
      {"-compress JPEG -quality 95", "jpeg_in.tif", 2.0},  // JPEG inside TIFF
      {"-colorspace YCbCr -compress JPEG -quality 95", "ycbcr_jpeg.tif", 3.0},
      {"-compress LZW -define tiff:tile-geometry=16x16", "tiled_lzw.tif", 0.0},
      {"-interlace Plane -compress None", "planar.tif", 0.0},  // separate planes
      {"-depth 16 -compress Zip", "deep.tif", 0.0},
      {"-interlace JPEG -quality 95", "progressive.jpg", 2.0},
      {"-colorspace CMYK -quality 95", "cmyk.jpg", 4.0},
      {"-interlace PNG", "adam7.png", 0.0},
      {"-quality 90", "lossy.webp", 4.0},
  };
  for (const Variant& v : variants) {
    SCOPED_TRACE(v.name);
    const std::string cmd = "convert '" + (dir / "src.png").string() + "' " + v.options + " '" +
                            (dir / v.name).string() + "' 2>/dev/null";
    if (std::system(cmd.c_str()) != 0) {
      ADD_FAILURE() << "convert failed: " << cmd;
      continue;
    }
    const Photo p = retarget::load_photo(dir / v.name);
    ASSERT_EQ(p.pixels.width(), 64);
    ASSERT_EQ(p.pixels.height(), 48);
    ASSERT_EQ(p.pixels.channels(), 3);
    const Image px =
        p.pixels.type() == SampleType::u8 ? p.pixels : retarget::convert(p.pixels, SampleType::u8);
    EXPECT_LE(diff(px, src, 3).mean, v.tolerance);
  }
}

TEST(IoConversions, SixteenBitToJpegAndWebpIsScaledToEightBit) {
  TempDir dir;
  const Image wide = gradient(64, 40, 3, SampleType::u16);
  const Image narrow = retarget::convert(wide, SampleType::u8);
  retarget::save_photo(dir / "w.jpg", photo_of(wide));
  const Photo j = retarget::load_photo(dir / "w.jpg");
  ASSERT_EQ(j.pixels.type(), SampleType::u8);
  EXPECT_LT(diff(j.pixels, narrow, 3).mean, 1.5);
  retarget::save_photo(dir / "w.webp", photo_of(wide), {100, false});
  const Photo w = retarget::load_photo(dir / "w.webp");
  EXPECT_TRUE(identical(w.pixels, narrow));
}

TEST(IoConversions, FloatPixelsAreStoredAtTheDeepestDepth) {
  TempDir dir;
  Image f(3, 1, 1, SampleType::f32);
  f.row<float>(0)[0] = -0.5f, f.row<float>(0)[1] = 0.5f, f.row<float>(0)[2] = 1.5f;
  retarget::save_photo(dir / "f.png", photo_of(f));
  const Photo back = retarget::load_photo(dir / "f.png");
  ASSERT_EQ(back.pixels.type(), SampleType::u16);
  EXPECT_EQ(sample(back.pixels, 0, 0, 0), 0);
  EXPECT_EQ(sample(back.pixels, 1, 0, 0), 32768);
  EXPECT_EQ(sample(back.pixels, 2, 0, 0), 65535);
}

TEST(IoMap, AveragesColourIgnoresAlphaAndScalesSixteenBit) {
  TempDir dir;
  Image rgba(2, 1, 4, SampleType::u8);
  const std::uint8_t px[] = {30, 60, 91, 0, 255, 255, 254, 17};
  std::memcpy(rgba.data(), px, sizeof px);
  retarget::save_png(dir / "m.png", rgba);
  const Image m = retarget::load_map(dir / "m.png");
  ASSERT_EQ(m.channels(), 1);
  EXPECT_EQ(m.row<std::uint8_t>(0)[0], 60);   // (30+60+91)/3 = 60.3
  EXPECT_EQ(m.row<std::uint8_t>(0)[1], 255);  // 254.7
  Image grey16(2, 1, 2, SampleType::u16);
  grey16.row<std::uint16_t>(0)[0] = 65535, grey16.row<std::uint16_t>(0)[1] = 0;
  grey16.row<std::uint16_t>(0)[2] = 257 * 100, grey16.row<std::uint16_t>(0)[3] = 65535;
  retarget::save_png(dir / "g.png", grey16);
  const Image g = retarget::load_map(dir / "g.png");
  EXPECT_EQ(g.row<std::uint8_t>(0)[0], 255);
  EXPECT_EQ(g.row<std::uint8_t>(0)[1], 100);
  retarget::save_photo(dir / "t.tif", photo_of(noise(5, 4, 3, SampleType::u16, 2)));
  EXPECT_EQ(retarget::load_map(dir / "t.tif").type(), SampleType::u8);
}

TEST(IoMap, IgnoresOrientation) {
  TempDir dir;
  const Image m = retarget::load_map(chart_file(dir, ".jpg", 6));
  EXPECT_EQ(m.width(), 64);
  EXPECT_EQ(m.height(), 32);
}
