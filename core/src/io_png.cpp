// PNG through libpng: reads every colour type at 1..16 bits (palette and low bit depths expanded
// to 8-bit, tRNS to an alpha channel), keeps iCCP and eXIf; writes 8/16-bit grey, grey+alpha,
// RGB and RGBA carrying both.
//
// libpng reports errors by longjmp. As in io_jpeg.cpp, each stretch of libpng calls runs in a
// "phase" function with trivial locals that holds the setjmp; C++ objects live in the caller.
// Our callbacks never throw: the reader signals a short file with png_error, the writer appends
// to a CBuffer.
#include <png.h>

#include <csetjmp>

#include "io_codecs.hpp"
#include "retarget/exif.hpp"

namespace retarget::detail {
namespace {

struct PngJob {
  png_structp png;
  png_infop info;
  const unsigned char* data;  // reading: the file
  std::size_t size, pos;
  CBuffer* out;  // writing
  bool truncated;
  char message[256];
};

[[noreturn]] void on_error(png_structp png, png_const_charp message) {
  auto* job = static_cast<PngJob*>(png_get_error_ptr(png));
  std::snprintf(job->message, sizeof job->message, "%s", message ? message : "unknown error");
  png_longjmp(png, 1);
}

// Warnings (a bad ancillary-chunk CRC, an odd gamma) leave the image readable, and libpng must
// not print them to stderr, so they are dropped.
void on_warning(png_structp, png_const_charp) {}

void on_read(png_structp png, png_bytep dst, png_size_t n) {
  auto* job = static_cast<PngJob*>(png_get_io_ptr(png));
  if (n > job->size - job->pos) {
    job->truncated = true;
    png_error(png, "unexpected end of file");
  }
  std::memcpy(dst, job->data + job->pos, n);
  job->pos += n;
}

void on_write(png_structp png, png_bytep src, png_size_t n) {
  auto* job = static_cast<PngJob*>(png_get_io_ptr(png));
  if (!job->out->append(src, n)) png_error(png, "out of memory");
}

void on_flush(png_structp) {}

bool read_info(PngJob& job) {
  if (setjmp(png_jmpbuf(job.png))) return false;
  png_set_read_fn(job.png, &job, on_read);
  // Our own pixel limit is the one that counts; libpng's default 1,000,000 px per side would
  // refuse a legal (if tall) panorama before we can check it.
  png_set_user_limits(job.png, 0x7fffffff, 0x7fffffff);
  png_read_info(job.png, job.info);
  return true;
}

// Asks libpng for 8- or 16-bit grey, grey+alpha, RGB or RGBA in host byte order.
bool set_transforms(PngJob& job) {
  if (setjmp(png_jmpbuf(job.png))) return false;
  const int color_type = png_get_color_type(job.png, job.info);
  const int depth = png_get_bit_depth(job.png, job.info);
  if (color_type == PNG_COLOR_TYPE_PALETTE) png_set_palette_to_rgb(job.png);
  if (color_type == PNG_COLOR_TYPE_GRAY && depth < 8) png_set_expand_gray_1_2_4_to_8(job.png);
  if (png_get_valid(job.png, job.info, PNG_INFO_tRNS)) png_set_tRNS_to_alpha(job.png);
  if (depth == 16) png_set_swap(job.png);  // PNG is big-endian; our samples are host order
  png_set_interlace_handling(job.png);
  png_read_update_info(job.png, job.info);
  return true;
}

bool read_rows(PngJob& job, png_bytepp rows) {
  if (setjmp(png_jmpbuf(job.png))) return false;
  png_read_image(job.png, rows);
  png_read_end(job.png, job.info);  // eXIf may follow the image data
  return true;
}

struct WriteInput {
  png_bytepp rows;
  png_uint_32 width, height;
  int depth, color_type;
  const unsigned char* icc;
  png_uint_32 icc_size;
  unsigned char* exif;  // bare TIFF bytes (libpng's prototype is not const)
  png_uint_32 exif_size;
};

bool write_png(PngJob& job, const WriteInput& in) {
  if (setjmp(png_jmpbuf(job.png))) return false;
  png_set_write_fn(job.png, &job, on_write, on_flush);
  // An ICC profile that does not fit the colour type (an RGB profile on a grey image) is dropped
  // with a warning rather than failing the whole save.
  png_set_benign_errors(job.png, 1);
  // zlib level 3 instead of 6: about 2x faster on photos for a few percent more bytes.
  png_set_compression_level(job.png, 3);
  png_set_IHDR(job.png, job.info, in.width, in.height, in.depth, in.color_type, PNG_INTERLACE_NONE,
               PNG_COMPRESSION_TYPE_DEFAULT, PNG_FILTER_TYPE_DEFAULT);
  if (in.icc_size > 0)
    png_set_iCCP(job.png, job.info, "ICC profile", PNG_COMPRESSION_TYPE_BASE, in.icc, in.icc_size);
  if (in.exif_size > 0) png_set_eXIf_1(job.png, job.info, in.exif_size, in.exif);
  png_write_info(job.png, job.info);
  if (in.depth == 16) png_set_swap(job.png);
  png_write_image(job.png, in.rows);
  // Without the info struct: libpng 1.6.39 would write eXIf a second time after the image data.
  png_write_end(job.png, nullptr);
  return true;
}

std::string read_problem(const PngJob& job) {
  if (job.truncated) return "truncated PNG (unexpected end of file)";
  return std::string("corrupt PNG (") + job.message + ")";
}

}  // namespace

Decoded decode_png(const std::string& name, const Bytes& file, const LoadOptions& options) {
  PngJob job{};
  job.data = file.data();
  job.size = file.size();
  job.png = png_create_read_struct(PNG_LIBPNG_VER_STRING, &job, on_error, on_warning);
  if (job.png) job.info = png_create_info_struct(job.png);
  struct Cleanup {
    PngJob& job;
    ~Cleanup() {
      if (job.png) png_destroy_read_struct(&job.png, job.info ? &job.info : nullptr, nullptr);
    }
  } cleanup{job};
  if (!job.png || !job.info)
    fail(ErrorKind::bad_input, name, "cannot set up the PNG decoder (out of memory)");

  if (!read_info(job)) fail(ErrorKind::bad_input, name, read_problem(job));
  check_pixel_limit(name, png_get_image_width(job.png, job.info), png_get_image_height(job.png, job.info),
                    options);
  if (!set_transforms(job)) fail(ErrorKind::bad_input, name, read_problem(job));

  const int channels = png_get_channels(job.png, job.info);
  const int depth = png_get_bit_depth(job.png, job.info);
  if (channels < 1 || channels > 4 || (depth != 8 && depth != 16))
    fail(ErrorKind::bad_input, name,
         "unsupported PNG layout (" + std::to_string(channels) + " channels of " + std::to_string(depth) +
             " bits)");
  Decoded out;
  Image& px = out.photo.pixels;
  px = Image(static_cast<int>(png_get_image_width(job.png, job.info)),
             static_cast<int>(png_get_image_height(job.png, job.info)), channels,
             depth == 16 ? SampleType::u16 : SampleType::u8);
  if (png_get_rowbytes(job.png, job.info) != px.stride())
    fail(ErrorKind::bad_input, name, "unexpected PNG row size");  // a libpng transform we did not ask for
  std::vector<png_bytep> rows(static_cast<std::size_t>(px.height()));
  for (int y = 0; y < px.height(); ++y)
    rows[static_cast<std::size_t>(y)] = reinterpret_cast<png_bytep>(px.row<std::uint8_t>(y));
  if (!read_rows(job, rows.data())) fail(ErrorKind::bad_input, name, read_problem(job));

  png_charp icc_name = nullptr;
  int compression = 0;
  png_bytep icc = nullptr;
  png_uint_32 icc_size = 0;
  if (png_get_iCCP(job.png, job.info, &icc_name, &compression, &icc, &icc_size) && icc && icc_size > 0)
    out.photo.icc.assign(icc, icc + icc_size);
  png_bytep exif = nullptr;
  png_uint_32 exif_size = 0;
  if (png_get_eXIf_1(job.png, job.info, &exif_size, &exif) && exif && exif_size > 0)
    out.photo.exif = exif_with_prefix({exif, exif_size});
  out.orientation = exif_orientation(out.photo.exif);
  return out;
}

Bytes encode_png(const std::string& name, const Image& image, const Bytes& icc, const Bytes& exif) {
  static constexpr int kColorTypes[] = {PNG_COLOR_TYPE_GRAY, PNG_COLOR_TYPE_GRAY_ALPHA, PNG_COLOR_TYPE_RGB,
                                        PNG_COLOR_TYPE_RGB_ALPHA};
  CBuffer buffer;
  PngJob job{};
  job.out = &buffer;
  job.png = png_create_write_struct(PNG_LIBPNG_VER_STRING, &job, on_error, on_warning);
  if (job.png) job.info = png_create_info_struct(job.png);
  struct Cleanup {
    PngJob& job;
    ~Cleanup() {
      if (job.png) png_destroy_write_struct(&job.png, job.info ? &job.info : nullptr);
    }
  } cleanup{job};
  if (!job.png || !job.info) fail(ErrorKind::io, name, "cannot set up the PNG encoder (out of memory)");

  std::vector<png_bytep> rows(static_cast<std::size_t>(image.height()));
  for (int y = 0; y < image.height(); ++y)
    rows[static_cast<std::size_t>(y)] = const_cast<png_bytep>(image.row<std::uint8_t>(y));
  const std::span<const std::uint8_t> tiff = exif_without_prefix(exif);
  Bytes exif_copy(tiff.begin(), tiff.end());
  const WriteInput in{rows.data(),
                      static_cast<png_uint_32>(image.width()),
                      static_cast<png_uint_32>(image.height()),
                      image.type() == SampleType::u16 ? 16 : 8,
                      kColorTypes[image.channels() - 1],
                      icc.data(),
                      static_cast<png_uint_32>(icc.size()),
                      exif_copy.data(),
                      static_cast<png_uint_32>(exif_copy.size())};
  if (!write_png(job, in)) fail(ErrorKind::io, name, std::string("cannot encode PNG (") + job.message + ")");
  return buffer.to_bytes();
}

}  // namespace retarget::detail
