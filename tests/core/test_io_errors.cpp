// Bad photo files and requests: missing, truncated, corrupt, damaged and oversized files refused with
// one-line messages before allocating; bad save requests are usage errors.
#include <gtest/gtest.h>

#include "io_fixtures.hpp"

TEST(IoErrors, MissingEmptyDirectoryAndNotAnImage) {
  TempDir dir;
  expect_bad_input(dir / "missing.jpg", "no such file");
  try {
    retarget::detect_format(dir / "missing.png");
    ADD_FAILURE();
  } catch (const Error& e) {
    EXPECT_EQ(e.kind(), ErrorKind::bad_input);
  }
  for (const std::string& ext : kExtensions) {
    write_bytes(dir / ("zero" + ext), {});
    expect_bad_input(dir / ("zero" + ext), "empty file");
  }
  fs::create_directory(dir / "folder.png");
  expect_bad_input(dir / "folder.png", "is a directory");
  const std::string text = "this is not an image, just words\n";
  write_bytes(dir / "notes.png", Bytes(text.begin(), text.end()));
  expect_bad_input(dir / "notes.png", "not a JPEG, PNG, TIFF or WebP image");
  write_bytes(dir / "short.jpg", Bytes{0xFF});
  expect_bad_input(dir / "short.jpg", "not a JPEG, PNG, TIFF or WebP image");
}

TEST(IoErrors, TruncatedFilesAreRefusedAtEveryLength) {
  TempDir dir;
  testing::internal::CaptureStderr();
  for (const std::string& ext : kExtensions) {
    Photo p = photo_of(noise(64, 48, 3, SampleType::u8, 9));
    p.icc = srgb_profile();
    p.exif = make_exif({});
    const fs::path whole = dir / ("whole" + ext);
    retarget::save_photo(whole, p, {90, false});
    const Bytes b = read_bytes(whole);
    ASSERT_GT(b.size(), 200u);
    for (double f : {0.02, 0.1, 0.3, 0.5, 0.7, 0.9, 0.99}) {
      const std::size_t cut = std::max<std::size_t>(16, static_cast<std::size_t>(b.size() * f));
      for (std::size_t len : {cut, b.size() - 1}) {
        SCOPED_TRACE(ext + " cut to " + std::to_string(len) + " of " + std::to_string(b.size()));
        const fs::path part = dir / ("cut" + ext);
        write_bytes(part, Bytes(b.begin(), b.begin() + static_cast<std::ptrdiff_t>(len)));
        expect_bad_input(part, "");
        try {
          retarget::load_photo(part);
        } catch (const Error& e) {
          EXPECT_NE(std::string(e.what()).find("truncated"), std::string::npos) << e.what();
        }
      }
    }
  }
  EXPECT_EQ(testing::internal::GetCapturedStderr(), "") << "codec libraries must not print";
}

TEST(IoErrors, CorruptDataIsRefused) {
  TempDir dir;
  testing::internal::CaptureStderr();
  const Photo p = photo_of(noise(64, 48, 3, SampleType::u8, 3));
  // PNG: a damaged IDAT fails its CRC.
  retarget::save_photo(dir / "c.png", p);
  Bytes png = read_bytes(dir / "c.png");
  const std::size_t idat = png_chunk(png, "IDAT");
  for (int i = 0; i < 16; ++i) png[idat + 40 + i] ^= 0x5A;
  write_bytes(dir / "c.png", png);
  expect_bad_input(dir / "c.png", "corrupt PNG");
  // JPEG: a bogus Huffman table, and an end-of-image marker in the middle of the scan.
  retarget::save_photo(dir / "c.jpg", p);
  const Bytes jpg = read_bytes(dir / "c.jpg");
  Bytes bad_table = jpg;
  const std::size_t dht = find(bad_table, "\xFF\xC4");
  ASSERT_NE(dht, std::string::npos);
  for (int i = 0; i < 16; ++i) bad_table[dht + 5 + i] = 0xFF;  // code counts that cannot add up
  write_bytes(dir / "c.jpg", bad_table);
  expect_bad_input(dir / "c.jpg", "JPEG");
  Bytes bad_scan = jpg;
  const std::size_t sos = find(bad_scan, "\xFF\xDA");
  const std::size_t mid = sos + (bad_scan.size() - sos) / 2;
  bad_scan[mid] = 0xFF, bad_scan[mid + 1] = 0xD9;
  write_bytes(dir / "c.jpg", bad_scan);
  expect_bad_input(dir / "c.jpg", "corrupt JPEG data");
  // TIFF: garbage in the deflate stream, and a directory pointer past the end of the file.
  retarget::save_photo(dir / "c.tif", p);
  Bytes tif = read_bytes(dir / "c.tif");
  for (std::size_t i = 20; i < 60; ++i) tif[i] = static_cast<std::uint8_t>(i * 37);
  write_bytes(dir / "c.tif", tif);
  expect_bad_input(dir / "c.tif", "TIFF");
  tif = read_bytes(dir / "c.tif");
  put_le(tif, 4, 0x7fffff00u, 4);
  write_bytes(dir / "c.tif", tif);
  expect_bad_input(dir / "c.tif", "TIFF");
  // WebP: a broken lossless signature.
  retarget::save_photo(dir / "c.webp", p, {100, false});
  Bytes webp = read_bytes(dir / "c.webp");
  const std::size_t vp8l = find(webp, "VP8L");
  ASSERT_NE(vp8l, std::string::npos);
  webp[vp8l + 8] = 0x00;  // must be 0x2f
  write_bytes(dir / "c.webp", webp);
  expect_bad_input(dir / "c.webp", "corrupt WebP");
  EXPECT_EQ(testing::internal::GetCapturedStderr(), "") << "codec libraries must not print";
}

TEST(IoErrors, RandomDamageNeverCrashes) {
  // Seeded byte damage anywhere in valid files: each load must either work (JPEG and lossy WebP
  // have no checksums) or throw our Error; anything else, or a crash, fails (also under ASan).
  TempDir dir;
  retarget::LoadOptions small;
  small.max_pixels = 1u << 20;  // damage to a size field must not turn into a giant allocation
  Photo p = photo_of(noise(40, 30, 4, SampleType::u8, 6));
  p.icc = srgb_profile();
  p.exif = make_exif({.orientation = 6, .pixel_x = 40, .pixel_y = 30});
  testing::internal::CaptureStderr();
  std::uint32_t seed = 12345;
  const auto next = [&] { return seed = seed * 1664525u + 1013904223u; };
  for (const std::string& ext : kExtensions) {
    const fs::path whole = dir / ("f" + ext);
    retarget::save_photo(whole, p, {ext == ".webp" ? 100 : 90, false});
    const Bytes good = read_bytes(whole);
    int refused = 0;
    for (int round = 0; round < 150; ++round) {
      Bytes b = good;
      const int hits = 1 + static_cast<int>(next() % 8);
      for (int i = 0; i < hits; ++i) b[next() % b.size()] = static_cast<std::uint8_t>(next() >> 24);
      write_bytes(dir / ("d" + ext), b);
      try {
        retarget::load_photo(dir / ("d" + ext), small);
      } catch (const Error& e) {
        ++refused;
        EXPECT_EQ(e.kind(), ErrorKind::bad_input) << e.what();
        EXPECT_EQ(std::string(e.what()).find('\n'), std::string::npos) << e.what();
      }
    }
    EXPECT_GT(refused, 0) << ext << ": not one damaged file was noticed";
  }
  EXPECT_EQ(testing::internal::GetCapturedStderr(), "") << "codec libraries must not print";
}

TEST(IoErrors, OversizedHeadersAreRefusedBeforeAllocating) {
  TempDir dir;
  const Photo small = photo_of(noise(64, 48, 3, SampleType::u8, 8));
  // PNG: IHDR declaring 100000x100000 with a valid CRC.
  retarget::save_photo(dir / "big.png", small);
  Bytes png = read_bytes(dir / "big.png");
  put_be32(&png[16], 100000), put_be32(&png[20], 100000);
  fix_png_crc(png, 8);
  write_bytes(dir / "big.png", png);
  const fs::path big_png = dir / "big.png";
  expect_bad_input(big_png, big_png.string() + " is 100000x100000 (10000.0 MP), above the limit of 200 MP");
  // JPEG: SOF declaring 65000x65000 (JPEG cannot say more than 65535).
  retarget::save_photo(dir / "big.jpg", small);
  Bytes jpg = read_bytes(dir / "big.jpg");
  const std::size_t sof = find(jpg, "\xFF\xC0");
  ASSERT_NE(sof, std::string::npos);
  jpg[sof + 5] = 0xFD, jpg[sof + 6] = 0xE8, jpg[sof + 7] = 0xFD, jpg[sof + 8] = 0xE8;
  write_bytes(dir / "big.jpg", jpg);
  expect_bad_input(dir / "big.jpg", "is 65000x65000 (4225.0 MP), above the limit of 200 MP");
  // TIFF: a hand-made directory declaring 100000x100000 8-bit grey in one strip.
  Bytes tif = {'I', 'I', 42, 0, 8, 0, 0, 0};
  const std::uint16_t entries[][3] = {{256, 4, 0},   {257, 4, 0}, {258, 3, 8}, {259, 3, 1}, {262, 3, 1},
                                      {273, 4, 200}, {277, 3, 1}, {278, 4, 0}, {279, 4, 16}};
  append_le(tif, std::size(entries), 2);
  for (const auto& e : entries) {
    append_le(tif, e[0], 2), append_le(tif, e[1], 2), append_le(tif, 1, 4);
    const bool size_tag = e[0] == 256 || e[0] == 257 || e[0] == 278;
    append_le(tif, size_tag ? 100000u : e[2], 4);
  }
  append_le(tif, 0, 4);
  tif.resize(216, 0);
  write_bytes(dir / "big.tif", tif);
  expect_bad_input(dir / "big.tif", "is 100000x100000 (10000.0 MP), above the limit of 200 MP");
  // WebP: an extended header (VP8X) declaring a 100000x100000 canvas.
  Bytes webp = {'R', 'I', 'F', 'F', 22, 0, 0, 0, 'W', 'E', 'B', 'P',
                'V', 'P', '8', 'X', 10, 0, 0, 0, 0,   0,   0,   0};
  append_le(webp, 99999, 3), append_le(webp, 99999, 3);
  write_bytes(dir / "big.webp", webp);
  expect_bad_input(dir / "big.webp", "is 100000x100000 (10000.0 MP), above the limit of 200 MP");

  // Ordinary files against a lower limit: refused just above their size, accepted at it.
  retarget::LoadOptions tight;
  tight.max_pixels = 64 * 48 - 1;
  retarget::LoadOptions exact;
  exact.max_pixels = 64 * 48;
  for (const std::string& ext : kExtensions) {
    retarget::save_photo(dir / ("n" + ext), small);
    expect_bad_input(dir / ("n" + ext), "is 64x48 (0.00307 MP), above the limit of 0.00307 MP", tight);
    EXPECT_NO_THROW(retarget::load_photo(dir / ("n" + ext), exact)) << ext;
    try {
      retarget::load_map(dir / ("n" + ext), tight);
      ADD_FAILURE() << "load_map must check the limit too";
    } catch (const Error& e) {
      EXPECT_EQ(e.kind(), ErrorKind::bad_input);
    }
  }
}

TEST(IoSave, RejectsBadRequestsAsUsageErrors) {
  TempDir dir;
  const Photo p = photo_of(noise(8, 8, 3, SampleType::u8, 1));
  const auto kind_of = [&](const fs::path& path, const Photo& photo, retarget::SaveOptions o) {
    try {
      retarget::save_photo(path, photo, o);
    } catch (const Error& e) {
      EXPECT_EQ(std::string(e.what()).find('\n'), std::string::npos);
      return e.kind();
    }
    return ErrorKind::internal;
  };
  EXPECT_EQ(kind_of(dir / "x.bmp", p, {}), ErrorKind::usage);
  EXPECT_EQ(kind_of(dir / "x.jpg", p, {0, false}), ErrorKind::usage);
  EXPECT_EQ(kind_of(dir / "x.jpg", p, {101, false}), ErrorKind::usage);
  EXPECT_EQ(kind_of(dir / "x.png", Photo{}, {}), ErrorKind::usage);
  EXPECT_EQ(kind_of(dir / "x.webp", photo_of(Image(16384, 1, 1, SampleType::u8)), {}), ErrorKind::io);
  EXPECT_TRUE(dir.listing().empty());
}
