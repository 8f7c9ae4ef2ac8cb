// Private to core: what the per-format codecs (io_jpeg.cpp, io_png.cpp, io_tiff.cpp, io_webp.cpp)
// share with the dispatcher in io.cpp and the EXIF helpers in exif.cpp.
//
// Every codec works on a whole file held in memory: a decoder that runs out of bytes knows the
// file is truncated, and an encoder produces bytes that io.cpp writes atomically. Decoders check
// the declared size against LoadOptions::max_pixels before they allocate any pixel buffer.
#pragma once

#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <span>
#include <string>
#include <vector>

#include "retarget/error.hpp"
#include "retarget/image.hpp"
#include "retarget/io.hpp"

namespace retarget::detail {

using Bytes = std::vector<std::uint8_t>;

// What a decoder hands back: pixels and metadata as stored, orientation not yet applied.
struct Decoded {
  Photo photo;
  int orientation = 1;  // 1..8: from the EXIF block (JPEG, PNG, WebP) or the TIFF Orientation tag
};

Decoded decode_jpeg(const std::string& name, const Bytes& file, const LoadOptions& options);
Decoded decode_png(const std::string& name, const Bytes& file, const LoadOptions& options);
Decoded decode_tiff(const std::string& name, const Bytes& file, const LoadOptions& options);
Decoded decode_webp(const std::string& name, const Bytes& file, const LoadOptions& options);

// Encoders take u8 or u16 pixels with 1..4 channels and convert what their format cannot hold.
// `exif` is ready for output ("Exif\0\0" prefix, orientation 1) or empty. Failures throw
// Error(io) naming `name`.
Bytes encode_jpeg(const std::string& name, const Image& image, const Bytes& icc, const Bytes& exif,
                  int quality);
Bytes encode_png(const std::string& name, const Image& image, const Bytes& icc, const Bytes& exif);
Bytes encode_tiff(const std::string& name, const Image& image, const Bytes& icc, const Bytes& exif);
Bytes encode_webp(const std::string& name, const Image& image, const Bytes& icc, const Bytes& exif,
                  int quality);

// Throws Error(kind, "<name>: <problem>"), the one shape of every I/O message.
[[noreturn]] void fail(ErrorKind kind, const std::string& name, const std::string& problem);

// Refuses a declared size above options.max_pixels (or one our Image cannot address) with
// "<name> is WxH (N MP), above the limit of M MP". Call it before allocating pixels.
void check_pixel_limit(const std::string& name, std::uint64_t width, std::uint64_t height,
                       const LoadOptions& options);

// Pixel conversions the encoders need (the result is a new image; the input is not touched).
Image with_channels(const Image& src, int channels);  // grey<->RGB, add (opaque) or drop alpha
Image to_depth(const Image& src, SampleType type);    // u8/u16/f32 -> u8 or u16

// True when an ICC profile describes CMYK data, which no longer fits pixels converted to RGB.
bool icc_is_cmyk(const Bytes& icc);

// --- EXIF blob forms --------------------------------------------------------------------------
// Photo::exif holds "Exif\0\0" + TIFF header + IFDs, as in a JPEG APP1 segment. PNG's eXIf chunk
// and WebP's EXIF chunk hold the bare TIFF part.
inline constexpr std::uint8_t kExifPrefix[6] = {'E', 'x', 'i', 'f', 0, 0};

inline bool has_exif_prefix(std::span<const std::uint8_t> b) {
  return b.size() >= 6 && std::memcmp(b.data(), kExifPrefix, 6) == 0;
}
// Bare TIFF bytes (or an already prefixed block) -> the normalized, prefixed form.
inline Bytes exif_with_prefix(std::span<const std::uint8_t> b) {
  if (b.empty() || has_exif_prefix(b)) return Bytes(b.begin(), b.end());
  Bytes out(kExifPrefix, kExifPrefix + 6);
  out.insert(out.end(), b.begin(), b.end());
  return out;
}
// The normalized form -> bare TIFF bytes (a view into `b`).
inline std::span<const std::uint8_t> exif_without_prefix(const Bytes& b) {
  return has_exif_prefix(b) ? std::span<const std::uint8_t>(b).subspan(6) : std::span<const std::uint8_t>(b);
}

// The same block without its IFD1 thumbnail, for JPEG's 64 KiB APP1 limit; empty if unparsable.
Bytes exif_without_thumbnail(const Bytes& exif);

// A format-neutral EXIF tag value, used to carry tags between libexif and libtiff.
enum class ExifDir { ifd0, exif };
enum class ExifKind { ascii, undefined, short_, long_, rational, srational };
struct ExifValue {
  ExifDir dir = ExifDir::ifd0;
  std::uint16_t tag = 0;
  ExifKind kind = ExifKind::ascii;
  std::string text;             // ascii; undefined: the raw bytes
  std::vector<double> numbers;  // the other kinds: one value per component
};
// The IFD0 and EXIF-IFD entries of a block whose type is one of ExifKind; empty if unparsable.
std::vector<ExifValue> exif_read_tags(const Bytes& exif);
// A new little-endian block (prefixed) holding these tags; empty if there are none.
Bytes exif_build(const std::vector<ExifValue>& tags);

// --- A growable malloc'd buffer for C callbacks ------------------------------------------------
// Codec callbacks run inside C libraries, where a C++ exception must never pass, so they append
// here and report failure with a bool instead of throwing std::bad_alloc.
struct CBuffer {
  unsigned char* data = nullptr;
  std::size_t size = 0;
  std::size_t capacity = 0;
  std::size_t pos = 0;  // write position for seekable users (libtiff); append() ignores it

  CBuffer() = default;
  CBuffer(const CBuffer&) = delete;
  CBuffer& operator=(const CBuffer&) = delete;
  ~CBuffer() { std::free(data); }

  bool reserve(std::size_t n) noexcept {
    if (n <= capacity) return true;
    std::size_t cap = capacity ? capacity : 65536;
    while (cap < n) {
      if (cap > SIZE_MAX / 2) return false;
      cap *= 2;
    }
    auto* p = static_cast<unsigned char*>(std::realloc(data, cap));
    if (!p) return false;
    data = p;
    capacity = cap;
    return true;
  }
  // Writes at `at`, zero-filling any gap, and grows `size` as needed.
  bool write_at(std::size_t at, const void* src, std::size_t n) noexcept {
    if (at > SIZE_MAX - n || !reserve(at + n)) return false;
    if (at > size) std::memset(data + size, 0, at - size);
    if (n) std::memcpy(data + at, src, n);
    if (at + n > size) size = at + n;
    return true;
  }
  bool append(const void* src, std::size_t n) noexcept { return write_at(size, src, n); }
  Bytes to_bytes() const { return Bytes(data, data + size); }
};

}  // namespace retarget::detail
