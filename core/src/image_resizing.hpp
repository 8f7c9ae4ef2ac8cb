// Private to core: resizing an Image with OpenCV, and the reduced copies of masks and lengths that
// the stages working on a smaller copy (the analysis, the plan's search, the editor's sketch) make.
// Only cv::resize into a buffer of the final size: the standalone cuda/ build compiles this with
// the stand-in of tests/cuda/support/opencv2.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <opencv2/imgproc.hpp>

#include "cv_bridge.hpp"

namespace retarget::detail {

// The image at w x h by cv::resize with `interpolation`; a copy when it has that size already.
inline Image resized(const Image& src, int w, int h, int interpolation) {
  if (src.width() == w && src.height() == h) return src;
  Image out(w, h, src.channels(), src.type());
  cv::Mat dst = as_mat(out);
  cv::resize(as_mat(src), dst, cv::Size(w, h), 0, 0, interpolation);
  return out;
}

// A 0/255 mask area-reduced to w x h, set where the covered share is at least at_least/255: 1 for
// what must stay whole (set where any covered pixel was), 128 for half or more. Empty stays empty.
inline Image reduced_mask(const Image& mask, int w, int h, int at_least) {
  if (mask.empty()) return mask;
  Image out = resized(mask, w, h, cv::INTER_AREA);
  for (int y = 0; y < h; ++y) {
    std::uint8_t* m = out.row<std::uint8_t>(y);
    for (int x = 0; x < w; ++x) m[x] = m[x] >= at_least ? 255 : 0;
  }
  return out;
}

// A length t of an image s long, at the scale of a copy ss long: rounded, within 1..4 ss (the
// targets the plan accepts).
inline int reduced_length(int t, int s, int ss) {
  return std::clamp(static_cast<int>(std::lround(static_cast<double>(t) * ss / s)), 1, 4 * ss);
}

}  // namespace retarget::detail
