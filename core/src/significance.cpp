// The gradient-magnitude significance map (the stand-in until the saliency stage lands) and the
// conversion of user-supplied 8-bit maps.
#include "retarget/significance.hpp"

#include <algorithm>
#include <cstdint>
#include <opencv2/imgproc.hpp>
#include <string>
#include <vector>

#include "cv_bridge.hpp"
#include "retarget/error.hpp"

namespace retarget {

Image gradient_significance(const Image& photo) {
  if (photo.empty()) throw Error(ErrorKind::usage, "gradient_significance: the image is empty");
  const double unit = photo.type() == SampleType::u8    ? 1.0 / 255.0
                      : photo.type() == SampleType::u16 ? 1.0 / 65535.0
                                                        : 1.0;
  cv::Mat f;
  detail::as_mat(photo).convertTo(f, CV_MAKETYPE(CV_32F, photo.channels()), unit);
  cv::Mat grey;
  switch (photo.channels()) {
    case 1: grey = f; break;
    case 2: cv::extractChannel(f, grey, 0); break;  // grey + alpha: alpha is not content
    case 3: cv::cvtColor(f, grey, cv::COLOR_RGB2GRAY); break;
    default: cv::cvtColor(f, grey, cv::COLOR_RGBA2GRAY); break;
  }
  cv::patchNaNs(grey, 0.0);
  cv::Mat dx, dy, magnitude;
  cv::Sobel(grey, dx, CV_32F, 1, 0, 3, 1.0, 0.0, cv::BORDER_REPLICATE);
  cv::Sobel(grey, dy, CV_32F, 0, 1, 3, 1.0, 0.0, cv::BORDER_REPLICATE);
  cv::magnitude(dx, dy, magnitude);

  // The 99th percentile, not the maximum, sets the scale, so a few very strong edges do not make
  // everything else look unimportant. When that percentile is flat the maximum takes over; when
  // even that is below a 16-bit step (Sobel's rounding noise on a flat image) everything is flat.
  std::vector<float> values(magnitude.begin<float>(), magnitude.end<float>());
  const std::size_t k = std::min(values.size() - 1, values.size() * 99 / 100);
  std::nth_element(values.begin(), values.begin() + k, values.end());
  float scale = values[k];
  constexpr float kFlat = 1e-6f;  // a one-level step of a 16-bit image gives 4/65535 = 6e-5
  if (!(scale > kFlat)) scale = *std::max_element(values.begin(), values.end());
  if (!(scale > kFlat)) scale = 0.0f;

  Image out(photo.width(), photo.height(), 1, SampleType::f32);
  constexpr float lo = 1.0f / 255.0f, hi = 254.0f / 255.0f;  // 0 and 1 are reserved (discard/protect)
  for (int y = 0; y < out.height(); ++y) {
    const float* m = magnitude.ptr<float>(y);
    float* o = out.row<float>(y);
    for (int x = 0; x < out.width(); ++x) o[x] = scale > 0.0f ? std::clamp(m[x] / scale, lo, hi) : lo;
  }
  return out;
}

Image significance_from_map(const Image& map8) {
  if (map8.empty() || map8.channels() != 1 || map8.type() != SampleType::u8)
    throw Error(ErrorKind::usage, "significance_from_map: the map must be a 1-channel 8-bit image");
  Image out(map8.width(), map8.height(), 1, SampleType::f32);
  for (int y = 0; y < out.height(); ++y) {
    const std::uint8_t* m = map8.row<std::uint8_t>(y);
    float* o = out.row<float>(y);
    // v / 255 in float is exact at 0 and 255, so the reserved values keep their meaning.
    for (int x = 0; x < out.width(); ++x) o[x] = static_cast<float>(m[x]) / 255.0f;
  }
  return out;
}

}  // namespace retarget
