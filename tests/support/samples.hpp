// Where the tests find the bundled sample photos (resources/samples) and the repository, and the
// samples loaded at a test's size.
#pragma once

#include <cmath>
#include <cstdint>
#include <filesystem>
#include <string>

#include "retarget/io.hpp"
#include "retarget/visualize.hpp"

namespace retarget::test {

inline std::filesystem::path sample_path(const std::string& name) {
  return std::filesystem::path(RETARGET_SAMPLES_DIR) / name;
}

inline std::filesystem::path source_path(const std::string& relative) {
  return std::filesystem::path(RETARGET_SOURCE_DIR) / relative;
}

// The sample resized (bilinear) to `width`, its height keeping the aspect ratio.
inline Photo sample_at_width(const std::string& name, int width) {
  Photo p = load_photo(sample_path(name));
  const int height =
      static_cast<int>(std::lround(static_cast<double>(p.pixels.height()) * width / p.pixels.width()));
  p.pixels = resize_image(p.pixels, width, height, Resample::linear);
  return p;
}

// A grey sample at `width` as RGB u8: a real texture on which coloured objects can be drawn.
inline Image grey_sample_as_rgb(const std::string& name, int width) {
  const Image grey = convert(sample_at_width(name, width).pixels, SampleType::u8);
  Image rgb(grey.width(), grey.height(), 3, SampleType::u8);
  for (int y = 0; y < grey.height(); ++y)
    for (int x = 0; x < grey.width(); ++x)
      for (int c = 0; c < 3; ++c)
        rgb.row<std::uint8_t>(y)[3 * x + c] = grey.row<std::uint8_t>(y)[x * grey.channels()];
  return rgb;
}

}  // namespace retarget::test
