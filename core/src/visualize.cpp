// Display conversions for dumps (percentile normalization, resizing, super-pixel outlines).
#include "retarget/visualize.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <opencv2/imgproc.hpp>
#include <vector>

#include "cv_bridge.hpp"
#include "retarget/error.hpp"

namespace retarget {

Image normalized_for_display(const Image& map, bool log_scale) {
  if (map.empty() || map.channels() != 1)
    throw Error(ErrorKind::usage, "normalized_for_display needs a 1-channel map");
  Image f = convert(map, SampleType::f32);
  const std::size_t n = static_cast<std::size_t>(f.width()) * f.height();
  float* v = reinterpret_cast<float*>(f.data());
  for (std::size_t i = 0; i < n; ++i) {
    if (!std::isfinite(v[i])) v[i] = 0.0f;
    if (log_scale) v[i] = std::log1p(std::max(v[i], 0.0f));
  }
  std::vector<float> sorted(v, v + n);
  const std::size_t lo_i = n / 100, hi_i = n - 1 - n / 100;
  std::nth_element(sorted.begin(), sorted.begin() + lo_i, sorted.end());
  const float lo = sorted[lo_i];
  std::nth_element(sorted.begin(), sorted.begin() + hi_i, sorted.end());
  const float hi = sorted[hi_i];
  const float scale = hi > lo ? 1.0f / (hi - lo) : 0.0f;
  for (std::size_t i = 0; i < n; ++i) v[i] = std::clamp((v[i] - lo) * scale, 0.0f, 1.0f);
  return f;
}

Image resize_image(const Image& image, int width, int height, Resample mode) {
  if (image.width() == width && image.height() == height) return image;
  const bool shrinking = width <= image.width() && height <= image.height();
  const int interpolation = mode == Resample::nearest ? cv::INTER_NEAREST
                            : shrinking               ? cv::INTER_AREA
                                                      : cv::INTER_LINEAR;
  cv::Mat out;
  cv::resize(detail::as_mat(image), out, cv::Size(width, height), 0, 0, interpolation);
  return detail::to_image(out);
}

Image draw_superpixel_boundaries(const Image& photo, const Image& labels) {
  if (labels.channels() != 1 || labels.type() != SampleType::u16)
    throw Error(ErrorKind::usage, "draw_superpixel_boundaries needs 1-channel u16 labels");
  const int w = labels.width(), h = labels.height();
  const Image small = convert(resize_image(photo, w, h, Resample::linear), SampleType::u8);
  Image rgb(w, h, 3, SampleType::u8);
  const int c = small.channels();
  for (int y = 0; y < h; ++y) {
    const std::uint16_t* l = labels.row<std::uint16_t>(y);
    const std::uint16_t* below = labels.row<std::uint16_t>(std::min(y + 1, h - 1));
    const std::uint8_t* s = small.row<std::uint8_t>(y);
    std::uint8_t* d = rgb.row<std::uint8_t>(y);
    for (int x = 0; x < w; ++x) {
      const bool edge = (x + 1 < w && l[x + 1] != l[x]) || below[x] != l[x];
      for (int k = 0; k < 3; ++k) d[3 * x + k] = s[c * x + (c >= 3 ? k : 0)];
      if (edge) {
        d[3 * x] = 255;
        d[3 * x + 1] = 230;
        d[3 * x + 2] = 0;
      }
    }
  }
  return rgb;
}

}  // namespace retarget
