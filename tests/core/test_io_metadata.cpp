// Photo metadata: ICC and EXIF carried within and across formats, EXIF orientation applied on load
// and reset on save, pixel dimensions updated, and the result photo made from its source.
#include <gtest/gtest.h>

#include "io_fixtures.hpp"

TEST(IoMetadata, IccAndExifSurviveEachFormat) {
  TempDir dir;
  for (const std::string& ext : kExtensions) {
    SCOPED_TRACE(ext);
    Photo p = photo_of(gradient(48, 32, 3, SampleType::u8));
    p.icc = srgb_profile();
    p.exif = make_exif({});
    retarget::save_photo(dir / ("m" + ext), p);
    const Photo back = retarget::load_photo(dir / ("m" + ext));
    EXPECT_EQ(back.icc, p.icc);
    expect_camera_tags(back.exif, ext);
  }
}

TEST(IoMetadata, IccAndExifSurviveJpegPngTiffWebpJpeg) {
  TempDir dir;
  Photo p = photo_of(gradient(48, 32, 3, SampleType::u8));
  p.icc = srgb_profile();
  p.exif = make_exif({.orientation = 1, .pixel_x = 48, .pixel_y = 32});
  int step = 0;
  for (const std::string ext : {".jpg", ".png", ".tif", ".webp", ".jpg"}) {
    const fs::path next = dir / ("chain" + std::to_string(step++) + ext);
    retarget::save_photo(next, p);
    p = retarget::load_photo(next);
    EXPECT_EQ(p.icc, srgb_profile()) << next;
    expect_camera_tags(p.exif, next.string());
    const ExifReader r(p.exif);
    EXPECT_EQ(r.number(EXIF_IFD_EXIF, EXIF_TAG_PIXEL_X_DIMENSION).value_or(-1), 48) << next;
    EXPECT_EQ(r.number(EXIF_IFD_EXIF, EXIF_TAG_PIXEL_Y_DIMENSION).value_or(-1), 32) << next;
  }
  EXPECT_EQ(p.format, FileFormat::jpeg);
}

TEST(IoMetadata, SavingResetsOrientationAndUpdatesPixelDimensions) {
  TempDir dir;
  for (const std::string& ext : kExtensions) {
    SCOPED_TRACE(ext);
    // A 6000x4000 camera photo, turned upright and retargeted to 60x32 by the engine; its EXIF
    // still says orientation 6 and the camera's size.
    Photo p = photo_of(gradient(60, 32, 3, SampleType::u8));
    p.exif = make_exif({.orientation = 6, .pixel_x = 6000, .pixel_y = 4000});
    retarget::save_photo(dir / ("r" + ext), p);
    const Photo back = retarget::load_photo(dir / ("r" + ext));
    EXPECT_EQ(back.pixels.width(), 60);  // not rotated again on load
    EXPECT_EQ(back.pixels.height(), 32);
    EXPECT_EQ(retarget::exif_orientation(back.exif), 1);
    const ExifReader r(back.exif);
    EXPECT_EQ(r.number(EXIF_IFD_0, EXIF_TAG_ORIENTATION).value_or(-1), 1);
    EXPECT_EQ(r.number(EXIF_IFD_EXIF, EXIF_TAG_PIXEL_X_DIMENSION).value_or(-1), 60);
    EXPECT_EQ(r.number(EXIF_IFD_EXIF, EXIF_TAG_PIXEL_Y_DIMENSION).value_or(-1), 32);
  }
}

TEST(IoMetadata, PngAndWebpStoreBareTiffExifJpegAnApp1) {
  TempDir dir;
  Photo p = photo_of(gradient(16, 16, 3, SampleType::u8));
  p.exif = make_exif({});
  for (const std::string& ext : kExtensions) retarget::save_photo(dir / ("e" + ext), p);
  const Bytes png = read_bytes(dir / "e.png");
  const std::size_t chunk = png_chunk(png, "eXIf");
  ASSERT_NE(chunk, std::string::npos);
  EXPECT_LT(chunk, png_chunk(png, "IDAT")) << "eXIf before the image data, where readers look first";
  EXPECT_EQ(find(png, "eXIf", chunk + 8), std::string::npos) << "exactly one eXIf chunk";
  EXPECT_EQ(std::string(png.begin() + static_cast<std::ptrdiff_t>(chunk) + 8,
                        png.begin() + static_cast<std::ptrdiff_t>(chunk) + 10),
            "MM");
  const Bytes webp = read_bytes(dir / "e.webp");
  const std::size_t w = find(webp, "EXIF");
  ASSERT_NE(w, std::string::npos);
  EXPECT_EQ(std::string(webp.begin() + static_cast<std::ptrdiff_t>(w) + 8,
                        webp.begin() + static_cast<std::ptrdiff_t>(w) + 10),
            "MM");
  const Bytes jpg = read_bytes(dir / "e.jpg");
  ASSERT_GE(jpg.size(), 12u);
  EXPECT_EQ(jpg[2], 0xFF);
  EXPECT_EQ(jpg[3], 0xE1) << "APP1 right after SOI, as the Exif standard asks";
  EXPECT_EQ(0, std::memcmp(&jpg[6], "Exif\0\0", 6));
}

TEST(IoMetadata, NoMetadataInNoMetadataOut) {
  TempDir dir;
  for (const std::string& ext : kExtensions) {
    retarget::save_photo(dir / ("n" + ext), photo_of(gradient(16, 8, 3, SampleType::u8)));
    const Photo back = retarget::load_photo(dir / ("n" + ext));
    EXPECT_TRUE(back.icc.empty()) << ext;
    EXPECT_TRUE(back.exif.empty()) << ext;
  }
}

TEST(IoMetadata, ExiftoolSeesIccAndTags) {
  if (std::system("exiftool -ver > /dev/null 2>&1") != 0) GTEST_SKIP() << "exiftool is not on PATH";
  TempDir dir;
  Photo p = photo_of(gradient(48, 32, 3, SampleType::u8));
  p.icc = srgb_profile();
  p.exif = make_exif({.orientation = 8, .pixel_x = 3000, .pixel_y = 2000});
  const auto run = [](const std::string& cmd) {
    std::string out;
    if (FILE* f = ::popen(cmd.c_str(), "r")) {
      char buf[4096];
      std::size_t n;
      while ((n = std::fread(buf, 1, sizeof buf, f)) > 0) out.append(buf, n);
      ::pclose(f);
    }
    return out;
  };
  for (const std::string& ext : kExtensions) {
    SCOPED_TRACE(ext);
    const fs::path file = dir / ("x" + ext);
    retarget::save_photo(file, p);
    const std::string quoted = std::string("'").append(file.string()).append("'");
    const std::string tags =
        run("exiftool -S -n -Make -Model -DateTimeOriginal -ExposureTime -ISO -Orientation "
            "-ExifImageWidth -ExifImageHeight -ProfileDescription -Warning " +
            quoted);
    EXPECT_NE(tags.find("Make: RetargetCam"), std::string::npos) << tags;
    EXPECT_NE(tags.find("Model: RS-1 Mark II"), std::string::npos) << tags;
    EXPECT_NE(tags.find("DateTimeOriginal: 2024:05:06 07:08:09"), std::string::npos) << tags;
    EXPECT_NE(tags.find("ExposureTime: 0.008"), std::string::npos) << tags;
    EXPECT_NE(tags.find("ISO: 400"), std::string::npos) << tags;
    EXPECT_NE(tags.find("Orientation: 1"), std::string::npos) << tags;
    EXPECT_NE(tags.find("ExifImageWidth: 48"), std::string::npos) << tags;
    EXPECT_NE(tags.find("ExifImageHeight: 32"), std::string::npos) << tags;
    EXPECT_NE(tags.find("ProfileDescription: sRGB IEC61966-2.1"), std::string::npos) << tags;
    EXPECT_EQ(tags.find("Warning"), std::string::npos) << tags;
    const std::string icc = run("exiftool -b -ICC_Profile " + quoted);
    EXPECT_EQ(Bytes(icc.begin(), icc.end()), p.icc);
  }
}

TEST(IoOrientation, AllEightValuesAreAppliedOnLoadInEveryFormat) {
  TempDir dir;
  for (const std::string& ext : kExtensions)
    for (int o = 1; o <= 8; ++o) {
      SCOPED_TRACE(ext);
      expect_upright(retarget::load_photo(chart_file(dir, ext, o)), o);
    }
}

TEST(IoOrientation, CanBeLeftToTheCaller) {
  TempDir dir;
  retarget::LoadOptions raw;
  raw.apply_orientation = false;
  for (const std::string& ext : kExtensions) {
    const Photo p = retarget::load_photo(chart_file(dir, ext, 6), raw);
    EXPECT_EQ(p.pixels.width(), 64) << ext;
    EXPECT_EQ(retarget::exif_orientation(p.exif), 6) << ext;
  }
}

TEST(IoResultPhoto, CarriesTheSourcesIccAndExifAndTakesTheResultsSize) {
  TempDir dir;
  // The sample with its real ICC profile, as a camera's upright photo: its EXIF says the camera's size.
  Photo source = retarget::load_photo(retarget::test::sample_path("chelsea_cat.png"));
  source.exif = make_exif({.orientation = 1, .pixel_x = 500, .pixel_y = 333});
  const Image pixels = retarget::resize_image(source.pixels, 250, 333, retarget::Resample::linear);
  const Photo result = retarget::result_photo(source, pixels);
  EXPECT_TRUE(identical(result.pixels, pixels));
  EXPECT_EQ(result.icc, source.icc);
  EXPECT_EQ(result.exif, source.exif);
  EXPECT_EQ(result.format, source.format);
  for (const std::string& ext : kExtensions) {
    SCOPED_TRACE(ext);
    retarget::save_photo(dir / ("result" + ext), result);
    const Photo back = retarget::load_photo(dir / ("result" + ext));
    EXPECT_EQ(back.pixels.width(), 250);
    EXPECT_EQ(back.icc, source.icc);
    expect_camera_tags(back.exif, ext);
    const ExifReader r(back.exif);
    EXPECT_EQ(r.number(EXIF_IFD_EXIF, EXIF_TAG_PIXEL_X_DIMENSION).value_or(-1), 250);
    EXPECT_EQ(r.number(EXIF_IFD_EXIF, EXIF_TAG_PIXEL_Y_DIMENSION).value_or(-1), 333);
  }
}
