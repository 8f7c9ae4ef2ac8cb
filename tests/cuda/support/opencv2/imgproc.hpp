// Test-only stand-in for cv::resize (see core.hpp beside this file).
#pragma once

#include <algorithm>
#include <cmath>
#include <vector>

#include "opencv2/core.hpp"

namespace cv {

enum InterpolationFlags { INTER_LINEAR = 1, INTER_AREA = 3 };

namespace shim {

inline double load(const Mat& m, int x, int y, int c) {
  const unsigned char* row = m.data + y * m.step;
  const int i = x * m.channels() + c;
  switch (m.depth()) {
    case CV_8U: return row[i];
    case CV_16U: return reinterpret_cast<const std::uint16_t*>(row)[i];
    default: return reinterpret_cast<const float*>(row)[i];
  }
}

inline void store(Mat& m, int x, int y, int c, double v) {
  unsigned char* row = m.data + y * m.step;
  const int i = x * m.channels() + c;
  switch (m.depth()) {
    case CV_8U: row[i] = static_cast<unsigned char>(std::clamp(std::lround(v), 0l, 255l)); break;
    case CV_16U:
      reinterpret_cast<std::uint16_t*>(row)[i] =
          static_cast<std::uint16_t>(std::clamp(std::lround(v), 0l, 65535l));
      break;
    default: reinterpret_cast<float*>(row)[i] = static_cast<float>(v);
  }
}

// Weights of the source pixels covering each destination pixel under exact area averaging (or
// linear interpolation with half-pixel centres when enlarging).
struct Tap {
  int index;
  double weight;
};
inline std::vector<std::vector<Tap>> taps(int src, int dst, bool area) {
  std::vector<std::vector<Tap>> out(dst);
  const double scale = static_cast<double>(src) / dst;
  for (int i = 0; i < dst; ++i) {
    if (area && scale >= 1.0) {
      const double a = i * scale, b = (i + 1) * scale;
      for (int s = static_cast<int>(std::floor(a)); s < std::min(src, static_cast<int>(std::ceil(b))); ++s) {
        const double w = std::min<double>(b, s + 1) - std::max<double>(a, s);
        if (w > 1e-12) out[i].push_back({s, w / scale});
      }
    } else {
      const double f = (i + 0.5) * scale - 0.5;
      int s0 = static_cast<int>(std::floor(f));
      double t = f - s0;
      if (s0 < 0) s0 = 0, t = 0;
      if (s0 >= src - 1) s0 = src - 1, t = 0;
      out[i].push_back({s0, 1.0 - t});
      if (t > 0) out[i].push_back({s0 + 1, t});
    }
  }
  return out;
}

}  // namespace shim

inline void resize(const Mat& src, Mat& dst, Size size, double = 0, double = 0,
                   int interpolation = INTER_LINEAR) {
  const bool area = interpolation == INTER_AREA;
  const auto tx = shim::taps(src.cols, size.width, area), ty = shim::taps(src.rows, size.height, area);
  const int cn = src.channels();
  std::vector<double> tmp(static_cast<std::size_t>(src.rows) * size.width * cn);
  for (int y = 0; y < src.rows; ++y)
    for (int x = 0; x < size.width; ++x)
      for (int c = 0; c < cn; ++c) {
        double s = 0;
        for (const auto& t : tx[x]) s += t.weight * shim::load(src, t.index, y, c);
        tmp[(static_cast<std::size_t>(y) * size.width + x) * cn + c] = s;
      }
  for (int y = 0; y < size.height; ++y)
    for (int x = 0; x < size.width; ++x)
      for (int c = 0; c < cn; ++c) {
        double s = 0;
        for (const auto& t : ty[y])
          s += t.weight * tmp[(static_cast<std::size_t>(t.index) * size.width + x) * cn + c];
        shim::store(dst, x, y, c, s);
      }
}

}  // namespace cv
