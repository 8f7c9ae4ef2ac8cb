// Deterministic parallel sums: body(first, last) runs over fixed bands of [0, count) on OpenCV's
// thread pool and the bands' partial sums are added in band order, so the result is the same bits
// whatever the thread count or scheduling. Used by the smoothing's solver and the synthesis'
// energies.
#pragma once

#include <algorithm>
#include <array>
#include <cstddef>
#include <opencv2/core.hpp>
#include <vector>

namespace retarget::detail {

template <std::size_t N, class Body>
std::array<double, N> band_sums(std::size_t count, std::size_t band, const Body& body) {
  const std::size_t bands = (count + band - 1) / band;
  std::vector<std::array<double, N>> partial(bands, std::array<double, N>{});
  cv::parallel_for_(cv::Range(0, static_cast<int>(bands)), [&](const cv::Range& r) {
    for (int b = r.start; b < r.end; ++b) {
      const std::size_t first = static_cast<std::size_t>(b) * band;
      partial[b] = body(first, std::min(count, first + band));
    }
  });
  std::array<double, N> total{};
  for (const auto& p : partial)
    for (std::size_t k = 0; k < N; ++k) total[k] += p[k];
  return total;
}

}  // namespace retarget::detail
