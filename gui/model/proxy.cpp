// The proxy photo and the mapping of strokes and sizes onto it (see proxy.hpp).
#include "proxy.hpp"

#include <algorithm>
#include <cmath>

#include "retarget/visualize.hpp"

namespace studio {

double proxy_scale(int width, int height, int max_side) {
  const int side = std::max(width, height);
  return side <= max_side ? 1.0 : static_cast<double>(max_side) / side;
}

int to_proxy(int length, double scale) {
  return std::max(1, static_cast<int>(std::lround(length * scale)));
}

retarget::Photo make_proxy(const retarget::Photo& photo, double scale) {
  retarget::Photo proxy = photo;
  if (scale >= 1.0) return proxy;
  proxy.pixels = retarget::resize_image(photo.pixels, to_proxy(photo.pixels.width(), scale),
                                        to_proxy(photo.pixels.height(), scale),
                                        retarget::Resample::linear);  // area-averaged when shrinking
  return proxy;
}

std::vector<retarget::Stroke> to_proxy(std::vector<retarget::Stroke> strokes, double scale) {
  if (scale >= 1.0) return strokes;
  const auto s = static_cast<float>(scale);
  for (retarget::Stroke& st : strokes) {
    st.radius *= s;
    for (retarget::StrokePoint& p : st.points) {
      p.x = (p.x + 0.5f) * s - 0.5f;
      p.y = (p.y + 0.5f) * s - 0.5f;
    }
  }
  return strokes;
}

int next_sketch_side(int side, double mean_ms, int max_side) {
  if (mean_ms < 25.0) return std::min(max_side, side * 3 / 2);
  if (mean_ms > 60.0) return std::max(kSketchMaxSide, side * 2 / 3);
  return side;
}

}  // namespace studio
