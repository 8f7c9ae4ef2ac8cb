// Photo I/O: round trips per format, depth and channel count; ICC/EXIF carried within and across
// formats; EXIF orientation applied on load; truncated, corrupt, oversized and mislabelled files
// refused with one-line messages; atomic writes. Fixtures are generated in a temporary folder.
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

namespace fs = std::filesystem;
using retarget::Error;
using retarget::ErrorKind;
using retarget::FileFormat;
using retarget::Image;
using retarget::Photo;
using retarget::SampleType;
using Bytes = std::vector<std::uint8_t>;

namespace {

// --- fixtures -----------------------------------------------------------------------------------

class TempDir {
 public:
  TempDir() {
    std::string tmpl = (fs::temp_directory_path() / "retarget-io-XXXXXX").string();
    if (!::mkdtemp(tmpl.data())) throw std::runtime_error("mkdtemp failed");
    path_ = tmpl;
  }
  ~TempDir() {
    std::error_code ec;
    fs::permissions(path_, fs::perms::owner_all, fs::perm_options::add, ec);
    fs::remove_all(path_, ec);
  }
  fs::path operator/(const std::string& name) const { return path_ / name; }
  const fs::path& path() const { return path_; }
  std::vector<std::string> listing() const {
    std::vector<std::string> names;
    for (const auto& e : fs::directory_iterator(path_)) names.push_back(e.path().filename().string());
    std::sort(names.begin(), names.end());
    return names;
  }

 private:
  fs::path path_;
};

Bytes read_bytes(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  return Bytes(std::istreambuf_iterator<char>(in), {});
}

void write_bytes(const fs::path& p, const Bytes& b) {
  std::ofstream out(p, std::ios::binary | std::ios::trunc);
  out.write(reinterpret_cast<const char*>(b.data()), static_cast<std::streamsize>(b.size()));
}

// Deterministic noise: exact codecs must reproduce every sample.
Image noise(int w, int h, int ch, SampleType type, std::uint32_t seed) {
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
Image gradient(int w, int h, int ch, SampleType type) {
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

double sample(const Image& img, int x, int y, int c) {
  const std::size_t i = (static_cast<std::size_t>(y) * img.width() + x) * img.channels() + c;
  return img.type() == SampleType::u8 ? reinterpret_cast<const std::uint8_t*>(img.data())[i]
                                      : reinterpret_cast<const std::uint16_t*>(img.data())[i];
}

bool identical(const Image& a, const Image& b) {
  return a.width() == b.width() && a.height() == b.height() && a.channels() == b.channels() &&
         a.type() == b.type() && std::memcmp(a.data(), b.data(), a.size_bytes()) == 0;
}

struct Diff {
  double max = 0, mean = 0;
};
// Compares channel `ca` of a with channel `cb` of b over the whole image (same size, same type).
Diff diff(const Image& a, const Image& b, int channels) {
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

Photo photo_of(Image img) {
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

void put(ExifData* d, ExifIfd ifd, ExifTag tag, ExifFormat format, unsigned long n,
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
void put_ascii(ExifData* d, ExifIfd ifd, ExifTag tag, const std::string& s) {
  put(d, ifd, tag, EXIF_FORMAT_ASCII, s.size() + 1,
      [&](unsigned char* p, ExifByteOrder) { std::memcpy(p, s.c_str(), s.size() + 1); });
}
void put_short(ExifData* d, ExifIfd ifd, ExifTag tag, unsigned v) {
  put(d, ifd, tag, EXIF_FORMAT_SHORT, 1,
      [&](unsigned char* p, ExifByteOrder o) { exif_set_short(p, o, static_cast<ExifShort>(v)); });
}
void put_long(ExifData* d, ExifIfd ifd, ExifTag tag, std::uint32_t v) {
  put(d, ifd, tag, EXIF_FORMAT_LONG, 1, [&](unsigned char* p, ExifByteOrder o) { exif_set_long(p, o, v); });
}
void put_rational(ExifData* d, ExifIfd ifd, ExifTag tag, ExifLong num, ExifLong den) {
  put(d, ifd, tag, EXIF_FORMAT_RATIONAL, 1, [&](unsigned char* p, ExifByteOrder o) {
    exif_set_rational(p, o, ExifRational{num, den});
  });
}

Bytes make_exif(const ExifSpec& spec) {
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

void expect_camera_tags(const Bytes& exif, const std::string& where) {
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
const Bytes& srgb_profile() {
  static const Bytes icc = retarget::load_photo(fs::path(RETARGET_SAMPLES_DIR) / "chelsea_cat.png").icc;
  return icc;
}

// --- byte surgery helpers ---------------------------------------------------------------------

std::uint32_t crc32(const std::uint8_t* p, std::size_t n) {
  std::uint32_t c = 0xffffffffu;
  for (std::size_t i = 0; i < n; ++i) {
    c ^= p[i];
    for (int k = 0; k < 8; ++k) c = (c >> 1) ^ (0xedb88320u & (0u - (c & 1u)));
  }
  return ~c;
}
void put_be32(std::uint8_t* p, std::uint32_t v) {
  p[0] = static_cast<std::uint8_t>(v >> 24), p[1] = static_cast<std::uint8_t>(v >> 16);
  p[2] = static_cast<std::uint8_t>(v >> 8), p[3] = static_cast<std::uint8_t>(v);
}
std::uint32_t be32(const std::uint8_t* p) {
  return (std::uint32_t{p[0]} << 24) | (std::uint32_t{p[1]} << 16) | (std::uint32_t{p[2]} << 8) | p[3];
}
void put_le(Bytes& b, std::size_t at, std::uint64_t v, int n) {
  for (int i = 0; i < n; ++i) b[at + i] = static_cast<std::uint8_t>(v >> (8 * i));
}
void append_le(Bytes& b, std::uint64_t v, int n) {
  for (int i = 0; i < n; ++i) b.push_back(static_cast<std::uint8_t>(v >> (8 * i)));
}
std::size_t find(const Bytes& b, const std::string& needle, std::size_t from = 0) {
  const auto it =
      std::search(b.begin() + static_cast<std::ptrdiff_t>(from), b.end(), needle.begin(), needle.end(),
                  [](std::uint8_t x, char y) { return x == static_cast<std::uint8_t>(y); });
  return it == b.end() ? std::string::npos : static_cast<std::size_t>(it - b.begin());
}

// Offset of a PNG chunk's length field, or npos.
std::size_t png_chunk(const Bytes& b, const char type[5]) {
  for (std::size_t at = 8; at + 12 <= b.size();) {
    const std::uint32_t len = be32(&b[at]);
    if (std::memcmp(&b[at + 4], type, 4) == 0) return at;
    at += 12 + len;
  }
  return std::string::npos;
}
void fix_png_crc(Bytes& b, std::size_t chunk) {
  const std::uint32_t len = be32(&b[chunk]);
  put_be32(&b[chunk + 8 + len], crc32(&b[chunk + 4], len + 4));
}

// Sets the Orientation entry of IFD0 in a TIFF structure starting at `tiff` (a TIFF file, or the
// TIFF part of an EXIF block).
bool patch_orientation(Bytes& b, std::size_t tiff, int orientation) {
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
void expect_bad_input(const fs::path& path, const std::string& fragment,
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

const std::array<std::string, 4> kExtensions = {".jpg", ".png", ".tif", ".webp"};

}  // namespace

// --- format detection ---------------------------------------------------------------------------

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

// --- round trips ------------------------------------------------------------------------------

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

TEST(IoRoundTrip, WebpLosslessIsExactForRgbAndRgba) {
  TempDir dir;
  for (int ch : {3, 4}) {
    Image img = noise(41, 19, ch, SampleType::u8, static_cast<std::uint32_t>(ch));
    if (ch == 4)  // colours under fully transparent pixels must survive too ("exact")
      for (int x = 0; x < 41; x += 3) img.row<std::uint8_t>(5)[x * 4 + 3] = 0;
    retarget::SaveOptions o;
    o.jpeg_quality = 100;
    retarget::save_photo(dir / ("l" + std::to_string(ch) + ".webp"), photo_of(img), o);
    const Photo back = retarget::load_photo(dir / ("l" + std::to_string(ch) + ".webp"));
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

TEST(IoRoundTrip, JpegGreyAndRgbWithinTolerance) {
  TempDir dir;
  for (int ch : {1, 3}) {
    const Image img = gradient(80, 48, ch, SampleType::u8);
    const fs::path p = dir / ("j" + std::to_string(ch) + ".jpg");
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

TEST(IoRoundTrip, BundledSamplesLoadAndSurviveEveryFormat) {
  TempDir dir;
  const fs::path samples = RETARGET_SAMPLES_DIR;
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

// --- layouts our writers never produce, built by hand ------------------------------------------

namespace {

// A classic, uncompressed TIFF written byte by byte, so the reader meets strips and tiles,
// separate planes, big-endian samples, palettes and the rest without going through libtiff.
struct TiffSpec {
  int width = 0, height = 0, spp = 1, bps = 8, photometric = 1;
  bool separate = false;
  int tile = 0;  // tile side (a multiple of 16); 0 for strips
  int rows_per_strip = 4;
  bool big_endian = false;
  std::vector<std::uint16_t> colormap;  // 3 * 2^bps entries (R..., G..., B...)
  std::vector<std::uint16_t> extra;     // ExtraSamples values
  Bytes icc;
};

Bytes make_tiff(const TiffSpec& t, const std::function<unsigned(int x, int y, int s)>& value) {
  const bool be = t.big_endian;
  Bytes f = be ? Bytes{'M', 'M', 0, 42, 0, 0, 0, 0} : Bytes{'I', 'I', 42, 0, 0, 0, 0, 0};
  const auto put = [&](Bytes& b, std::uint64_t v, int n) {
    for (int i = 0; i < n; ++i) b.push_back(static_cast<std::uint8_t>(v >> (8 * (be ? n - 1 - i : i))));
  };
  const auto set = [&](std::size_t at, std::uint64_t v, int n) {
    for (int i = 0; i < n; ++i) f[at + i] = static_cast<std::uint8_t>(v >> (8 * (be ? n - 1 - i : i)));
  };
  // Pixel blocks: each row of a block packs its samples MSB first and ends on a byte boundary.
  const int bw = t.tile ? t.tile : t.width, bh = t.tile ? t.tile : t.rows_per_strip;
  const int planes = t.separate ? t.spp : 1, per_block = t.separate ? 1 : t.spp;
  std::vector<std::uint32_t> offsets, counts;
  for (int p = 0; p < planes; ++p)
    for (int by = 0; by < t.height; by += bh)
      for (int bx = 0; bx < t.width; bx += bw) {
        offsets.push_back(static_cast<std::uint32_t>(f.size()));
        const int rows = t.tile ? bh : std::min(bh, t.height - by);
        for (int r = 0; r < rows; ++r) {
          unsigned acc = 0, bits = 0;
          for (int x = bx; x < bx + bw; ++x)
            for (int k = 0; k < per_block; ++k) {
              const int s = t.separate ? p : k;
              const bool inside = x < t.width && by + r < t.height;
              const unsigned v = inside ? value(x, by + r, s) : 0;
              if (t.bps == 16) {
                put(f, v, 2);
              } else if (t.bps == 8) {
                f.push_back(static_cast<std::uint8_t>(v));
              } else {
                acc = (acc << t.bps) | v, bits += static_cast<unsigned>(t.bps);
                if (bits == 8) f.push_back(static_cast<std::uint8_t>(acc)), acc = bits = 0;
              }
            }
          if (bits) f.push_back(static_cast<std::uint8_t>(acc << (8 - bits)));
        }
        counts.push_back(static_cast<std::uint32_t>(f.size() - offsets.back()));
      }
  if (f.size() % 2) f.push_back(0);
  // The directory, entries sorted by tag; values over 4 bytes go after it.
  struct Entry {
    std::uint16_t tag, type;
    std::vector<std::uint32_t> values;
    Bytes raw;  // for UNDEFINED
  };
  const std::uint16_t SHORT = 3, LONG = 4, UNDEF = 7;
  std::vector<Entry> e = {
      {256, LONG, {static_cast<std::uint32_t>(t.width)}, {}},
      {257, LONG, {static_cast<std::uint32_t>(t.height)}, {}},
      {258, SHORT, std::vector<std::uint32_t>(static_cast<std::size_t>(t.spp), t.bps), {}},
      {259, SHORT, {1}, {}},
      {262, SHORT, {static_cast<std::uint32_t>(t.photometric)}, {}},
      {277, SHORT, {static_cast<std::uint32_t>(t.spp)}, {}},
      {284, SHORT, {t.separate ? 2u : 1u}, {}}};
  if (t.tile) {
    e.push_back({322, LONG, {static_cast<std::uint32_t>(t.tile)}, {}});
    e.push_back({323, LONG, {static_cast<std::uint32_t>(t.tile)}, {}});
    e.push_back({324, LONG, offsets, {}});
    e.push_back({325, LONG, counts, {}});
  } else {
    e.push_back({273, LONG, offsets, {}});
    e.push_back({278, LONG, {static_cast<std::uint32_t>(t.rows_per_strip)}, {}});
    e.push_back({279, LONG, counts, {}});
  }
  if (!t.colormap.empty()) e.push_back({320, SHORT, {t.colormap.begin(), t.colormap.end()}, {}});
  if (!t.extra.empty()) e.push_back({338, SHORT, {t.extra.begin(), t.extra.end()}, {}});
  if (!t.icc.empty()) e.push_back({34675, UNDEF, {}, t.icc});
  std::sort(e.begin(), e.end(), [](const Entry& a, const Entry& b) { return a.tag < b.tag; });
  const std::size_t ifd = f.size();
  set(4, ifd, 4);
  put(f, e.size(), 2);
  std::vector<std::pair<std::size_t, const Entry*>> later;
  for (const Entry& en : e) {
    put(f, en.tag, 2), put(f, en.type, 2);
    const std::size_t n = en.type == UNDEF ? en.raw.size() : en.values.size();
    put(f, n, 4);
    const std::size_t bytes = n * (en.type == SHORT ? 2 : en.type == LONG ? 4 : 1);
    if (bytes <= 4) {
      std::size_t used = 0;
      for (std::uint32_t v : en.values) put(f, v, en.type == SHORT ? 2 : 4), used += en.type == SHORT ? 2 : 4;
      for (std::uint8_t b : en.raw) f.push_back(b), ++used;
      for (; used < 4; ++used) f.push_back(0);
    } else {
      later.push_back({f.size(), &en});
      put(f, 0, 4);
    }
  }
  put(f, 0, 4);  // no next directory
  for (const auto& [slot, en] : later) {
    set(slot, f.size(), 4);
    for (std::uint32_t v : en->values) put(f, v, en->type == SHORT ? 2 : 4);
    f.insert(f.end(), en->raw.begin(), en->raw.end());
    if (f.size() % 2) f.push_back(0);
  }
  return f;
}

unsigned chart(int x, int y, int s) {
  return static_cast<unsigned>((x * 7 + y * 13 + s * 61) % 256);
}

}  // namespace

TEST(IoTiffLayouts, StripsTilesAndPlanesGiveTheSamePixels) {
  TempDir dir;
  Image expected(37, 21, 3, SampleType::u8);
  for (int y = 0; y < 21; ++y)
    for (int x = 0; x < 37; ++x)
      for (int c = 0; c < 3; ++c)
        expected.row<std::uint8_t>(y)[x * 3 + c] = static_cast<std::uint8_t>(chart(x, y, c));
  for (bool separate : {false, true})
    for (int tile : {0, 16})
      for (bool be : {false, true}) {
        SCOPED_TRACE(std::string(separate ? "separate" : "contiguous") + (tile ? " tiles" : " strips") +
                     (be ? " big-endian" : " little-endian"));
        TiffSpec t;
        t.width = 37, t.height = 21, t.spp = 3, t.photometric = 2, t.separate = separate, t.tile = tile;
        t.big_endian = be;
        write_bytes(dir / "l.tif", make_tiff(t, chart));
        EXPECT_TRUE(identical(retarget::load_photo(dir / "l.tif").pixels, expected));
      }
}

TEST(IoTiffLayouts, SixteenBitBigEndianAndSeparateAlpha) {
  TempDir dir;
  TiffSpec t;
  t.width = 19, t.height = 9, t.spp = 4, t.bps = 16, t.photometric = 2, t.separate = true,
  t.big_endian = true;
  t.extra = {2};  // unassociated alpha
  const auto v = [](int x, int y, int s) {
    return static_cast<unsigned>(x * 3001 + y * 517 + s * 9999) % 65536;
  };
  write_bytes(dir / "w.tif", make_tiff(t, v));
  const Photo p = retarget::load_photo(dir / "w.tif");
  ASSERT_EQ(p.pixels.channels(), 4);
  ASSERT_EQ(p.pixels.type(), SampleType::u16);
  for (int y = 0; y < 9; ++y)
    for (int x = 0; x < 19; ++x)
      for (int c = 0; c < 4; ++c)
        ASSERT_EQ(sample(p.pixels, x, y, c), v(x, y, c)) << x << "," << y << "," << c;
}

TEST(IoTiffLayouts, GreyPaletteAndLowBitDepths) {
  TempDir dir;
  // Min-is-white: 0 is white.
  TiffSpec w;
  w.width = 10, w.height = 5, w.photometric = 0;
  write_bytes(dir / "w.tif", make_tiff(w, chart));
  const Photo white = retarget::load_photo(dir / "w.tif");
  ASSERT_EQ(white.pixels.channels(), 1);
  EXPECT_EQ(sample(white.pixels, 3, 2, 0), 255 - chart(3, 2, 0));
  // 1-bit min-is-black: 0 and 255.
  TiffSpec bilevel;
  bilevel.width = 21, bilevel.height = 3, bilevel.bps = 1;
  const auto checker = [](int x, int y, int) { return static_cast<unsigned>((x + y) % 2); };
  write_bytes(dir / "b.tif", make_tiff(bilevel, checker));
  const Photo b = retarget::load_photo(dir / "b.tif");
  for (int x = 0; x < 21; ++x) EXPECT_EQ(sample(b.pixels, x, 1, 0), (x + 1) % 2 ? 255 : 0) << x;
  // 8-bit palette with a 16-bit colour map, and 4-bit with an 8-bit-style map.
  for (int bps : {8, 4}) {
    TiffSpec pal;
    pal.width = 12, pal.height = 4, pal.bps = bps, pal.photometric = 3;
    const unsigned n = 1u << bps;
    pal.colormap.resize(3 * n);
    const auto colour = [&](unsigned i, int c) {
      return static_cast<unsigned>((i * 37 + static_cast<unsigned>(c) * 90) % 256);
    };
    for (unsigned i = 0; i < n; ++i)
      for (int c = 0; c < 3; ++c)
        pal.colormap[c * n + i] = static_cast<std::uint16_t>(colour(i, c) * (bps == 8 ? 257 : 1));
    const auto index = [&](int x, int y, int) { return static_cast<unsigned>(x * 5 + y) % n; };
    write_bytes(dir / "p.tif", make_tiff(pal, index));
    const Photo p = retarget::load_photo(dir / "p.tif");
    ASSERT_EQ(p.pixels.channels(), 3) << bps;
    for (int c = 0; c < 3; ++c) EXPECT_EQ(sample(p.pixels, 7, 3, c), colour(index(7, 3, 0), c)) << bps;
  }
}

TEST(IoTiffLayouts, PremultipliedAlphaAndCmykViaTheRgbaReader) {
  TempDir dir;
  TiffSpec assoc;
  assoc.width = 4, assoc.height = 1, assoc.spp = 4, assoc.photometric = 2, assoc.extra = {1};
  const unsigned alpha[4] = {255, 128, 64, 0};
  write_bytes(dir / "a.tif", make_tiff(assoc, [&](int x, int, int s) {
                return s == 3 ? alpha[x] : 200 * alpha[x] / 255;  // colour 200, premultiplied
              }));
  const Photo a = retarget::load_photo(dir / "a.tif");
  ASSERT_EQ(a.pixels.channels(), 4);
  for (int x = 0; x < 3; ++x) EXPECT_NEAR(sample(a.pixels, x, 0, 0), 200, 4) << x;
  EXPECT_EQ(sample(a.pixels, 2, 0, 3), 64);

  TiffSpec cmyk;
  cmyk.width = 3, cmyk.height = 2, cmyk.spp = 4, cmyk.photometric = 5;
  cmyk.icc = Bytes(132, 0);
  std::memcpy(cmyk.icc.data() + 16, "CMYK", 4);
  const unsigned ink[3][4] = {{255, 0, 0, 0}, {0, 0, 0, 255}, {0, 128, 0, 0}};
  write_bytes(dir / "c.tif", make_tiff(cmyk, [&](int x, int, int s) { return ink[x][s]; }));
  const Photo c = retarget::load_photo(dir / "c.tif");
  ASSERT_EQ(c.pixels.channels(), 3);
  EXPECT_NEAR(sample(c.pixels, 0, 1, 0), 0, 1);  // cyan
  EXPECT_NEAR(sample(c.pixels, 0, 1, 1), 255, 1);
  EXPECT_NEAR(sample(c.pixels, 1, 1, 1), 0, 1);    // black
  EXPECT_NEAR(sample(c.pixels, 2, 1, 1), 127, 1);  // half magenta
  EXPECT_TRUE(c.icc.empty()) << "a CMYK profile does not describe the RGB pixels";
}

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

// --- conversions the formats force --------------------------------------------------------------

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

// --- metadata -----------------------------------------------------------------------------------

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
    const std::string quoted = "'" + file.string() + "'";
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

// --- orientation --------------------------------------------------------------------------------

namespace {

// Stored 64x32 with a red block at the stored top-left and a green one at the stored top-right.
Image orientation_chart() {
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
constexpr Placement kPlacement[9] = {{top, left},     {top, left},     {top, right},
                                     {bottom, right}, {bottom, left},  {left, top},
                                     {right, top},    {right, bottom}, {left, bottom}};
Side opposite(Side s) {
  return s == top ? bottom : s == bottom ? top : s == left ? right : left;
}

// Centre of the 16x16 block in the displayed corner where sides a and b meet.
std::pair<int, int> corner(Side a, Side b, int w, int h) {
  const bool is_left = a == left || b == left, is_top = a == top || b == top;
  return {is_left ? 8 : w - 8, is_top ? 8 : h - 8};
}

void expect_upright(const Photo& p, int orientation) {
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
fs::path chart_file(const TempDir& dir, const std::string& ext, int o) {
  const fs::path path = dir / ("o" + std::to_string(o) + ext);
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

}  // namespace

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

// --- bad inputs -------------------------------------------------------------------------------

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

// --- saving -------------------------------------------------------------------------------------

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

TEST(IoAtomic, ExistingFileIsRefusedAndLeftByteIdentical) {
  TempDir dir;
  const Bytes original = {'k', 'e', 'e', 'p', ' ', 'm', 'e'};
  write_bytes(dir / "out.jpg", original);
  try {
    retarget::save_photo(dir / "out.jpg", photo_of(noise(8, 8, 3, SampleType::u8, 1)));
    ADD_FAILURE() << "overwrote without permission";
  } catch (const Error& e) {
    EXPECT_EQ(e.kind(), ErrorKind::io);
    EXPECT_EQ(std::string(e.what()), (dir / "out.jpg").string() + " exists (use --overwrite to replace it)");
  }
  EXPECT_EQ(read_bytes(dir / "out.jpg"), original);
  EXPECT_THROW(retarget::write_file_atomically(dir / "out.jpg", "new", false), Error);
  EXPECT_EQ(read_bytes(dir / "out.jpg"), original);
  EXPECT_EQ(dir.listing(), std::vector<std::string>{"out.jpg"});

  retarget::save_photo(dir / "out.jpg", photo_of(noise(8, 8, 3, SampleType::u8, 1)), {95, true});
  EXPECT_EQ(retarget::load_photo(dir / "out.jpg").pixels.width(), 8);
  EXPECT_EQ(dir.listing(), std::vector<std::string>{"out.jpg"});
}

TEST(IoAtomic, ReplacingKeepsPermissions) {
  TempDir dir;
  write_bytes(dir / "plan.json", {'{', '}'});
  fs::permissions(dir / "plan.json", fs::perms::owner_read | fs::perms::owner_write);
  retarget::write_file_atomically(dir / "plan.json", "{\"a\":1}", true);
  EXPECT_EQ(read_bytes(dir / "plan.json"), (Bytes{'{', '"', 'a', '"', ':', '1', '}'}));
  EXPECT_EQ(fs::status(dir / "plan.json").permissions() & fs::perms::all,
            fs::perms::owner_read | fs::perms::owner_write);
}

TEST(IoAtomic, FailedWritesLeaveNothingBehind) {
  TempDir dir;
  const Photo p = photo_of(noise(32, 32, 3, SampleType::u8, 1));
  // The destination folder does not exist.
  try {
    retarget::save_photo(dir / "missing" / "x.png", p);
    ADD_FAILURE();
  } catch (const Error& e) {
    EXPECT_EQ(e.kind(), ErrorKind::io);
    EXPECT_NE(std::string(e.what()).find((dir / "missing" / "x.png").string()), std::string::npos)
        << e.what();
  }
  EXPECT_TRUE(dir.listing().empty());
  // The write itself fails half-way (file size limit), after the temporary was created.
  ::signal(SIGXFSZ, SIG_IGN);
  rlimit old{};
  ::getrlimit(RLIMIT_FSIZE, &old);
  rlimit small = old;
  small.rlim_cur = 1000;
  ASSERT_EQ(::setrlimit(RLIMIT_FSIZE, &small), 0);
  std::string error;
  try {
    retarget::write_file_atomically(dir / "big.bin", std::string(100000, 'x'), false);
  } catch (const Error& e) {
    error = e.what();
  }
  ::setrlimit(RLIMIT_FSIZE, &old);
  EXPECT_NE(error.find("cannot write"), std::string::npos) << error;
  EXPECT_TRUE(dir.listing().empty());
  // A read-only folder (root ignores permissions, so only meaningful for other users).
  if (::geteuid() != 0) {
    fs::create_directory(dir / "ro");
    fs::permissions(dir / "ro", fs::perms::owner_read | fs::perms::owner_exec);
    EXPECT_THROW(retarget::save_photo(dir / "ro" / "x.jpg", p), Error);
    fs::permissions(dir / "ro", fs::perms::owner_all);
    EXPECT_TRUE(fs::is_empty(dir / "ro"));
  }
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

TEST(IoResultPhoto, CarriesTheSourcesIccAndExifAndTakesTheResultsSize) {
  TempDir dir;
  // The sample with its real ICC profile, as a camera's upright photo: its EXIF says the camera's size.
  Photo source = retarget::load_photo(fs::path(RETARGET_SAMPLES_DIR) / "chelsea_cat.png");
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
