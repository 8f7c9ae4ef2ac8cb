// TIFF through libtiff (4.5): reads the first image of a file, stripped or tiled, contiguous or
// separate planes, 1/2/4/8/16-bit grey (min-is-black or min-is-white), palette, RGB, with an alpha
// extra sample; JPEG-compressed YCbCr is decoded as RGB; CMYK, old-style JPEG, CIE Lab and other
// photometrics go through libtiff's 8-bit RGBA reader. Writes deflate-compressed 8/16-bit grey,
// grey+alpha, RGB and RGBA with the ICC profile and the EXIF tags below.
//
// libtiff is driven entirely through TIFFClientOpenExt on memory buffers, with per-handle error
// and warning handlers (TIFFOpenOptions): nothing reaches stderr and no global handler is set.
// libtiff reports errors by return value, so no longjmp is involved here.
//
// EXIF in TIFF: TIFF has no EXIF block; its IFD0 holds some tags natively and the rest live in
// an EXIF IFD. These tags survive a trip through TIFF (saving to TIFF, and loading from it):
//   IFD0:     ImageDescription, Make, Model, Orientation, XResolution, YResolution,
//             ResolutionUnit, Software, DateTime, Artist, Copyright
//   EXIF IFD: ExposureTime, FNumber, ExposureProgram, ISOSpeedRatings, ExifVersion,
//             DateTimeOriginal, DateTimeDigitized, OffsetTime, OffsetTimeOriginal,
//             OffsetTimeDigitized, ShutterSpeedValue, ApertureValue, BrightnessValue,
//             ExposureBiasValue, MaxApertureValue, SubjectDistance, MeteringMode, LightSource,
//             Flash, FocalLength, UserComment, SubSecTime, SubSecTimeOriginal,
//             SubSecTimeDigitized, FlashpixVersion, ColorSpace, PixelXDimension, PixelYDimension,
//             ExposureMode, WhiteBalance, DigitalZoomRatio, FocalLengthIn35mmFilm,
//             SceneCaptureType, Contrast, Saturation, Sharpness, CameraOwnerName,
//             BodySerialNumber, LensMake, LensModel, LensSerialNumber
// Everything else in an EXIF block (GPS, maker notes, the thumbnail, interoperability and unknown
// tags) is lost when a photo is saved as TIFF. PixelX/YDimension are kept although the Exif
// standard reserves them for compressed data, so that JPEG -> TIFF -> JPEG still has them.
#include <tiffio.h>

#include <algorithm>
#include <cstdarg>
#include <cstdio>
#include <limits>

#include "io_codecs.hpp"

namespace retarget::detail {
namespace {

constexpr std::uint16_t kIfd0Tags[] = {270, 271, 272, 282, 283, 296, 305, 306, 315, 33432};
constexpr std::uint16_t kExifIfdTags[] = {
    33434, 33437, 34850, 34855, 36864, 36867, 36868, 36880, 36881, 36882, 37377, 37378, 37379, 37380,
    37381, 37382, 37383, 37384, 37385, 37386, 37510, 37520, 37521, 37522, 40960, 40961, 40962, 40963,
    41986, 41987, 41988, 41989, 41990, 41992, 41993, 41994, 42032, 42033, 42035, 42036, 42037};

bool listed(std::span<const std::uint16_t> list, std::uint16_t tag) {
  return std::find(list.begin(), list.end(), tag) != list.end();
}

// --- messages ---------------------------------------------------------------------------------

struct TiffMessages {
  char error[512];
  bool has_error;
};

int on_error(TIFF*, void* user, const char*, const char* fmt, va_list ap) {
  auto* m = static_cast<TiffMessages*>(user);
  if (!m->has_error) {  // the first error is the cause; later ones are consequences
    std::vsnprintf(m->error, sizeof m->error, fmt, ap);
    m->has_error = true;
  }
  return 1;  // handled: libtiff must not call a global handler
}

// Warnings (unknown tags, a guessed photometric, bogus but harmless counts) leave the file
// readable, so they are dropped rather than printed.
int on_warning(TIFF*, void*, const char*, const char*, va_list) {
  return 1;
}

std::string problem(const char* what, const TiffMessages& m) {
  return m.has_error ? std::string(what) + " (" + m.error + ")" : std::string(what);
}

// --- memory streams ---------------------------------------------------------------------------

struct ReadStream {
  const std::uint8_t* data;
  std::uint64_t size, pos;
};

tmsize_t rs_read(thandle_t h, void* buf, tmsize_t n) {
  auto* s = static_cast<ReadStream*>(h);
  if (n <= 0 || s->pos >= s->size) return 0;
  const std::uint64_t k = std::min<std::uint64_t>(static_cast<std::uint64_t>(n), s->size - s->pos);
  std::memcpy(buf, s->data + s->pos, k);
  s->pos += k;
  return static_cast<tmsize_t>(k);
}
tmsize_t rs_write(thandle_t, void*, tmsize_t) {
  return -1;
}

// Shared by both streams: the new position, or -1 for one before the start.
toff_t seek_to(std::uint64_t& pos, std::uint64_t size, toff_t off, int whence) {
  const auto delta = static_cast<std::int64_t>(off);
  std::int64_t base = 0;
  if (whence == SEEK_CUR) base = static_cast<std::int64_t>(pos);
  if (whence == SEEK_END) base = static_cast<std::int64_t>(size);
  const std::int64_t target = whence == SEEK_SET ? delta : base + delta;
  if (target < 0) return static_cast<toff_t>(-1);
  pos = static_cast<std::uint64_t>(target);
  return pos;
}
toff_t rs_seek(thandle_t h, toff_t off, int whence) {
  auto* s = static_cast<ReadStream*>(h);
  return seek_to(s->pos, s->size, off, whence);
}
int no_close(thandle_t) {
  return 0;
}
toff_t rs_size(thandle_t h) {
  return static_cast<ReadStream*>(h)->size;
}
// "Mapping" the file hands libtiff our buffer, so strips are decoded without another copy.
int rs_map(thandle_t h, void** base, toff_t* size) {
  auto* s = static_cast<ReadStream*>(h);
  *base = const_cast<std::uint8_t*>(s->data);
  *size = s->size;
  return 1;
}
void rs_unmap(thandle_t, void*, toff_t) {}

struct WriteStream {
  CBuffer buffer;
  std::uint64_t pos = 0;
};

tmsize_t ws_read(thandle_t h, void* buf, tmsize_t n) {
  // libtiff reads back what it wrote when it returns to directory 0 to fill in the EXIF pointer.
  auto* s = static_cast<WriteStream*>(h);
  if (n <= 0 || s->pos >= s->buffer.size) return 0;
  const std::uint64_t k = std::min<std::uint64_t>(static_cast<std::uint64_t>(n), s->buffer.size - s->pos);
  std::memcpy(buf, s->buffer.data + s->pos, k);
  s->pos += k;
  return static_cast<tmsize_t>(k);
}
tmsize_t ws_write(thandle_t h, void* buf, tmsize_t n) {
  auto* s = static_cast<WriteStream*>(h);
  if (n < 0 || !s->buffer.write_at(s->pos, buf, static_cast<std::size_t>(n))) return -1;
  s->pos += static_cast<std::uint64_t>(n);
  return n;
}
toff_t ws_seek(thandle_t h, toff_t off, int whence) {
  auto* s = static_cast<WriteStream*>(h);
  return seek_to(s->pos, s->buffer.size, off, whence);
}
toff_t ws_size(thandle_t h) {
  return static_cast<WriteStream*>(h)->buffer.size;
}
int ws_map(thandle_t, void**, toff_t*) {
  return 0;
}

struct TiffHandle {
  TIFF* tif = nullptr;
  TiffHandle() = default;
  TiffHandle(const TiffHandle&) = delete;
  TiffHandle& operator=(const TiffHandle&) = delete;
  ~TiffHandle() {
    if (tif) TIFFClose(tif);
  }
};

TIFF* open_tiff(const std::string& name, const char* mode, thandle_t stream, bool writing,
                TiffMessages& messages, std::uint64_t max_alloc) {
  TIFFOpenOptions* opts = TIFFOpenOptionsAlloc();
  if (!opts) return nullptr;
  TIFFOpenOptionsSetErrorHandlerExtR(opts, on_error, &messages);
  TIFFOpenOptionsSetWarningHandlerExtR(opts, on_warning, nullptr);
  // Caps any single allocation libtiff makes (strip arrays, codec buffers) so that a crafted
  // directory cannot make it allocate gigabytes before we see a pixel.
  TIFFOpenOptionsSetMaxSingleMemAlloc(
      opts, static_cast<tmsize_t>(std::min<std::uint64_t>(max_alloc, std::numeric_limits<tmsize_t>::max())));
  TIFF* tif = writing ? TIFFClientOpenExt(name.c_str(), mode, stream, ws_read, ws_write, ws_seek, no_close,
                                          ws_size, ws_map, rs_unmap, opts)
                      : TIFFClientOpenExt(name.c_str(), mode, stream, rs_read, rs_write, rs_seek, no_close,
                                          rs_size, rs_map, rs_unmap, opts);
  TIFFOpenOptionsFree(opts);
  return tif;
}

// --- EXIF tags <-> TIFF fields ----------------------------------------------------------------

// Reads one field of the current directory (IFD0 or the EXIF IFD) as an ExifValue.
bool read_field(TIFF* tif, ExifDir dir, std::uint16_t tag, ExifValue& t) {
  const TIFFField* f = TIFFFieldWithTag(tif, tag);
  if (!f) return false;
  t = ExifValue{};
  t.dir = dir;
  t.tag = tag;
  const bool passcount = TIFFFieldPassCount(f) != 0;
  switch (TIFFFieldDataType(f)) {
    case TIFF_ASCII: {
      char* s = nullptr;
      if (!TIFFGetField(tif, tag, &s) || !s) return false;
      t.kind = ExifKind::ascii;
      t.text = s;
      return true;
    }
    case TIFF_UNDEFINED: {
      void* bytes = nullptr;
      std::uint32_t n = 0;
      if (passcount) {
        if (TIFFFieldReadCount(f) == TIFF_VARIABLE2) {
          if (!TIFFGetField(tif, tag, &n, &bytes)) return false;
        } else {
          std::uint16_t n16 = 0;
          if (!TIFFGetField(tif, tag, &n16, &bytes)) return false;
          n = n16;
        }
      } else {
        if (TIFFFieldReadCount(f) <= 0 || !TIFFGetField(tif, tag, &bytes)) return false;
        n = static_cast<std::uint32_t>(TIFFFieldReadCount(f));
      }
      if (!bytes || n == 0) return false;
      t.kind = ExifKind::undefined;
      t.text.assign(static_cast<const char*>(bytes), n);
      return true;
    }
    case TIFF_SHORT: {
      t.kind = ExifKind::short_;
      if (passcount) {
        void* values = nullptr;
        std::uint32_t n = 0;
        if (TIFFFieldReadCount(f) == TIFF_VARIABLE2) {
          if (!TIFFGetField(tif, tag, &n, &values)) return false;
        } else {
          std::uint16_t n16 = 0;
          if (!TIFFGetField(tif, tag, &n16, &values)) return false;
          n = n16;
        }
        if (!values || n == 0) return false;
        for (std::uint32_t i = 0; i < n; ++i)
          t.numbers.push_back(static_cast<const std::uint16_t*>(values)[i]);
        return true;
      }
      std::uint16_t v = 0;
      if (TIFFFieldSetGetSize(f) != 2 || !TIFFGetField(tif, tag, &v)) return false;
      t.numbers.push_back(v);
      return true;
    }
    case TIFF_LONG: {
      std::uint32_t v = 0;
      if (passcount || TIFFFieldSetGetSize(f) != 4 || !TIFFGetField(tif, tag, &v)) return false;
      t.kind = ExifKind::long_;
      t.numbers.push_back(v);
      return true;
    }
    case TIFF_RATIONAL:
    case TIFF_SRATIONAL: {
      if (passcount || TIFFFieldReadCount(f) != 1) return false;
      t.kind = TIFFFieldDataType(f) == TIFF_RATIONAL ? ExifKind::rational : ExifKind::srational;
      // Resolution is a directory member stored as float whatever its field description says;
      // custom (EXIF) rationals are stored as float or double as their description says.
      const bool is_float =
          tag == TIFFTAG_XRESOLUTION || tag == TIFFTAG_YRESOLUTION || TIFFFieldSetGetSize(f) == 4;
      if (is_float) {
        float v = 0;
        if (!TIFFGetField(tif, tag, &v)) return false;
        t.numbers.push_back(v);
      } else {
        double v = 0;
        if (TIFFFieldSetGetSize(f) != 8 || !TIFFGetField(tif, tag, &v)) return false;
        t.numbers.push_back(v);
      }
      return true;
    }
    default: return false;
  }
}

// Writes one ExifValue as a field of the current directory, converting to the field's own type.
void write_field(TIFF* tif, const ExifValue& t) {
  const TIFFField* f = TIFFFieldWithTag(tif, t.tag);
  if (!f) return;
  const bool passcount = TIFFFieldPassCount(f) != 0;
  const TIFFDataType type = TIFFFieldDataType(f);
  if ((type == TIFF_ASCII) != (t.kind == ExifKind::ascii)) return;
  if ((type == TIFF_UNDEFINED) != (t.kind == ExifKind::undefined)) return;
  if (type == TIFF_ASCII) {
    TIFFSetField(tif, t.tag, t.text.c_str());
    return;
  }
  if (type == TIFF_UNDEFINED) {
    const auto n = std::min<std::size_t>(t.text.size(), 65535);
    if (passcount && TIFFFieldWriteCount(f) == TIFF_VARIABLE2)
      TIFFSetField(tif, t.tag, static_cast<std::uint32_t>(n), t.text.data());
    else if (passcount)
      TIFFSetField(tif, t.tag, static_cast<int>(n), t.text.data());  // libtiff reads an int count
    else if (TIFFFieldWriteCount(f) > 0 && t.text.size() == static_cast<std::size_t>(TIFFFieldWriteCount(f)))
      TIFFSetField(tif, t.tag, t.text.data());
    return;
  }
  if (t.numbers.empty()) return;
  const double v = t.numbers[0];
  switch (type) {
    case TIFF_SHORT:
      if (passcount) {
        std::vector<std::uint16_t> values;
        for (double x : t.numbers) values.push_back(static_cast<std::uint16_t>(std::clamp(x, 0.0, 65535.0)));
        TIFFSetField(tif, t.tag, static_cast<int>(std::min<std::size_t>(values.size(), 65535)),
                     values.data());
      } else {
        TIFFSetField(tif, t.tag, static_cast<int>(std::clamp(v, 0.0, 65535.0)));
      }
      break;
    case TIFF_LONG:
      if (!passcount) TIFFSetField(tif, t.tag, static_cast<std::uint32_t>(std::clamp(v, 0.0, 4294967295.0)));
      break;
    case TIFF_RATIONAL:
    case TIFF_SRATIONAL:
      if (!passcount && TIFFFieldWriteCount(f) == 1) TIFFSetField(tif, t.tag, v);
      break;
    default: break;
  }
}

// --- reading pixels ---------------------------------------------------------------------------

inline unsigned unpack_bits(const std::uint8_t* row, std::uint32_t x, int bps) {
  const std::uint32_t bit = x * static_cast<std::uint32_t>(bps);
  return (row[bit >> 3] >> (8 - bps - (bit & 7))) & ((1u << bps) - 1);
}

// Copies one decoded strip or tile into an interleaved buffer of `spp` samples per pixel.
// plane < 0: contiguous samples; otherwise the block holds only sample `plane`.
void scatter(const std::uint8_t* block, std::size_t row_bytes, std::uint32_t rows, std::uint32_t cols,
             std::uint32_t x0, std::uint32_t y0, int plane, int bps, int spp, std::uint8_t* dst,
             std::size_t dst_stride) {
  const std::size_t bytes = bps == 16 ? 2 : 1;
  for (std::uint32_t r = 0; r < rows; ++r) {
    const std::uint8_t* s = block + r * row_bytes;
    std::uint8_t* d = dst + (y0 + r) * dst_stride + static_cast<std::size_t>(x0) * spp * bytes;
    if (bps < 8) {  // only single-sample layouts have sub-byte depths (checked by the caller)
      for (std::uint32_t x = 0; x < cols; ++x) d[x] = static_cast<std::uint8_t>(unpack_bits(s, x, bps));
    } else if (plane < 0) {
      std::memcpy(d, s, static_cast<std::size_t>(cols) * spp * bytes);
    } else if (bytes == 1) {
      for (std::uint32_t x = 0; x < cols; ++x) d[static_cast<std::size_t>(x) * spp + plane] = s[x];
    } else {
      auto* d16 = reinterpret_cast<std::uint16_t*>(d);
      const auto* s16 = reinterpret_cast<const std::uint16_t*>(s);
      for (std::uint32_t x = 0; x < cols; ++x) d16[static_cast<std::size_t>(x) * spp + plane] = s16[x];
    }
  }
}

struct Layout {
  std::uint32_t width, height;
  int spp, bps;
  bool separate, tiled;
};

// Decodes every strip or tile into `dst` (interleaved, `spp` samples of 8 or 16 bits per pixel).
void read_blocks(TIFF* tif, const std::string& name, const Layout& L, std::uint8_t* dst,
                 std::size_t dst_stride, const TiffMessages& messages) {
  std::uint32_t bw = L.width, bh = L.height;
  if (L.tiled) {
    TIFFGetField(tif, TIFFTAG_TILEWIDTH, &bw);
    TIFFGetField(tif, TIFFTAG_TILELENGTH, &bh);
  } else {
    std::uint32_t rps = 0;
    TIFFGetFieldDefaulted(tif, TIFFTAG_ROWSPERSTRIP, &rps);
    bh = rps == 0 ? L.height : std::min(rps, L.height);
  }
  if (bw == 0 || bh == 0) fail(ErrorKind::bad_input, name, "corrupt TIFF (zero tile or strip size)");
  // A tile may overhang the image, but not by more than any real writer uses.
  const std::uint64_t image_px = static_cast<std::uint64_t>(L.width) * L.height;
  if (static_cast<std::uint64_t>(bw) * bh > std::max<std::uint64_t>(4 * image_px, 1u << 24))
    fail(ErrorKind::bad_input, name,
         "corrupt TIFF (implausible tile size " + std::to_string(bw) + "x" + std::to_string(bh) + ")");
  const int block_spp = L.separate ? 1 : L.spp;
  const std::size_t row_bytes = (static_cast<std::size_t>(bw) * block_spp * L.bps + 7) / 8;
  const std::uint64_t lib_size = L.tiled ? TIFFTileSize64(tif) : TIFFStripSize64(tif);
  std::vector<std::uint8_t> block(std::max<std::uint64_t>(row_bytes * bh, lib_size));
  const int planes = L.separate ? L.spp : 1;
  for (int p = 0; p < planes; ++p) {
    for (std::uint32_t y = 0; y < L.height; y += bh) {
      for (std::uint32_t x = 0; x < L.width; x += bw) {
        const std::uint32_t rows = std::min(bh, L.height - y), cols = std::min(bw, L.width - x);
        const auto sample = static_cast<std::uint16_t>(p);
        tmsize_t n;
        std::size_t needed;
        if (L.tiled) {
          n = TIFFReadEncodedTile(tif, TIFFComputeTile(tif, x, y, 0, sample), block.data(),
                                  static_cast<tmsize_t>(block.size()));
          needed = row_bytes * (rows - 1) + (static_cast<std::size_t>(cols) * block_spp * L.bps + 7) / 8;
        } else {
          n = TIFFReadEncodedStrip(tif, TIFFComputeStrip(tif, y, sample), block.data(),
                                   static_cast<tmsize_t>(block.size()));
          needed = row_bytes * rows;
        }
        if (n < 0) fail(ErrorKind::bad_input, name, problem("corrupt or truncated TIFF", messages));
        if (static_cast<std::size_t>(n) < needed)
          fail(ErrorKind::bad_input, name,
               "truncated TIFF (a strip or tile holds fewer bytes than its rows need)");
        scatter(block.data(), row_bytes, rows, cols, x, y, L.separate ? p : -1, L.bps, L.spp, dst,
                dst_stride);
      }
    }
  }
}

// Final pixels from the raw samples: palette lookup, min-is-white inversion, low bit depths scaled
// to 8 bits, premultiplied alpha undone, extra samples beyond the alpha dropped.
struct Convert {
  bool palette = false, white_is_zero = false, associated = false, alpha = false;
  int base = 1;  // colour samples in the file: 1 (grey/index) or 3 (RGB)
  int bps = 8;
  const std::uint16_t* map[3] = {nullptr, nullptr, nullptr};
  bool map_is_8bit = false;
};

template <class T>
void finish_pixels(const std::vector<std::uint8_t>& raw, int spp, const Convert& c, Image& out) {
  const int oc = out.channels();
  const unsigned max_in =
      c.bps < 8 ? (1u << c.bps) - 1 : static_cast<unsigned>(std::numeric_limits<T>::max());
  const unsigned max_out = std::numeric_limits<T>::max();
  const T* src = reinterpret_cast<const T*>(raw.data());
  for (int y = 0; y < out.height(); ++y) {
    T* d = out.row<T>(y);
    for (int x = 0; x < out.width(); ++x, src += spp, d += oc) {
      unsigned colour[3] = {0, 0, 0};
      int nc = c.base;
      if (c.palette) {
        const unsigned i = src[0];
        for (int k = 0; k < 3; ++k) {
          const unsigned v = c.map[k][i];
          colour[k] = c.map_is_8bit ? v : (v + 128) / 257;
        }
        nc = 3;
      } else {
        for (int k = 0; k < c.base; ++k) {
          unsigned v = src[k];
          if (c.white_is_zero) v = max_in - v;
          if (c.bps < 8) v = (v * 255 + max_in / 2) / max_in;
          colour[k] = v;
        }
      }
      unsigned a = max_out;
      if (c.alpha) {
        a = src[c.base];
        if (c.bps < 8) a = (a * 255 + max_in / 2) / max_in;
        if (c.associated)
          for (int k = 0; k < nc; ++k)
            colour[k] = a ? std::min(max_out, (colour[k] * max_out + a / 2) / a) : 0;
      }
      for (int k = 0; k < nc; ++k) d[k] = static_cast<T>(colour[k]);
      if (c.alpha) d[nc] = static_cast<T>(a);
    }
  }
}

// libtiff's RGBA reader: 8-bit, any photometric it knows. Pixels arrive premultiplied.
Image read_rgba(TIFF* tif, const std::string& name, std::uint32_t w, std::uint32_t h, int orientation,
                bool alpha, const TiffMessages& messages) {
  char why[1024] = {0};
  if (!TIFFRGBAImageOK(tif, why))
    fail(ErrorKind::bad_input, name, std::string("unsupported TIFF (") + why + ")");
  std::vector<std::uint32_t> raster(static_cast<std::size_t>(w) * h);
  // Asking for the file's own orientation gets the pixels as stored; load_photo applies the
  // orientation for every format alike.
  if (!TIFFReadRGBAImageOriented(tif, w, h, raster.data(), orientation, 1))
    fail(ErrorKind::bad_input, name, problem("corrupt or truncated TIFF", messages));
  Image out(static_cast<int>(w), static_cast<int>(h), alpha ? 4 : 3, SampleType::u8);
  for (std::uint32_t y = 0; y < h; ++y) {
    const std::uint32_t* s = raster.data() + static_cast<std::size_t>(y) * w;
    std::uint8_t* d = out.row<std::uint8_t>(static_cast<int>(y));
    for (std::uint32_t x = 0; x < w; ++x) {
      const std::uint32_t p = s[x];
      unsigned r = TIFFGetR(p), g = TIFFGetG(p), b = TIFFGetB(p);
      if (alpha) {
        const unsigned a = TIFFGetA(p);
        if (a > 0 && a < 255) {
          r = std::min(255u, (r * 255 + a / 2) / a);
          g = std::min(255u, (g * 255 + a / 2) / a);
          b = std::min(255u, (b * 255 + a / 2) / a);
        }
        *d++ = static_cast<std::uint8_t>(r), *d++ = static_cast<std::uint8_t>(g),
        *d++ = static_cast<std::uint8_t>(b);
        *d++ = static_cast<std::uint8_t>(a);
      } else {
        *d++ = static_cast<std::uint8_t>(r), *d++ = static_cast<std::uint8_t>(g),
        *d++ = static_cast<std::uint8_t>(b);
      }
    }
  }
  return out;
}

// libtiff tolerates a directory whose tag data runs past the end of the file: it drops those
// tags with a warning and reads on. For us that is a truncated file (a cut-off ICC profile would
// silently lose the photo's colours), so check IFD0 and the EXIF IFD ourselves first.
bool directories_in_bounds(const Bytes& f) {
  if (f.size() < 16) return true;  // too short for this check; libtiff reports it
  const bool le = f[0] == 'I';
  const auto rd = [&](std::uint64_t at, int n) {
    std::uint64_t v = 0;
    for (int i = 0; i < n; ++i) {
      const std::uint64_t byte = f[at + (le ? i : n - 1 - i)];
      v |= byte << (8 * i);
    }
    return v;
  };
  const bool big = rd(2, 2) == 43;
  const std::uint64_t size = f.size();
  const int count_bytes = big ? 8 : 2, entry_bytes = big ? 20 : 12, off_bytes = big ? 8 : 4;
  const auto check = [&](std::uint64_t ifd, auto&& self, int depth) -> bool {
    if (ifd == 0) return true;
    if (ifd > size || size - ifd < static_cast<std::uint64_t>(count_bytes)) return false;
    const std::uint64_t n = rd(ifd, count_bytes);
    if (n > (size - ifd - count_bytes) / entry_bytes) return false;
    if (ifd + count_bytes + n * entry_bytes + off_bytes > size) return false;
    for (std::uint64_t i = 0; i < n; ++i) {
      const std::uint64_t e = ifd + count_bytes + i * entry_bytes;
      const auto tag = static_cast<std::uint16_t>(rd(e, 2));
      const std::uint64_t type_size = [&]() -> std::uint64_t {
        switch (rd(e + 2, 2)) {
          case TIFF_BYTE:
          case TIFF_ASCII:
          case TIFF_SBYTE:
          case TIFF_UNDEFINED: return 1;
          case TIFF_SHORT:
          case TIFF_SSHORT: return 2;
          case TIFF_LONG:
          case TIFF_SLONG:
          case TIFF_FLOAT:
          case TIFF_IFD: return 4;
          case TIFF_RATIONAL:
          case TIFF_SRATIONAL:
          case TIFF_DOUBLE:
          case TIFF_LONG8:
          case TIFF_SLONG8:
          case TIFF_IFD8: return 8;
          default: return 0;  // unknown type: libtiff ignores the entry, so do we
        }
      }();
      const std::uint64_t count = rd(e + 4, big ? 8 : 4);
      if (type_size == 0) continue;
      if (count > UINT64_MAX / type_size) return false;
      const std::uint64_t bytes = count * type_size;
      const std::uint64_t value = rd(e + 4 + (big ? 8 : 4), off_bytes);
      if (bytes > static_cast<std::uint64_t>(off_bytes) && (value > size || bytes > size - value))
        return false;
      if (tag == TIFFTAG_EXIFIFD && depth == 0 && !self(value, self, 1)) return false;
    }
    return true;
  };
  return check(rd(big ? 8 : 4, off_bytes), check, 0);
}

}  // namespace

Decoded decode_tiff(const std::string& name, const Bytes& file, const LoadOptions& options) {
  if (!directories_in_bounds(file))
    fail(ErrorKind::bad_input, name, "truncated TIFF (directory data past the end of the file)");
  TiffMessages messages{};
  ReadStream stream{file.data(), file.size(), 0};
  const std::uint64_t max_alloc =
      std::max<std::uint64_t>(256u << 20, std::min<std::uint64_t>(options.max_pixels, UINT64_MAX / 16) * 16);
  TiffHandle h;
  h.tif = open_tiff(name, "r", &stream, false, messages, max_alloc);
  if (!h.tif) fail(ErrorKind::bad_input, name, problem("corrupt or truncated TIFF", messages));
  TIFF* tif = h.tif;

  std::uint32_t w = 0, ht = 0;
  TIFFGetField(tif, TIFFTAG_IMAGEWIDTH, &w);
  TIFFGetField(tif, TIFFTAG_IMAGELENGTH, &ht);
  check_pixel_limit(name, w, ht, options);

  std::uint16_t spp = 1, bps = 1, format = SAMPLEFORMAT_UINT, planar = PLANARCONFIG_CONTIG, orientation = 1;
  std::uint16_t compression = COMPRESSION_NONE, photometric = 0;
  TIFFGetFieldDefaulted(tif, TIFFTAG_SAMPLESPERPIXEL, &spp);
  TIFFGetFieldDefaulted(tif, TIFFTAG_BITSPERSAMPLE, &bps);
  TIFFGetFieldDefaulted(tif, TIFFTAG_SAMPLEFORMAT, &format);
  TIFFGetFieldDefaulted(tif, TIFFTAG_PLANARCONFIG, &planar);
  TIFFGetFieldDefaulted(tif, TIFFTAG_ORIENTATION, &orientation);
  TIFFGetFieldDefaulted(tif, TIFFTAG_COMPRESSION, &compression);
  if (!TIFFGetField(tif, TIFFTAG_PHOTOMETRIC, &photometric))
    photometric = spp >= 3 ? PHOTOMETRIC_RGB : PHOTOMETRIC_MINISBLACK;
  std::uint16_t extra_count = 0;
  std::uint16_t* extra = nullptr;
  TIFFGetFieldDefaulted(tif, TIFFTAG_EXTRASAMPLES, &extra_count, &extra);
  if (orientation < 1 || orientation > 8) orientation = 1;

  if (spp < 1 || spp > 8)
    fail(ErrorKind::bad_input, name, "unsupported TIFF (" + std::to_string(spp) + " samples per pixel)");
  if (format != SAMPLEFORMAT_UINT && format != SAMPLEFORMAT_VOID)
    fail(ErrorKind::bad_input, name,
         std::string("unsupported TIFF (") + std::to_string(bps) + "-bit " +
             (format == SAMPLEFORMAT_IEEEFP ? "floating-point" : "signed") +
             " samples; convert it to 8- or 16-bit unsigned integers)");
  if (!TIFFIsCODECConfigured(compression))
    fail(ErrorKind::bad_input, name,
         "unsupported TIFF (compression scheme " + std::to_string(compression) + ")");

  // Decoded JPEG-in-TIFF comes out of libtiff as RGB when asked, whatever its YCbCr subsampling.
  if (photometric == PHOTOMETRIC_YCBCR && compression == COMPRESSION_JPEG) {
    TIFFSetField(tif, TIFFTAG_JPEGCOLORMODE, JPEGCOLORMODE_RGB);
    photometric = PHOTOMETRIC_RGB;
  }

  Convert conv;
  conv.bps = bps;
  conv.palette = photometric == PHOTOMETRIC_PALETTE;
  conv.white_is_zero = photometric == PHOTOMETRIC_MINISWHITE;
  conv.base = photometric == PHOTOMETRIC_RGB ? 3 : 1;
  const bool grey_like = photometric == PHOTOMETRIC_MINISBLACK || photometric == PHOTOMETRIC_MINISWHITE;
  const bool direct = (planar == PLANARCONFIG_CONTIG || planar == PLANARCONFIG_SEPARATE) &&
                      spp >= conv.base &&
                      ((grey_like && (bps == 1 || bps == 2 || bps == 4 || bps == 8 || bps == 16)) ||
                       (photometric == PHOTOMETRIC_RGB && (bps == 8 || bps == 16)) ||
                       (conv.palette && (bps == 1 || bps == 2 || bps == 4 || bps == 8))) &&
                      (bps >= 8 || spp == 1);
  // The first extra sample is alpha when it says so; an unspecified single extra sample is
  // taken as alpha too, since that is what writers that leave it unspecified mean.
  const int colour_samples = conv.palette ? 1 : conv.base;
  if (spp > colour_samples && extra_count > 0 && extra) {
    conv.alpha = extra[0] == EXTRASAMPLE_ASSOCALPHA || extra[0] == EXTRASAMPLE_UNASSALPHA ||
                 (extra[0] == EXTRASAMPLE_UNSPECIFIED && spp == colour_samples + 1);
    conv.associated = extra[0] == EXTRASAMPLE_ASSOCALPHA;
  }

  Decoded out;
  std::uint32_t icc_size = 0;
  void* icc = nullptr;
  if (TIFFGetField(tif, TIFFTAG_ICCPROFILE, &icc_size, &icc) && icc && icc_size > 0)
    out.photo.icc.assign(static_cast<const std::uint8_t*>(icc),
                         static_cast<const std::uint8_t*>(icc) + icc_size);
  std::vector<ExifValue> tags;
  for (std::uint16_t tag : kIfd0Tags) {
    ExifValue t;
    if (read_field(tif, ExifDir::ifd0, tag, t)) tags.push_back(std::move(t));
  }
  std::uint64_t exif_offset = 0;
  const bool has_exif_ifd = TIFFGetField(tif, TIFFTAG_EXIFIFD, &exif_offset) && exif_offset > 0;

  if (direct) {
    const SampleType type = bps == 16 ? SampleType::u16 : SampleType::u8;
    const int out_channels = (conv.palette ? 3 : conv.base) + (conv.alpha ? 1 : 0);
    const bool as_is =
        out_channels == spp && !conv.palette && !conv.white_is_zero && !conv.associated && bps >= 8;
    out.photo.pixels = Image(static_cast<int>(w), static_cast<int>(ht), out_channels, type);
    const Layout layout{w, ht, spp, bps, planar == PLANARCONFIG_SEPARATE, TIFFIsTiled(tif) != 0};
    if (as_is) {
      read_blocks(tif, name, layout, reinterpret_cast<std::uint8_t*>(out.photo.pixels.data()),
                  out.photo.pixels.stride(), messages);
    } else {
      const std::size_t bytes = bps == 16 ? 2 : 1;
      std::vector<std::uint8_t> raw(static_cast<std::size_t>(w) * ht * spp * bytes);
      read_blocks(tif, name, layout, raw.data(), static_cast<std::size_t>(w) * spp * bytes, messages);
      if (conv.palette) {
        std::uint16_t *r = nullptr, *g = nullptr, *b = nullptr;
        if (!TIFFGetField(tif, TIFFTAG_COLORMAP, &r, &g, &b) || !r || !g || !b)
          fail(ErrorKind::bad_input, name, "corrupt TIFF (palette image without a colour map)");
        conv.map[0] = r, conv.map[1] = g, conv.map[2] = b;
        // Some writers store 8-bit values in the 16-bit map; libtiff's own reader checks the same way.
        conv.map_is_8bit = true;
        for (unsigned i = 0; i < (1u << bps); ++i)
          if (r[i] > 255 || g[i] > 255 || b[i] > 255) conv.map_is_8bit = false;
      }
      if (type == SampleType::u16)
        finish_pixels<std::uint16_t>(raw, spp, conv, out.photo.pixels);
      else
        finish_pixels<std::uint8_t>(raw, spp, conv, out.photo.pixels);
    }
  } else {
    out.photo.pixels = read_rgba(tif, name, w, ht, orientation, conv.alpha, messages);
    if (icc_is_cmyk(out.photo.icc)) out.photo.icc.clear();  // it described the CMYK samples
  }

  // The EXIF IFD last: reading it makes it libtiff's current directory.
  if (has_exif_ifd && TIFFReadEXIFDirectory(tif, exif_offset)) {
    for (std::uint16_t tag : kExifIfdTags) {
      ExifValue t;
      if (read_field(tif, ExifDir::exif, tag, t)) tags.push_back(std::move(t));
    }
  }
  if (!tags.empty() || orientation != 1) {
    ExifValue o;
    o.dir = ExifDir::ifd0;
    o.tag = 274;  // Orientation
    o.kind = ExifKind::short_;
    o.numbers = {static_cast<double>(orientation)};
    tags.push_back(o);
    out.photo.exif = exif_build(tags);
  }
  out.orientation = orientation;
  return out;
}

Bytes encode_tiff(const std::string& name, const Image& image, const Bytes& icc, const Bytes& exif) {
  const int ch = image.channels();
  const std::size_t row_bytes = image.stride();
  const std::uint64_t raw_size = static_cast<std::uint64_t>(row_bytes) * image.height();
  TiffMessages messages{};
  WriteStream stream;
  TiffHandle h;
  // Classic TIFF addresses 4 GiB; deflate rarely shrinks a photo by half, so switch to BigTIFF
  // well before the raw size gets there.
  h.tif =
      open_tiff(name, raw_size > (std::uint64_t{3} << 30) ? "w8" : "w", &stream, true, messages, UINT64_MAX);
  if (!h.tif) fail(ErrorKind::io, name, problem("cannot set up the TIFF encoder", messages));
  TIFF* tif = h.tif;

  const std::vector<ExifValue> tags = exif_read_tags(exif);
  std::vector<const ExifValue*> ifd0, exif_ifd;
  for (const ExifValue& t : tags) {
    if (t.dir == ExifDir::ifd0 && listed(kIfd0Tags, t.tag)) ifd0.push_back(&t);
    if (t.dir == ExifDir::exif && listed(kExifIfdTags, t.tag)) exif_ifd.push_back(&t);
  }

  const std::uint32_t rows_per_strip = static_cast<std::uint32_t>(
      std::clamp<std::size_t>((1u << 20) / row_bytes, 1, static_cast<std::size_t>(image.height())));
  TIFFSetField(tif, TIFFTAG_IMAGEWIDTH, static_cast<std::uint32_t>(image.width()));
  TIFFSetField(tif, TIFFTAG_IMAGELENGTH, static_cast<std::uint32_t>(image.height()));
  TIFFSetField(tif, TIFFTAG_SAMPLESPERPIXEL, ch);
  TIFFSetField(tif, TIFFTAG_BITSPERSAMPLE, image.type() == SampleType::u16 ? 16 : 8);
  TIFFSetField(tif, TIFFTAG_SAMPLEFORMAT, SAMPLEFORMAT_UINT);
  TIFFSetField(tif, TIFFTAG_PHOTOMETRIC, ch >= 3 ? PHOTOMETRIC_RGB : PHOTOMETRIC_MINISBLACK);
  TIFFSetField(tif, TIFFTAG_PLANARCONFIG, PLANARCONFIG_CONTIG);
  TIFFSetField(tif, TIFFTAG_ORIENTATION, ORIENTATION_TOPLEFT);
  TIFFSetField(tif, TIFFTAG_COMPRESSION, COMPRESSION_ADOBE_DEFLATE);
  TIFFSetField(tif, TIFFTAG_PREDICTOR, PREDICTOR_HORIZONTAL);  // horizontal differencing: smaller photos
  TIFFSetField(tif, TIFFTAG_ROWSPERSTRIP, rows_per_strip);
  if (image.has_alpha()) {
    const std::uint16_t alpha = EXTRASAMPLE_UNASSALPHA;  // straight, not premultiplied
    TIFFSetField(tif, TIFFTAG_EXTRASAMPLES, 1, &alpha);
  }
  if (!icc.empty()) TIFFSetField(tif, TIFFTAG_ICCPROFILE, static_cast<std::uint32_t>(icc.size()), icc.data());
  for (const ExifValue* t : ifd0) write_field(tif, *t);
  // TIFF stores X and Y resolution as one field group: a lone one would be written with a 0 mate.
  const auto resolution = [&](std::uint16_t tag) -> const ExifValue* {
    for (const ExifValue* t : ifd0)
      if (t->tag == tag && !t->numbers.empty()) return t;
    return nullptr;
  };
  const ExifValue* xres = resolution(TIFFTAG_XRESOLUTION);
  const ExifValue* yres = resolution(TIFFTAG_YRESOLUTION);
  if (xres && !yres) TIFFSetField(tif, TIFFTAG_YRESOLUTION, xres->numbers[0]);
  if (yres && !xres) TIFFSetField(tif, TIFFTAG_XRESOLUTION, yres->numbers[0]);
  // The EXIF IFD is written after the image; reserve its pointer now so that directory 0 keeps
  // its size when we fill the pointer in, and can be rewritten in place.
  if (!exif_ifd.empty()) TIFFSetField(tif, TIFFTAG_EXIFIFD, std::uint64_t{0});

  // The predictor works in place, so each strip is copied out of the (const) image first.
  std::vector<std::uint8_t> strip(row_bytes * rows_per_strip);
  const std::uint32_t strips =
      (static_cast<std::uint32_t>(image.height()) + rows_per_strip - 1) / rows_per_strip;
  for (std::uint32_t s = 0; s < strips; ++s) {
    const std::uint32_t y = s * rows_per_strip;
    const std::uint32_t rows =
        std::min<std::uint32_t>(rows_per_strip, static_cast<std::uint32_t>(image.height()) - y);
    const std::size_t n = row_bytes * rows;
    std::memcpy(strip.data(), image.row<std::uint8_t>(static_cast<int>(y)), n);
    if (TIFFWriteEncodedStrip(tif, s, strip.data(), static_cast<tmsize_t>(n)) < 0)
      fail(ErrorKind::io, name, problem("cannot encode TIFF", messages));
  }
  if (!TIFFWriteDirectory(tif)) fail(ErrorKind::io, name, problem("cannot encode TIFF", messages));

  if (!exif_ifd.empty()) {
    std::uint64_t exif_offset = 0;
    if (TIFFCreateEXIFDirectory(tif) != 0)
      fail(ErrorKind::io, name, problem("cannot encode TIFF EXIF", messages));
    // The Exif standard requires ExifVersion; keep the source's, or say which one we follow.
    static const std::uint8_t kExifVersion[4] = {'0', '2', '3', '2'};
    TIFFSetField(tif, EXIFTAG_EXIFVERSION, kExifVersion);
    for (const ExifValue* t : exif_ifd) write_field(tif, *t);
    if (!TIFFWriteCustomDirectory(tif, &exif_offset))
      fail(ErrorKind::io, name, problem("cannot encode TIFF EXIF", messages));
    // Back to the image directory to point it at the EXIF IFD; TIFFWriteDirectory rewrites it
    // where it was, since its size has not changed.
    if (!TIFFSetDirectory(tif, 0) || !TIFFSetField(tif, TIFFTAG_EXIFIFD, exif_offset) ||
        !TIFFWriteDirectory(tif))
      fail(ErrorKind::io, name, problem("cannot encode TIFF EXIF", messages));
  }
  if (!TIFFFlush(tif)) fail(ErrorKind::io, name, problem("cannot encode TIFF", messages));
  TIFFClose(tif);
  h.tif = nullptr;
  if (messages.has_error) fail(ErrorKind::io, name, problem("cannot encode TIFF", messages));
  return stream.buffer.to_bytes();
}

}  // namespace retarget::detail
