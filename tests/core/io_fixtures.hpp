// Fixtures of the photo I/O tests (test_io_*.cpp): deterministic images, EXIF blocks built with
// libexif as an independent oracle, byte surgery on encoded files and orientation charts.
// File names are built with std::string::append, not "literal" + std::string: at -O3 GCC 12 reports
// a false -Wrestrict for the latter (GCC bug 105329), which stops the -Werror build.
#pragma once

#include <gtest/gtest.h>
#include <libexif/exif-data.h>
#include <libexif/exif-utils.h>
#include <signal.h>
#include <stdlib.h>
#include <sys/resource.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "retarget/atomic_file.hpp"
#include "retarget/error.hpp"
#include "retarget/exif.hpp"
#include "retarget/image.hpp"
#include "retarget/io.hpp"
#include "retarget/visualize.hpp"
#include "support/samples.hpp"
#include "support/temp_dir.hpp"

namespace fs = std::filesystem;
using retarget::Error;
using retarget::ErrorKind;
using retarget::FileFormat;
using retarget::Image;
using retarget::Photo;
using retarget::SampleType;
using Bytes = std::vector<std::uint8_t>;

// --- fixtures -----------------------------------------------------------------------------------

using retarget::test::TempDir;

inline Bytes read_bytes(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  return Bytes(std::istreambuf_iterator<char>(in), {});
}

inline void write_bytes(const fs::path& p, const Bytes& b) {
  std::ofstream out(p, std::ios::binary | std::ios::trunc);
  out.write(reinterpret_cast<const char*>(b.data()), static_cast<std::streamsize>(b.size()));
}

// Deterministic noise: exact codecs must reproduce every sample.
inline Image noise(int w, int h, int ch, SampleType type, std::uint32_t seed) {
  Image img(w, h, ch, type);
  std::uint32_t s = seed * 2654435761u + 1;
  const std::size_t n = static_cast<std::size_t>(w) * h * ch;
  for (std::size_t i = 0; i < n; ++i) {
    s ^= s << 13, s ^= s >> 17, s ^= s << 5;
    if (type == SampleType::u8)
      reinterpret_cast<std::uint8_t*>(img.data())[i] = static_cast<std::uint8_t>(s >> 24);
    else
      reinterpret_cast<std::uint16_t*>(img.data())[i] = static_cast<std::uint16_t>(s >> 16);
  }
  return img;
}

// Smooth gradients: what lossy codecs are made for, so their error stays small.
inline Image gradient(int w, int h, int ch, SampleType type) {
  Image img(w, h, ch, type);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x)
      for (int c = 0; c < ch; ++c) {
        const double v = 0.5 + 0.4 * std::sin(0.07 * x + 0.05 * y + 1.3 * c);
        const std::size_t i = (static_cast<std::size_t>(y) * w + x) * ch + c;
        if (type == SampleType::u8)
          reinterpret_cast<std::uint8_t*>(img.data())[i] = static_cast<std::uint8_t>(std::lround(v * 255));
        else
          reinterpret_cast<std::uint16_t*>(img.data())[i] =
              static_cast<std::uint16_t>(std::lround(v * 65535));
      }
  return img;
}

inline double sample(const Image& img, int x, int y, int c) {
  const std::size_t i = (static_cast<std::size_t>(y) * img.width() + x) * img.channels() + c;
  return img.type() == SampleType::u8 ? reinterpret_cast<const std::uint8_t*>(img.data())[i]
                                      : reinterpret_cast<const std::uint16_t*>(img.data())[i];
}

inline bool identical(const Image& a, const Image& b) {
  return a.width() == b.width() && a.height() == b.height() && a.channels() == b.channels() &&
         a.type() == b.type() && std::memcmp(a.data(), b.data(), a.size_bytes()) == 0;
}

struct Diff {
  double max = 0, mean = 0;
};
// Compares channel `ca` of a with channel `cb` of b over the whole image (same size, same type).
inline Diff diff(const Image& a, const Image& b, int channels) {
  Diff d;
  double sum = 0;
  for (int y = 0; y < a.height(); ++y)
    for (int x = 0; x < a.width(); ++x)
      for (int c = 0; c < channels; ++c) {
        const double e = std::fabs(sample(a, x, y, c) - sample(b, x, y, c));
        d.max = std::max(d.max, e);
        sum += e;
      }
  d.mean = sum / (static_cast<double>(a.width()) * a.height() * channels);
  return d;
}

inline Photo photo_of(Image img) {
  Photo p;
  p.pixels = std::move(img);
  return p;
}

// --- EXIF blobs built with libexif (the oracle, independent of the engine's EXIF code) ----------

struct ExifSpec {
  int orientation = 1;
  std::optional<std::uint32_t> pixel_x, pixel_y;
  bool camera = true;  // Make, Model, DateTimeOriginal, exposure settings, ...
  ExifByteOrder order = EXIF_BYTE_ORDER_MOTOROLA;
};

inline void put(ExifData* d, ExifIfd ifd, ExifTag tag, ExifFormat format, unsigned long n,
                const std::function<void(unsigned char*, ExifByteOrder)>& fill) {
  ExifMem* mem = exif_mem_new_default();
  ExifEntry* e = exif_entry_new_mem(mem);
  const unsigned size = exif_format_get_size(format) * static_cast<unsigned>(n);
  e->data = static_cast<unsigned char*>(exif_mem_alloc(mem, size));
  e->size = size;
  e->tag = tag;
  e->format = format;
  e->components = n;
  fill(e->data, exif_data_get_byte_order(d));
  exif_content_add_entry(d->ifd[ifd], e);
  exif_entry_unref(e);
  exif_mem_unref(mem);
}
inline void put_ascii(ExifData* d, ExifIfd ifd, ExifTag tag, const std::string& s) {
  put(d, ifd, tag, EXIF_FORMAT_ASCII, s.size() + 1,
      [&](unsigned char* p, ExifByteOrder) { std::memcpy(p, s.c_str(), s.size() + 1); });
}
inline void put_short(ExifData* d, ExifIfd ifd, ExifTag tag, unsigned v) {
  put(d, ifd, tag, EXIF_FORMAT_SHORT, 1,
      [&](unsigned char* p, ExifByteOrder o) { exif_set_short(p, o, static_cast<ExifShort>(v)); });
}
inline void put_long(ExifData* d, ExifIfd ifd, ExifTag tag, std::uint32_t v) {
  put(d, ifd, tag, EXIF_FORMAT_LONG, 1, [&](unsigned char* p, ExifByteOrder o) { exif_set_long(p, o, v); });
}
inline void put_rational(ExifData* d, ExifIfd ifd, ExifTag tag, ExifLong num, ExifLong den) {
  put(d, ifd, tag, EXIF_FORMAT_RATIONAL, 1, [&](unsigned char* p, ExifByteOrder o) {
    exif_set_rational(p, o, ExifRational{num, den});
  });
}

inline Bytes make_exif(const ExifSpec& spec) {
  ExifData* d = exif_data_new();
  exif_data_set_byte_order(d, spec.order);
  if (spec.camera) {
    put_ascii(d, EXIF_IFD_0, EXIF_TAG_MAKE, "RetargetCam");
    put_ascii(d, EXIF_IFD_0, EXIF_TAG_MODEL, "RS-1 Mark II");
    put_ascii(d, EXIF_IFD_0, EXIF_TAG_ARTIST, "A. Photographer");
    put_ascii(d, EXIF_IFD_0, EXIF_TAG_COPYRIGHT, "CC0");
    put_ascii(d, EXIF_IFD_0, EXIF_TAG_DATE_TIME, "2024:05:06 07:08:10");
    put_ascii(d, EXIF_IFD_EXIF, EXIF_TAG_DATE_TIME_ORIGINAL, "2024:05:06 07:08:09");
    put_rational(d, EXIF_IFD_EXIF, EXIF_TAG_EXPOSURE_TIME, 1, 125);
    put_rational(d, EXIF_IFD_EXIF, EXIF_TAG_FNUMBER, 28, 10);
    put_short(d, EXIF_IFD_EXIF, EXIF_TAG_ISO_SPEED_RATINGS, 400);
    put_rational(d, EXIF_IFD_EXIF, EXIF_TAG_FOCAL_LENGTH, 50, 1);
  }
  put_short(d, EXIF_IFD_0, EXIF_TAG_ORIENTATION, static_cast<unsigned>(spec.orientation));
  if (spec.pixel_x) put_long(d, EXIF_IFD_EXIF, EXIF_TAG_PIXEL_X_DIMENSION, *spec.pixel_x);
  if (spec.pixel_y) put_long(d, EXIF_IFD_EXIF, EXIF_TAG_PIXEL_Y_DIMENSION, *spec.pixel_y);
  unsigned char* buf = nullptr;
  unsigned int size = 0;
  exif_data_save_data(d, &buf, &size);
  Bytes out(buf, buf + size);
  free(buf);
  exif_data_unref(d);
  return out;
}

// Reads tags back without libexif's "fix to the specification" (which would add entries).
class ExifReader {
 public:
  explicit ExifReader(const Bytes& blob) : d_(exif_data_new()) {
    exif_data_unset_option(d_, EXIF_DATA_OPTION_FOLLOW_SPECIFICATION);
    if (!blob.empty()) exif_data_load_data(d_, blob.data(), static_cast<unsigned>(blob.size()));
  }
  ~ExifReader() { exif_data_unref(d_); }
  ExifReader(const ExifReader&) = delete;
  ExifReader& operator=(const ExifReader&) = delete;

  std::string text(ExifIfd ifd, ExifTag tag) const {
    ExifEntry* e = exif_content_get_entry(d_->ifd[ifd], tag);
    if (!e || e->format != EXIF_FORMAT_ASCII || !e->data) return "<missing>";
    return std::string(reinterpret_cast<const char*>(e->data),
                       strnlen(reinterpret_cast<const char*>(e->data), e->size));
  }
  std::optional<double> number(ExifIfd ifd, ExifTag tag) const {
    ExifEntry* e = exif_content_get_entry(d_->ifd[ifd], tag);
    if (!e || !e->data) return std::nullopt;
    const ExifByteOrder o = exif_data_get_byte_order(d_);
    switch (e->format) {
      case EXIF_FORMAT_SHORT: return exif_get_short(e->data, o);
      case EXIF_FORMAT_LONG: return exif_get_long(e->data, o);
      case EXIF_FORMAT_RATIONAL: {
        const ExifRational r = exif_get_rational(e->data, o);
        return r.denominator ? static_cast<double>(r.numerator) / r.denominator : 0.0;
      }
      default: return std::nullopt;
    }
  }

 private:
  ExifData* d_;
};

inline void expect_camera_tags(const Bytes& exif, const std::string& where) {
  SCOPED_TRACE(where);
  ASSERT_FALSE(exif.empty());
  ASSERT_GE(exif.size(), 6u);
  EXPECT_EQ(0, std::memcmp(exif.data(), "Exif\0\0", 6)) << "Photo::exif keeps the Exif prefix";
  const ExifReader r(exif);
  EXPECT_EQ(r.text(EXIF_IFD_0, EXIF_TAG_MAKE), "RetargetCam");
  EXPECT_EQ(r.text(EXIF_IFD_0, EXIF_TAG_MODEL), "RS-1 Mark II");
  EXPECT_EQ(r.text(EXIF_IFD_0, EXIF_TAG_ARTIST), "A. Photographer");
  EXPECT_EQ(r.text(EXIF_IFD_0, EXIF_TAG_COPYRIGHT), "CC0");
  EXPECT_EQ(r.text(EXIF_IFD_EXIF, EXIF_TAG_DATE_TIME_ORIGINAL), "2024:05:06 07:08:09");
  EXPECT_NEAR(r.number(EXIF_IFD_EXIF, EXIF_TAG_EXPOSURE_TIME).value_or(-1), 1.0 / 125, 1e-9);
  EXPECT_NEAR(r.number(EXIF_IFD_EXIF, EXIF_TAG_FNUMBER).value_or(-1), 2.8, 1e-9);
  EXPECT_EQ(r.number(EXIF_IFD_EXIF, EXIF_TAG_ISO_SPEED_RATINGS).value_or(-1), 400);
  EXPECT_NEAR(r.number(EXIF_IFD_EXIF, EXIF_TAG_FOCAL_LENGTH).value_or(-1), 50, 1e-9);
  EXPECT_EQ(retarget::exif_orientation(exif), 1);
}

// The sRGB profile shipped inside chelsea_cat.png: a real ICC profile to carry around.
inline const Bytes& srgb_profile() {
  static const Bytes icc = retarget::load_photo(retarget::test::sample_path("chelsea_cat.png")).icc;
  return icc;
}

// --- byte surgery helpers ---------------------------------------------------------------------

inline std::uint32_t crc32(const std::uint8_t* p, std::size_t n) {
  std::uint32_t c = 0xffffffffu;
  for (std::size_t i = 0; i < n; ++i) {
    c ^= p[i];
    for (int k = 0; k < 8; ++k) c = (c >> 1) ^ (0xedb88320u & (0u - (c & 1u)));
  }
  return ~c;
}
inline void put_be32(std::uint8_t* p, std::uint32_t v) {
  p[0] = static_cast<std::uint8_t>(v >> 24), p[1] = static_cast<std::uint8_t>(v >> 16);
  p[2] = static_cast<std::uint8_t>(v >> 8), p[3] = static_cast<std::uint8_t>(v);
}
inline std::uint32_t be32(const std::uint8_t* p) {
  return (std::uint32_t{p[0]} << 24) | (std::uint32_t{p[1]} << 16) | (std::uint32_t{p[2]} << 8) | p[3];
}
inline void put_le(Bytes& b, std::size_t at, std::uint64_t v, int n) {
  for (int i = 0; i < n; ++i) b[at + i] = static_cast<std::uint8_t>(v >> (8 * i));
}
inline void append_le(Bytes& b, std::uint64_t v, int n) {
  for (int i = 0; i < n; ++i) b.push_back(static_cast<std::uint8_t>(v >> (8 * i)));
}
inline std::size_t find(const Bytes& b, const std::string& needle, std::size_t from = 0) {
  const auto it =
      std::search(b.begin() + static_cast<std::ptrdiff_t>(from), b.end(), needle.begin(), needle.end(),
                  [](std::uint8_t x, char y) { return x == static_cast<std::uint8_t>(y); });
  return it == b.end() ? std::string::npos : static_cast<std::size_t>(it - b.begin());
}

// Offset of a PNG chunk's length field, or npos.
inline std::size_t png_chunk(const Bytes& b, const char type[5]) {
  for (std::size_t at = 8; at + 12 <= b.size();) {
    const std::uint32_t len = be32(&b[at]);
    if (std::memcmp(&b[at + 4], type, 4) == 0) return at;
    at += 12 + len;
  }
  return std::string::npos;
}
inline void fix_png_crc(Bytes& b, std::size_t chunk) {
  const std::uint32_t len = be32(&b[chunk]);
  put_be32(&b[chunk + 8 + len], crc32(&b[chunk + 4], len + 4));
}

// Sets the Orientation entry of IFD0 in a TIFF structure starting at `tiff` (a TIFF file, or the
// TIFF part of an EXIF block).
inline bool patch_orientation(Bytes& b, std::size_t tiff, int orientation) {
  const bool le = b[tiff] == 'I';
  const auto rd = [&](std::size_t at, int n) {
    std::uint32_t v = 0;
    for (int i = 0; i < n; ++i) v |= std::uint32_t{b[tiff + at + (le ? i : n - 1 - i)]} << (8 * i);
    return v;
  };
  const std::uint32_t ifd = rd(4, 4);
  const std::uint32_t n = rd(ifd, 2);
  for (std::uint32_t i = 0; i < n; ++i) {
    const std::size_t e = ifd + 2 + 12 * i;
    if (rd(e, 2) == 274) {
      const std::size_t v = tiff + e + 8;
      b[v + (le ? 0 : 1)] = static_cast<std::uint8_t>(orientation);
      b[v + (le ? 1 : 0)] = 0;
      return true;
    }
  }
  return false;
}

// Expects load_photo(path) to throw Error(bad_input) with a one-line message naming the file and
// containing `fragment`.
inline void expect_bad_input(const fs::path& path, const std::string& fragment,
                             const retarget::LoadOptions& options = {}) {
  try {
    retarget::load_photo(path, options);
    ADD_FAILURE() << path << " loaded, expected an error containing \"" << fragment << "\"";
  } catch (const Error& e) {
    EXPECT_EQ(e.kind(), ErrorKind::bad_input) << e.what();
    const std::string m = e.what();
    EXPECT_NE(m.find(path.string()), std::string::npos) << "message must name the file: " << m;
    EXPECT_NE(m.find(fragment), std::string::npos) << "message: " << m;
    EXPECT_EQ(m.find('\n'), std::string::npos) << "message must be one line: " << m;
  }
}

inline const std::array<std::string, 4> kExtensions = {".jpg", ".png", ".tif", ".webp"};

// --- orientation charts ---------------------------------------------------------------------

// Stored 64x32 with a red block at the stored top-left and a green one at the stored top-right.
inline Image orientation_chart() {
  Image img(64, 32, 3, SampleType::u8);
  for (int y = 0; y < 32; ++y)
    for (int x = 0; x < 64; ++x) {
      std::uint8_t* px = img.row<std::uint8_t>(y) + x * 3;
      px[0] = px[1] = px[2] = 128;
      if (y < 16 && x < 16) px[0] = 230, px[1] = 20, px[2] = 20;
      if (y < 16 && x >= 48) px[0] = 20, px[1] = 230, px[2] = 20;
    }
  return img;
}

// The EXIF definition of the tag: for each value, which side of the displayed image the stored
// row 0 and the stored column 0 are on.
enum Side { top, bottom, left, right };
struct Placement {
  Side row0, col0;
};
inline constexpr Placement kPlacement[9] = {{top, left},     {top, left},     {top, right},
                                            {bottom, right}, {bottom, left},  {left, top},
                                            {right, top},    {right, bottom}, {left, bottom}};
inline Side opposite(Side s) {
  return s == top ? bottom : s == bottom ? top : s == left ? right : left;
}

// Centre of the 16x16 block in the displayed corner where sides a and b meet.
inline std::pair<int, int> corner(Side a, Side b, int w, int h) {
  const bool is_left = a == left || b == left, is_top = a == top || b == top;
  return {is_left ? 8 : w - 8, is_top ? 8 : h - 8};
}

inline void expect_upright(const Photo& p, int orientation) {
  SCOPED_TRACE("orientation " + std::to_string(orientation));
  const bool swapped = orientation >= 5;
  ASSERT_EQ(p.pixels.width(), swapped ? 32 : 64);
  ASSERT_EQ(p.pixels.height(), swapped ? 64 : 32);
  const Placement pl = kPlacement[orientation];
  const auto [rx, ry] = corner(pl.row0, pl.col0, p.pixels.width(), p.pixels.height());
  const auto [gx, gy] = corner(pl.row0, opposite(pl.col0), p.pixels.width(), p.pixels.height());
  EXPECT_GT(sample(p.pixels, rx, ry, 0), 180);  // red where a viewer shows the stored top-left
  EXPECT_LT(sample(p.pixels, rx, ry, 1), 80);
  EXPECT_GT(sample(p.pixels, gx, gy, 1), 180);  // green where it shows the stored top-right
  EXPECT_LT(sample(p.pixels, gx, gy, 0), 80);
  EXPECT_EQ(retarget::exif_orientation(p.exif), 1) << "the block must now say the pixels are upright";
  EXPECT_EQ(ExifReader(p.exif).text(EXIF_IFD_0, EXIF_TAG_MAKE), "RetargetCam");
}

// Writes the chart in `ext` with EXIF orientation 1, then patches the stored orientation to `o`
// in the file bytes (the way a camera would have written it).
inline fs::path chart_file(const TempDir& dir, const std::string& ext, int o) {
  const fs::path path = dir / std::string("o").append(std::to_string(o)).append(ext);
  Photo p = photo_of(orientation_chart());
  p.exif = make_exif({});
  retarget::save_photo(path, p, {95, true});
  Bytes b = read_bytes(path);
  bool ok = false;
  if (ext == ".jpg") {
    ok = patch_orientation(b, find(b, std::string("Exif\0\0", 6)) + 6, o);
  } else if (ext == ".png") {
    const std::size_t c = png_chunk(b, "eXIf");
    ok = c != std::string::npos && patch_orientation(b, c + 8, o);
    if (ok) fix_png_crc(b, c);
  } else if (ext == ".webp") {
    ok = patch_orientation(b, find(b, "EXIF") + 8, o);
  } else {
    ok = patch_orientation(b, 0, o);  // a TIFF file is itself the TIFF structure
  }
  EXPECT_TRUE(ok) << "no Orientation entry to patch in " << path;
  write_bytes(path, b);
  return path;
}
