// WebP through libwebp: reads still images (lossy or lossless, with or without alpha) as 8-bit
// RGB/RGBA, keeping the ICCP and EXIF chunks (via WebPDemux); writes 8-bit RGB/RGBA, lossless at
// quality 100 and lossy otherwise, adding the chunks back with WebPMux. Animated files are
// refused: a retargeted photo is one frame. libwebp reports errors by return value.
#include <webp/decode.h>
#include <webp/demux.h>
#include <webp/encode.h>
#include <webp/mux.h>

#include "io_codecs.hpp"
#include "retarget/exif.hpp"

namespace retarget::detail {
namespace {

std::string status_problem(VP8StatusCode status) {
  switch (status) {
    case VP8_STATUS_NOT_ENOUGH_DATA: return "truncated WebP (unexpected end of data)";
    case VP8_STATUS_UNSUPPORTED_FEATURE: return "unsupported WebP feature";
    case VP8_STATUS_OUT_OF_MEMORY: return "not enough memory to decode it";
    default: return "corrupt WebP (bitstream error)";
  }
}

std::string encode_problem(WebPEncodingError e) {
  switch (e) {
    case VP8_ENC_ERROR_OUT_OF_MEMORY:
    case VP8_ENC_ERROR_BITSTREAM_OUT_OF_MEMORY: return "cannot encode WebP (out of memory)";
    case VP8_ENC_ERROR_BAD_DIMENSION: return "cannot encode WebP (bad dimensions)";
    case VP8_ENC_ERROR_FILE_TOO_BIG: return "cannot encode WebP (the file would exceed 4 GiB)";
    default: return "cannot encode WebP (error " + std::to_string(static_cast<int>(e)) + ")";
  }
}

struct Demuxer {
  WebPDemuxer* d = nullptr;
  ~Demuxer() { WebPDemuxDelete(d); }
};

Bytes chunk(WebPDemuxer* d, const char fourcc[4]) {
  WebPChunkIterator it;
  Bytes out;
  if (WebPDemuxGetChunk(d, fourcc, 1, &it)) {
    out.assign(it.chunk.bytes, it.chunk.bytes + it.chunk.size);
    WebPDemuxReleaseChunkIterator(&it);
  }
  return out;
}

}  // namespace

Decoded decode_webp(const std::string& name, const Bytes& file, const LoadOptions& options) {
  // An extended file declares its canvas in the VP8X chunk (24 bits per side). libwebp refuses
  // canvases above 2^32 px as a bitstream error, so read the size ourselves to report it as what
  // it is: too large.
  if (file.size() >= 30 && std::memcmp(file.data() + 12, "VP8X", 4) == 0) {
    const auto le24 = [&](std::size_t at) {
      return std::uint64_t{file[at]} | std::uint64_t{file[at + 1]} << 8 | std::uint64_t{file[at + 2]} << 16;
    };
    check_pixel_limit(name, le24(24) + 1, le24(27) + 1, options);
  }
  WebPBitstreamFeatures features;
  const VP8StatusCode header = WebPGetFeatures(file.data(), file.size(), &features);
  // The simple format's size, read from the VP8/VP8L frame header.
  if (features.width > 0 && features.height > 0)
    check_pixel_limit(name, static_cast<std::uint64_t>(features.width),
                      static_cast<std::uint64_t>(features.height), options);
  if (header != VP8_STATUS_OK) fail(ErrorKind::bad_input, name, status_problem(header));
  if (features.has_animation)
    fail(ErrorKind::bad_input, name, "animated WebP is not supported (only still images)");

  const WebPData data{file.data(), file.size()};
  WebPDemuxState state = WEBP_DEMUX_PARSE_ERROR;
  Demuxer demux;
  demux.d = WebPDemuxPartial(&data, &state);
  if (!demux.d || state != WEBP_DEMUX_DONE)
    fail(ErrorKind::bad_input, name,
         state == WEBP_DEMUX_PARSE_ERROR ? "corrupt WebP (invalid RIFF container)"
                                         : "truncated WebP (unexpected end of data)");
  if (WebPDemuxGetI(demux.d, WEBP_FF_FRAME_COUNT) > 1)
    fail(ErrorKind::bad_input, name, "animated WebP is not supported (only still images)");

  Decoded out;
  out.photo.icc = chunk(demux.d, "ICCP");
  // The EXIF chunk should hold bare TIFF bytes, but some writers keep the "Exif\0\0" prefix.
  const Bytes exif = chunk(demux.d, "EXIF");
  if (!exif.empty()) out.photo.exif = exif_with_prefix(exif);

  const int channels = features.has_alpha ? 4 : 3;
  Image& px = out.photo.pixels;
  px = Image(features.width, features.height, channels, SampleType::u8);
  WebPDecoderConfig config;
  if (!WebPInitDecoderConfig(&config)) fail(ErrorKind::bad_input, name, "cannot set up the WebP decoder");
  config.output.colorspace = channels == 4 ? MODE_RGBA : MODE_RGB;
  config.output.is_external_memory = 1;
  config.output.u.RGBA.rgba = reinterpret_cast<std::uint8_t*>(px.data());
  config.output.u.RGBA.stride = static_cast<int>(px.stride());
  config.output.u.RGBA.size = px.size_bytes();
  const VP8StatusCode status = WebPDecode(file.data(), file.size(), &config);
  WebPFreeDecBuffer(&config.output);  // nothing to free for external memory, but keeps it tidy
  if (status != VP8_STATUS_OK) fail(ErrorKind::bad_input, name, status_problem(status));
  out.orientation = exif_orientation(out.photo.exif);
  return out;
}

Bytes encode_webp(const std::string& name, const Image& image, const Bytes& icc, const Bytes& exif,
                  int quality) {
  if (image.width() > WEBP_MAX_DIMENSION || image.height() > WEBP_MAX_DIMENSION)
    fail(ErrorKind::io, name,
         std::to_string(image.width()) + "x" + std::to_string(image.height()) +
             " is larger than WebP allows (" + std::to_string(WEBP_MAX_DIMENSION) + " px per side)");
  // WebP holds 8-bit RGB or RGBA: scale 16-bit down, expand grey.
  Image converted;
  const Image* img = &image;
  if (img->type() != SampleType::u8) {
    converted = to_depth(*img, SampleType::u8);
    img = &converted;
  }
  if (img->channels() < 3) {
    converted = with_channels(*img, img->channels() + 2);
    img = &converted;
  }

  WebPConfig config;
  if (quality >= 100) {
    if (!WebPConfigInit(&config)) fail(ErrorKind::io, name, "cannot set up the WebP encoder");
    config.lossless = 1;
    config.exact = 1;  // keep the colour under fully transparent pixels: lossless means lossless
  } else if (!WebPConfigPreset(&config, WEBP_PRESET_PHOTO, static_cast<float>(quality))) {
    fail(ErrorKind::io, name, "cannot set up the WebP encoder");
  }
  if (!WebPValidateConfig(&config))
    fail(ErrorKind::io, name, "cannot set up the WebP encoder (invalid settings)");

  WebPPicture picture;
  if (!WebPPictureInit(&picture)) fail(ErrorKind::io, name, "cannot set up the WebP encoder");
  WebPMemoryWriter writer;
  WebPMemoryWriterInit(&writer);
  struct Cleanup {
    WebPPicture& picture;
    WebPMemoryWriter& writer;
    ~Cleanup() {
      WebPPictureFree(&picture);
      WebPMemoryWriterClear(&writer);
    }
  } cleanup{picture, writer};
  picture.width = img->width();
  picture.height = img->height();
  picture.use_argb = config.lossless;  // lossless encodes ARGB; lossy goes straight to YUV
  picture.writer = WebPMemoryWrite;
  picture.custom_ptr = &writer;
  const auto* pixels = reinterpret_cast<const std::uint8_t*>(img->data());
  const int stride = static_cast<int>(img->stride());
  const int imported = img->channels() == 4 ? WebPPictureImportRGBA(&picture, pixels, stride)
                                            : WebPPictureImportRGB(&picture, pixels, stride);
  if (!imported) fail(ErrorKind::io, name, "cannot encode WebP (out of memory)");
  if (!WebPEncode(&config, &picture)) fail(ErrorKind::io, name, encode_problem(picture.error_code));

  if (icc.empty() && exif.empty()) return Bytes(writer.mem, writer.mem + writer.size);

  struct Mux {
    WebPMux* m = nullptr;
    WebPData assembled{};
    ~Mux() {
      WebPDataClear(&assembled);
      WebPMuxDelete(m);
    }
  } mux;
  const WebPData bitstream{writer.mem, writer.size};
  mux.m = WebPMuxCreate(&bitstream, 0);
  if (!mux.m) fail(ErrorKind::io, name, "cannot add metadata to the WebP file");
  if (!icc.empty()) {
    const WebPData d{icc.data(), icc.size()};
    if (WebPMuxSetChunk(mux.m, "ICCP", &d, 1) != WEBP_MUX_OK)
      fail(ErrorKind::io, name, "cannot add the ICC profile to the WebP file");
  }
  const std::span<const std::uint8_t> tiff = exif_without_prefix(exif);
  if (!tiff.empty()) {
    const WebPData d{tiff.data(), tiff.size()};
    if (WebPMuxSetChunk(mux.m, "EXIF", &d, 1) != WEBP_MUX_OK)
      fail(ErrorKind::io, name, "cannot add EXIF to the WebP file");
  }
  if (WebPMuxAssemble(mux.m, &mux.assembled) != WEBP_MUX_OK)
    fail(ErrorKind::io, name, "cannot add metadata to the WebP file");
  return Bytes(mux.assembled.bytes, mux.assembled.bytes + mux.assembled.size);
}

}  // namespace retarget::detail
