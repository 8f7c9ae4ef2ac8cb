// Photo I/O dispatch: reading files into memory, sniffing the format from magic bytes, applying the
// EXIF orientation, picking the output codec from the extension, plus the metadata-free PNG dump
// writer and the single-channel map reader. The codecs themselves live in io_<format>.cpp.
#include "retarget/io.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <climits>
#include <cstdio>
#include <cstring>
#include <limits>
#include <new>
#include <opencv2/core.hpp>
#include <optional>
#include <string_view>
#include <type_traits>

#include "cv_bridge.hpp"
#include "io_codecs.hpp"
#include "retarget/atomic_file.hpp"
#include "retarget/exif.hpp"

namespace retarget {
namespace detail {

void fail(ErrorKind kind, const std::string& name, const std::string& problem) {
  // Library messages may span lines (libtiff's do); ours are one line, so fold them.
  std::string message = name + ": " + problem;
  for (char& c : message)
    if (c == '\n' || c == '\r' || c == '\t') c = ' ';
  throw Error(kind, message);
}

namespace {

std::string megapixels(double mp) {
  char buf[64];
  // One decimal reads well for photos ("24.2 MP"); tiny test limits still need their digits.
  std::snprintf(buf, sizeof buf, mp >= 10.0 ? "%.1f" : "%.3g", mp);
  return buf;
}

// The limit reads as the number a person set: "200 MP", or "0.5 MP" for a test's tiny limit.
std::string limit_megapixels(std::uint64_t max_pixels) {
  if (max_pixels % 1000000 == 0) return std::to_string(max_pixels / 1000000);
  return megapixels(static_cast<double>(max_pixels) / 1e6);
}

std::string errno_text(int e) {
  char buf[256];
  return ::strerror_r(e, buf, sizeof buf);  // GNU variant
}

}  // namespace

void check_pixel_limit(const std::string& name, std::uint64_t width, std::uint64_t height,
                       const LoadOptions& options) {
  if (width == 0 || height == 0)
    fail(ErrorKind::bad_input, name,
         "declares an empty image (" + std::to_string(width) + "x" + std::to_string(height) + ")");
  const bool overflows = width > UINT64_MAX / height;
  if (overflows || width * height > options.max_pixels) {
    const double mp = static_cast<double>(width) * static_cast<double>(height) / 1e6;
    throw Error(ErrorKind::bad_input, name + " is " + std::to_string(width) + "x" + std::to_string(height) +
                                          " (" + megapixels(mp) + " MP), above the limit of " +
                                          limit_megapixels(options.max_pixels) + " MP");
  }
  // Our Image addresses rows with int sizes and at most 8 bytes per pixel (RGBA, 16-bit).
  if (width > INT_MAX || height > INT_MAX || width * height > SIZE_MAX / 8)
    fail(ErrorKind::bad_input, name,
         std::to_string(width) + "x" + std::to_string(height) + " is too large to hold in memory");
}

namespace {

template <class T>
constexpr double full_scale() {
  if constexpr (std::is_same_v<T, float>)
    return 1.0;
  else
    return static_cast<double>(std::numeric_limits<T>::max());
}

template <class T>
void convert_channels(const Image& src, Image& dst) {
  const int sc = src.channels(), dc = dst.channels();
  const T opaque = static_cast<T>(full_scale<T>());
  for (int y = 0; y < src.height(); ++y) {
    const T* s = src.row<T>(y);
    T* d = dst.row<T>(y);
    for (int x = 0; x < src.width(); ++x, s += sc, d += dc) {
      T r, g, b, a;
      if (sc >= 3) {
        r = s[0], g = s[1], b = s[2];
      } else {
        r = g = b = s[0];
      }
      a = (sc == 2 || sc == 4) ? s[sc - 1] : opaque;
      if (dc >= 3) {
        d[0] = r, d[1] = g, d[2] = b;
      } else if (sc >= 3) {
        d[0] =
            static_cast<T>((static_cast<double>(r) + g + b) / 3.0 + (std::is_same_v<T, float> ? 0.0 : 0.5));
      } else {
        d[0] = r;
      }
      if (dc == 2 || dc == 4) d[dc - 1] = a;
    }
  }
}

}  // namespace

Image with_channels(const Image& src, int channels) {
  if (src.channels() == channels) return src;
  Image dst(src.width(), src.height(), channels, src.type());
  switch (src.type()) {
    case SampleType::u8: convert_channels<std::uint8_t>(src, dst); break;
    case SampleType::u16: convert_channels<std::uint16_t>(src, dst); break;
    case SampleType::f32: convert_channels<float>(src, dst); break;
  }
  return dst;
}

Image to_depth(const Image& src, SampleType type) {
  return src.type() == type ? src : convert(src, type);
}

bool icc_is_cmyk(const Bytes& icc) {
  return icc.size() >= 20 && std::memcmp(icc.data() + 16, "CMYK", 4) == 0;
}

}  // namespace detail

namespace {

using detail::Bytes;
using detail::fail;

// Closes a POSIX descriptor on every path.
struct Fd {
  int fd = -1;
  ~Fd() {
    if (fd >= 0) ::close(fd);
  }
};

// Opens a file for reading with the messages a person needs ("no such file", "is a directory").
void open_input(const std::filesystem::path& path, const std::string& name, Fd& fd, struct stat& st) {
  fd.fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd.fd < 0) {
    const int e = errno;
    if (e == ENOENT || e == ENOTDIR) fail(ErrorKind::bad_input, name, "no such file");
    fail(ErrorKind::bad_input, name, "cannot open (" + detail::errno_text(e) + ")");
  }
  if (::fstat(fd.fd, &st) != 0)
    fail(ErrorKind::bad_input, name, "cannot open (" + detail::errno_text(errno) + ")");
  if (S_ISDIR(st.st_mode)) fail(ErrorKind::bad_input, name, "is a directory, not an image file");
}

// Reads up to `limit` bytes (the whole file by default).
Bytes read_input(const std::filesystem::path& path, const std::string& name, std::size_t limit = SIZE_MAX) {
  Fd fd;
  struct stat st;
  open_input(path, name, fd, st);
  Bytes data;
  if (S_ISREG(st.st_mode) && st.st_size > 0)
    data.reserve(std::min<std::size_t>(static_cast<std::size_t>(st.st_size), limit));
  unsigned char chunk[1 << 16];
  while (data.size() < limit) {
    const std::size_t want = std::min<std::size_t>(sizeof chunk, limit - data.size());
    const ssize_t n = ::read(fd.fd, chunk, want);
    if (n < 0) {
      if (errno == EINTR) continue;
      fail(ErrorKind::bad_input, name, "read error (" + detail::errno_text(errno) + ")");
    }
    if (n == 0) break;
    data.insert(data.end(), chunk, chunk + n);
  }
  if (data.empty()) fail(ErrorKind::bad_input, name, "empty file (0 bytes)");
  return data;
}

std::optional<FileFormat> sniff(const std::uint8_t* b, std::size_t n) {
  const auto starts = [&](const char* magic, std::size_t len, std::size_t at = 0) {
    return n >= at + len && std::memcmp(b + at, magic, len) == 0;
  };
  if (starts("\xFF\xD8\xFF", 3)) return FileFormat::jpeg;
  if (starts("\x89PNG\r\n\x1A\n", 8)) return FileFormat::png;
  // Classic TIFF (42) and BigTIFF (43), either byte order.
  if (starts("II*\0", 4) || starts("MM\0*", 4) || starts("II+\0", 4) || starts("MM\0+", 4))
    return FileFormat::tiff;
  if (starts("RIFF", 4) && starts("WEBP", 4, 8)) return FileFormat::webp;
  return std::nullopt;
}

constexpr const char* kNotAnImage = "not a JPEG, PNG, TIFF or WebP image";

// Rotates/flips stored pixels to how a viewer shows them, for EXIF orientation 2..8:
// 2 mirror, 3 rotate 180, 4 flip, 5 transpose, 6 rotate 90 clockwise, 7 transverse,
// 8 rotate 90 counter-clockwise.
Image apply_orientation(const Image& src, int orientation) {
  const bool swaps = orientation >= 5;
  Image out(swaps ? src.height() : src.width(), swaps ? src.width() : src.height(), src.channels(),
            src.type());
  const cv::Mat s = detail::as_mat(src);
  cv::Mat d = detail::as_mat(out);
  switch (orientation) {
    case 2: cv::flip(s, d, 1); break;
    case 3: cv::flip(s, d, -1); break;
    case 4: cv::flip(s, d, 0); break;
    case 5: cv::transpose(s, d); break;
    case 6: cv::rotate(s, d, cv::ROTATE_90_CLOCKWISE); break;
    case 7:
      cv::transpose(s, d);
      cv::flip(d, d, -1);
      break;
    case 8: cv::rotate(s, d, cv::ROTATE_90_COUNTERCLOCKWISE); break;
    default: return src;
  }
  // The Mat aliases `out`; OpenCV must have written into it rather than reallocating.
  CV_Assert(d.data == reinterpret_cast<const uchar*>(out.data()));
  return out;
}

}  // namespace

std::string to_string(FileFormat format) {
  switch (format) {
    case FileFormat::jpeg: return "JPEG";
    case FileFormat::png: return "PNG";
    case FileFormat::tiff: return "TIFF";
    case FileFormat::webp: return "WebP";
  }
  return "unknown";
}

FileFormat detect_format(const std::filesystem::path& path) {
  const std::string name = path.string();
  const Bytes head = read_input(path, name, 16);
  const auto format = sniff(head.data(), head.size());
  if (!format) fail(ErrorKind::bad_input, name, kNotAnImage);
  return *format;
}

FileFormat format_from_extension(const std::filesystem::path& path) {
  std::string ext = path.extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  if (ext == ".jpg" || ext == ".jpeg") return FileFormat::jpeg;
  if (ext == ".png") return FileFormat::png;
  if (ext == ".tif" || ext == ".tiff") return FileFormat::tiff;
  if (ext == ".webp") return FileFormat::webp;
  const std::string shown = ext.empty() ? "no extension" : "extension \"" + path.extension().string() + "\"";
  throw Error(ErrorKind::usage, path.string() + ": cannot tell the output format from " + shown +
                                    " (use .jpg, .png, .tif or .webp)");
}

Photo decode_photo(std::vector<std::uint8_t> file, const std::string& name, const LoadOptions& options) {
  detail::Decoded decoded;
  try {
    const auto sniffed = sniff(file.data(), file.size());
    if (!sniffed) fail(ErrorKind::bad_input, name, kNotAnImage);
    const FileFormat format = *sniffed;
    switch (format) {
      case FileFormat::jpeg: decoded = detail::decode_jpeg(name, file, options); break;
      case FileFormat::png: decoded = detail::decode_png(name, file, options); break;
      case FileFormat::tiff: decoded = detail::decode_tiff(name, file, options); break;
      case FileFormat::webp: decoded = detail::decode_webp(name, file, options); break;
    }
    // The encoded bytes are released before the orientation needs a second pixel buffer.
    Bytes().swap(file);
    decoded.photo.format = format;
    if (options.apply_orientation && decoded.orientation >= 2 && decoded.orientation <= 8) {
      Image& px = decoded.photo.pixels;
      px = apply_orientation(px, decoded.orientation);
      // The pixels are upright now, so the block must say 1 (and the new width and height).
      if (!decoded.photo.exif.empty())
        decoded.photo.exif = exif_for_output(decoded.photo.exif, px.width(), px.height());
    }
  } catch (const std::bad_alloc&) {
    fail(ErrorKind::bad_input, name, "not enough memory to decode it");
  }
  return std::move(decoded.photo);
}

Photo load_photo(const std::filesystem::path& path, const LoadOptions& options) {
  const std::string name = path.string();
  Bytes file;
  try {
    file = read_input(path, name);
  } catch (const std::bad_alloc&) {
    fail(ErrorKind::bad_input, name, "not enough memory to decode it");
  }
  return decode_photo(std::move(file), name, options);
}

void save_photo(const std::filesystem::path& path, const Photo& photo, const SaveOptions& options) {
  const std::string name = path.string();
  const FileFormat format = format_from_extension(path);
  if (options.jpeg_quality < 1 || options.jpeg_quality > 100)
    throw Error(ErrorKind::usage,
                "quality " + std::to_string(options.jpeg_quality) + " is out of range 1..100");
  const Image& pixels = photo.pixels;
  if (pixels.empty()) throw Error(ErrorKind::usage, name + ": nothing to save (the image is empty)");
  std::error_code ec;
  // Fail before spending time on encoding; write_file_atomically closes the race later.
  if (!options.overwrite && std::filesystem::exists(std::filesystem::symlink_status(path, ec)))
    throw Error(ErrorKind::io, name + " exists (use --overwrite to replace it)");

  Bytes bytes;
  try {
    // Float pixels (a stage's working copy) are stored at the deepest depth the format holds.
    const bool eight_bit_format = format == FileFormat::jpeg || format == FileFormat::webp;
    Image converted;
    const Image* img = &pixels;
    if (pixels.type() == SampleType::f32) {
      converted = detail::to_depth(pixels, eight_bit_format ? SampleType::u8 : SampleType::u16);
      img = &converted;
    }
    const Bytes exif = exif_for_output(photo.exif, img->width(), img->height());
    switch (format) {
      case FileFormat::jpeg:
        bytes = detail::encode_jpeg(name, *img, photo.icc, exif, options.jpeg_quality);
        break;
      case FileFormat::png: bytes = detail::encode_png(name, *img, photo.icc, exif); break;
      case FileFormat::tiff: bytes = detail::encode_tiff(name, *img, photo.icc, exif); break;
      case FileFormat::webp:
        bytes = detail::encode_webp(name, *img, photo.icc, exif, options.jpeg_quality);
        break;
    }
  } catch (const std::bad_alloc&) {
    fail(ErrorKind::io, name, "not enough memory to encode it");
  }
  write_file_atomically(path, std::string_view(reinterpret_cast<const char*>(bytes.data()), bytes.size()),
                        options.overwrite);
}

Photo result_photo(const Photo& source, Image pixels) {
  Photo out;
  out.pixels = std::move(pixels);
  out.icc = source.icc;
  out.exif = source.exif;
  out.format = source.format;
  return out;
}

void save_png(const std::filesystem::path& path, const Image& image) {
  const std::string name = path.string();
  if (image.empty()) throw Error(ErrorKind::usage, name + ": nothing to save (the image is empty)");
  Bytes bytes;
  try {
    const Image converted = image.type() == SampleType::f32 ? convert(image, SampleType::u8) : Image();
    bytes = detail::encode_png(name, converted.empty() ? image : converted, {}, {});
  } catch (const std::bad_alloc&) {
    fail(ErrorKind::io, name, "not enough memory to encode it");
  }
  write_file_atomically(path, std::string_view(reinterpret_cast<const char*>(bytes.data()), bytes.size()),
                        true);
}

namespace {

// A photo as a 1-channel 8-bit map: colour averaged, alpha ignored.
Image as_map(Photo photo) {
  Image& src = photo.pixels;
  if (src.channels() == 1 && src.type() == SampleType::u8) return std::move(src);
  Image out(src.width(), src.height(), 1, SampleType::u8);
  const int ch = src.channels();
  const unsigned colours = ch >= 3 ? 3 : 1;  // alpha (channel 2 or 4) is ignored
  for (int y = 0; y < src.height(); ++y) {
    std::uint8_t* d = out.row<std::uint8_t>(y);
    if (src.type() == SampleType::u8) {
      const std::uint8_t* s = src.row<std::uint8_t>(y);
      for (int x = 0; x < src.width(); ++x, s += ch) {
        unsigned sum = 0;
        for (unsigned c = 0; c < colours; ++c) sum += s[c];
        d[x] = static_cast<std::uint8_t>((sum + colours / 2) / colours);
      }
    } else {
      const std::uint16_t* s = src.row<std::uint16_t>(y);
      for (int x = 0; x < src.width(); ++x, s += ch) {
        unsigned sum = 0;
        for (unsigned c = 0; c < colours; ++c) sum += s[c];
        const unsigned mean = (sum + colours / 2) / colours;
        d[x] = static_cast<std::uint8_t>((mean + 128) / 257);
      }
    }
  }
  return out;
}

}  // namespace

Image decode_map(std::vector<std::uint8_t> file, const std::string& name, const LoadOptions& options) {
  LoadOptions raw = options;
  raw.apply_orientation = false;  // maps are in stored pixel coordinates
  return as_map(decode_photo(std::move(file), name, raw));
}

Image load_map(const std::filesystem::path& path, const LoadOptions& options) {
  LoadOptions raw = options;
  raw.apply_orientation = false;  // maps are in stored pixel coordinates
  return as_map(load_photo(path, raw));
}

}  // namespace retarget
