// JPEG through libjpeg(-turbo): reads 8-bit grey, YCbCr/RGB and CMYK/YCCK (converted to RGB),
// keeps the ICC profile (APP2) and the EXIF block (APP1); writes 8-bit grey or RGB carrying both.
//
// libjpeg reports errors by calling error_exit, which must not return, so we longjmp back. To
// keep that safe in C++, every libjpeg call runs inside a small "phase" function whose own
// locals are trivial and which holds the setjmp; all C++ objects (Image, vectors, strings) live
// in its caller, whose frame a longjmp never crosses. Callbacks never throw.
#include <algorithm>
#include <csetjmp>
#include <cstdio>  // jpeglib.h needs FILE and size_t declared first

// clang-format off
#include <jpeglib.h>
#include <jerror.h>
// clang-format on

#include "io_codecs.hpp"
#include "retarget/exif.hpp"

namespace retarget::detail {
namespace {

// Largest APP1 payload: a marker segment holds 65535 bytes including its 2-byte length.
constexpr std::size_t kMaxApp1 = 65533;

struct JpegErrors {
  jpeg_error_mgr mgr;  // first member: libjpeg hands callbacks a pointer to it
  std::jmp_buf jump;
  char message[JMSG_LENGTH_MAX];
  bool truncated;
  bool corrupt;
};

[[noreturn]] void on_error(j_common_ptr cinfo) {
  auto* err = reinterpret_cast<JpegErrors*>(cinfo->err);
  (*cinfo->err->format_message)(cinfo, err->message);
  std::longjmp(err->jump, 1);
}

// Warnings (level -1) that mean the pixels are wrong: a truncated file (libjpeg pads it with a
// fake EOI and carries on, drawing grey) or corrupt entropy-coded data. Other warnings (an
// unknown JFIF revision, stray bytes between segments) leave the image intact and are dropped.
void on_message(j_common_ptr cinfo, int level) {
  if (level >= 0) return;  // trace messages
  auto* err = reinterpret_cast<JpegErrors*>(cinfo->err);
  const int code = cinfo->err->msg_code;
  if (code == JWRN_JPEG_EOF) {
    err->truncated = true;
  } else if (code == JWRN_HIT_MARKER || code == JWRN_HUFF_BAD_CODE || code == JWRN_ARITH_BAD_CODE ||
             code == JWRN_MUST_RESYNC || code == JWRN_NOT_SEQUENTIAL) {
    err->corrupt = true;
  } else {
    return;
  }
  (*cinfo->err->format_message)(cinfo, err->message);
  std::longjmp(err->jump, 1);
}

void init_errors(JpegErrors& err) {
  jpeg_std_error(&err.mgr);
  err.mgr.error_exit = on_error;
  err.mgr.emit_message = on_message;
}

// --- decoding ---------------------------------------------------------------------------------

struct DecodeJob {
  jpeg_decompress_struct cinfo;
  JpegErrors err;
  JOCTET* icc;  // malloc'd by jpeg_read_icc_profile
  unsigned int icc_size;
};

bool read_header(DecodeJob& job, const unsigned char* data, unsigned long size) {
  if (setjmp(job.err.jump)) return false;
  jpeg_create_decompress(&job.cinfo);
  jpeg_mem_src(&job.cinfo, data, size);
  jpeg_save_markers(&job.cinfo, JPEG_APP0 + 1, 0xFFFF);  // EXIF (and XMP, which we skip)
  jpeg_save_markers(&job.cinfo, JPEG_APP0 + 2, 0xFFFF);  // ICC profile chunks
  jpeg_read_header(&job.cinfo, TRUE);
  jpeg_read_icc_profile(&job.cinfo, &job.icc, &job.icc_size);
  return true;
}

// Adobe writes CMYK JPEGs inverted (0 = full ink); plain CMYK stores ink amounts.
inline void cmyk_to_rgb(const JSAMPLE* cmyk, JSAMPLE* rgb, JDIMENSION width, bool inverted) {
  for (JDIMENSION x = 0; x < width; ++x, cmyk += 4, rgb += 3) {
    const unsigned k = inverted ? cmyk[3] : 255u - cmyk[3];
    for (int c = 0; c < 3; ++c) {
      const unsigned v = inverted ? cmyk[c] : 255u - cmyk[c];
      rgb[c] = static_cast<JSAMPLE>((v * k + 127) / 255);
    }
  }
}

// Decodes into `pixels` (rows of `stride` bytes). `cmyk_row` is a width*4 scratch row when the
// output is CMYK, else null.
bool read_pixels(DecodeJob& job, unsigned char* pixels, std::size_t stride, JSAMPLE* cmyk_row) {
  if (setjmp(job.err.jump)) return false;
  jpeg_start_decompress(&job.cinfo);
  while (job.cinfo.output_scanline < job.cinfo.output_height) {
    if (cmyk_row) {
      JSAMPROW row = cmyk_row;
      const JDIMENSION y = job.cinfo.output_scanline;
      if (jpeg_read_scanlines(&job.cinfo, &row, 1) == 1)
        cmyk_to_rgb(cmyk_row, pixels + y * stride, job.cinfo.output_width, job.cinfo.saw_Adobe_marker);
    } else {
      JSAMPROW rows[16];
      const JDIMENSION first = job.cinfo.output_scanline;
      const JDIMENSION count = std::min<JDIMENSION>(16, job.cinfo.output_height - first);
      for (JDIMENSION i = 0; i < count; ++i) rows[i] = pixels + (first + i) * stride;
      jpeg_read_scanlines(&job.cinfo, rows, count);
    }
  }
  jpeg_finish_decompress(&job.cinfo);
  return true;
}

std::string decode_problem(const JpegErrors& err) {
  if (err.truncated) return "truncated JPEG (premature end of data)";
  if (err.corrupt) return std::string("corrupt JPEG data (") + err.message + ")";
  return std::string("cannot decode JPEG (") + err.message + ")";
}

// --- encoding ---------------------------------------------------------------------------------

// A destination manager writing into a CBuffer; growth failure becomes a libjpeg error, never an
// exception (jpeg_mem_dest would leave its buffer dangling if we longjmp mid-write).
struct Sink {
  jpeg_destination_mgr pub;  // first member
  CBuffer* buffer;
};

constexpr std::size_t kSinkChunk = 1 << 16;

void sink_init(j_compress_ptr cinfo) {
  auto* sink = reinterpret_cast<Sink*>(cinfo->dest);
  if (!sink->buffer->reserve(kSinkChunk)) ERREXIT1(cinfo, JERR_OUT_OF_MEMORY, 1);
  sink->buffer->size = 0;
  sink->pub.next_output_byte = sink->buffer->data;
  sink->pub.free_in_buffer = sink->buffer->capacity;
}

boolean sink_grow(j_compress_ptr cinfo) {
  auto* sink = reinterpret_cast<Sink*>(cinfo->dest);
  CBuffer& b = *sink->buffer;
  // libjpeg calls this with the whole buffer full (free_in_buffer is stale by contract).
  const std::size_t used = b.capacity;
  if (!b.reserve(used + kSinkChunk)) ERREXIT1(cinfo, JERR_OUT_OF_MEMORY, 2);
  sink->pub.next_output_byte = b.data + used;
  sink->pub.free_in_buffer = b.capacity - used;
  return TRUE;
}

void sink_term(j_compress_ptr cinfo) {
  auto* sink = reinterpret_cast<Sink*>(cinfo->dest);
  sink->buffer->size = sink->buffer->capacity - sink->pub.free_in_buffer;
}

struct EncodeJob {
  jpeg_compress_struct cinfo;
  JpegErrors err;
  Sink sink;
};

struct EncodeInput {
  const unsigned char* pixels;
  std::size_t stride;
  int width, height, channels, quality;
  const unsigned char* icc;
  unsigned int icc_size;
  const unsigned char* exif;
  unsigned int exif_size;
};

bool write_jpeg(EncodeJob& job, const EncodeInput& in) {
  if (setjmp(job.err.jump)) return false;
  jpeg_create_compress(&job.cinfo);
  job.cinfo.dest = &job.sink.pub;
  job.cinfo.image_width = static_cast<JDIMENSION>(in.width);
  job.cinfo.image_height = static_cast<JDIMENSION>(in.height);
  job.cinfo.input_components = in.channels;
  job.cinfo.in_color_space = in.channels == 1 ? JCS_GRAYSCALE : JCS_RGB;
  jpeg_set_defaults(&job.cinfo);
  jpeg_set_quality(&job.cinfo, in.quality, TRUE);
  job.cinfo.optimize_coding = TRUE;  // a few percent smaller for a little time; always lossless
  if (in.channels == 3 && in.quality >= 90) {
    // At the qualities photographers export with, halving the chroma resolution (4:2:0) is the
    // most visible loss left (coloured edges), so keep full-resolution chroma.
    for (int c = 0; c < job.cinfo.num_components; ++c)
      job.cinfo.comp_info[c].h_samp_factor = job.cinfo.comp_info[c].v_samp_factor = 1;
  }
  // The Exif standard wants APP1 right after SOI, which rules out a JFIF APP0 in front of it.
  job.cinfo.write_JFIF_header = in.exif_size == 0 ? TRUE : FALSE;
  jpeg_start_compress(&job.cinfo, TRUE);
  if (in.exif_size > 0) jpeg_write_marker(&job.cinfo, JPEG_APP0 + 1, in.exif, in.exif_size);
  if (in.icc_size > 0) jpeg_write_icc_profile(&job.cinfo, in.icc, in.icc_size);
  while (job.cinfo.next_scanline < job.cinfo.image_height) {
    JSAMPROW row = const_cast<JSAMPROW>(in.pixels + job.cinfo.next_scanline * in.stride);
    jpeg_write_scanlines(&job.cinfo, &row, 1);
  }
  jpeg_finish_compress(&job.cinfo);
  return true;
}

}  // namespace

Decoded decode_jpeg(const std::string& name, const Bytes& file, const LoadOptions& options) {
  DecodeJob job{};
  init_errors(job.err);
  job.cinfo.err = &job.err.mgr;
  struct Cleanup {
    DecodeJob& job;
    ~Cleanup() {
      jpeg_destroy_decompress(&job.cinfo);  // safe on a half-created or failed object
      std::free(job.icc);
    }
  } cleanup{job};

  if (!read_header(job, file.data(), static_cast<unsigned long>(file.size())))
    fail(ErrorKind::bad_input, name, decode_problem(job.err));
  jpeg_decompress_struct& cinfo = job.cinfo;
  check_pixel_limit(name, cinfo.image_width, cinfo.image_height, options);

  Decoded out;
  bool cmyk = false;
  int channels = 3;
  switch (cinfo.jpeg_color_space) {
    case JCS_GRAYSCALE:
      cinfo.out_color_space = JCS_GRAYSCALE;
      channels = 1;
      break;
    case JCS_CMYK:
    case JCS_YCCK:
      cinfo.out_color_space = JCS_CMYK;  // libjpeg turns YCCK into CMYK; we then make RGB
      cmyk = true;
      break;
    default: cinfo.out_color_space = JCS_RGB; break;
  }
  if (job.icc && job.icc_size > 0) out.photo.icc.assign(job.icc, job.icc + job.icc_size);
  // A CMYK profile no longer describes the RGB pixels we produce, so it would mislead.
  if (cmyk && icc_is_cmyk(out.photo.icc)) out.photo.icc.clear();
  for (jpeg_saved_marker_ptr m = cinfo.marker_list; m; m = m->next) {
    if (m->marker == JPEG_APP0 + 1 && has_exif_prefix({m->data, m->data_length})) {
      out.photo.exif.assign(m->data, m->data + m->data_length);
      break;
    }
  }

  out.photo.pixels = Image(static_cast<int>(cinfo.image_width), static_cast<int>(cinfo.image_height),
                           channels, SampleType::u8);
  std::vector<JSAMPLE> cmyk_row(cmyk ? static_cast<std::size_t>(cinfo.image_width) * 4 : 0);
  if (!read_pixels(job, reinterpret_cast<unsigned char*>(out.photo.pixels.data()), out.photo.pixels.stride(),
                   cmyk ? cmyk_row.data() : nullptr))
    fail(ErrorKind::bad_input, name, decode_problem(job.err));
  out.orientation = exif_orientation(out.photo.exif);
  return out;
}

Bytes encode_jpeg(const std::string& name, const Image& image, const Bytes& icc, const Bytes& exif,
                  int quality) {
  // JPEG holds 8-bit grey or RGB: scale 16-bit down and drop alpha.
  Image converted;
  const Image* img = &image;
  if (img->type() != SampleType::u8) {
    converted = to_depth(*img, SampleType::u8);
    img = &converted;
  }
  if (img->has_alpha()) {
    converted = with_channels(*img, img->channels() - 1);
    img = &converted;
  }
  Bytes app1 = exif;
  if (app1.size() > kMaxApp1) app1 = exif_without_thumbnail(app1);
  if (app1.size() > kMaxApp1) app1.clear();  // cannot be stored in one APP1 segment at all

  CBuffer buffer;
  EncodeJob job{};
  init_errors(job.err);
  job.cinfo.err = &job.err.mgr;
  job.sink.pub.init_destination = sink_init;
  job.sink.pub.empty_output_buffer = sink_grow;
  job.sink.pub.term_destination = sink_term;
  job.sink.buffer = &buffer;
  struct Cleanup {
    EncodeJob& job;
    ~Cleanup() { jpeg_destroy_compress(&job.cinfo); }
  } cleanup{job};

  const EncodeInput in{reinterpret_cast<const unsigned char*>(img->data()),
                       img->stride(),
                       img->width(),
                       img->height(),
                       img->channels(),
                       quality,
                       icc.data(),
                       static_cast<unsigned int>(icc.size()),
                       app1.data(),
                       static_cast<unsigned int>(app1.size())};
  if (!write_jpeg(job, in))
    fail(ErrorKind::io, name, std::string("cannot encode JPEG (") + job.err.message + ")");
  return buffer.to_bytes();
}

}  // namespace retarget::detail
