// Bidirectional similarity by PatchMatch nearest-neighbour fields in both directions.
// PatchMatch rather than exact search: the evaluation runs over dozens of photos and five methods,
// and an exact search at 256 px costs minutes per pair on two cores; PatchMatch converges to
// near-exact fields in a few iterations, and its error only ever overestimates a distance.
#include "retarget/similarity.hpp"

#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>
#include <opencv2/imgproc.hpp>
#include <random>
#include <string>
#include <vector>

#include "cv_bridge.hpp"
#include "retarget/error.hpp"

namespace retarget {
namespace {

// Colour planes of an image as one contiguous float buffer, interleaved, values in [0,1].
struct Plane {
  int width = 0, height = 0, channels = 0;
  std::vector<float> data;
  const float* at(int x, int y) const {
    return data.data() + (static_cast<std::size_t>(y) * width + x) * channels;
  }
};

Plane to_plane(const Image& img, double scale) {
  // An f32 image is read where it is: the pipeline compares with its 24 MP photo (288 MB), on two
  // threads at once.
  Image converted;
  if (img.type() != SampleType::f32) converted = convert(img, SampleType::f32);
  cv::Mat m = detail::as_mat(img.type() == SampleType::f32 ? img : converted);
  // Alpha does not take part in the comparison.
  if (m.channels() == 4) cv::cvtColor(m, m, cv::COLOR_RGBA2RGB);
  if (m.channels() == 2) {
    std::vector<cv::Mat> ch;
    cv::split(m, ch);
    m = ch[0];
  }
  cv::Mat scaled;
  if (scale < 1.0) {
    const int w = std::max(1, static_cast<int>(std::lround(m.cols * scale)));
    const int h = std::max(1, static_cast<int>(std::lround(m.rows * scale)));
    cv::resize(m, scaled, cv::Size(w, h), 0, 0, cv::INTER_AREA);
  } else {
    scaled = m.clone();
  }
  Plane p;
  p.width = scaled.cols;
  p.height = scaled.rows;
  p.channels = scaled.channels();
  p.data.resize(static_cast<std::size_t>(p.width) * p.height * p.channels);
  for (int y = 0; y < p.height; ++y)
    std::copy_n(scaled.ptr<float>(y), static_cast<std::size_t>(p.width) * p.channels,
                p.data.data() + static_cast<std::size_t>(y) * p.width * p.channels);
  return p;
}

// Sum of squared differences between the patches at a (in A) and b (in B), given as top-left
// corners; stops early once it exceeds `bound` (the result is then only known to be > bound).
float patch_ssd(const Plane& A, int ax, int ay, const Plane& B, int bx, int by, int size, float bound) {
  const int row_len = size * A.channels;
  float sum = 0.0f;
  for (int dy = 0; dy < size; ++dy) {
    const float* a = A.at(ax, ay + dy);
    const float* b = B.at(bx, by + dy);
    for (int i = 0; i < row_len; ++i) {
      const float d = a[i] - b[i];
      sum += d * d;
    }
    if (sum > bound) return sum;
  }
  return sum;
}

// Per patch of A, the distance to its nearest patch of B (PatchMatch), as a mean squared difference
// per sample.
std::vector<float> nn_distances(const Plane& A, const Plane& B, const SimilarityOptions& o,
                                std::uint64_t seed) {
  const int s = o.patch_size;
  const int aw = A.width - s + 1, ah = A.height - s + 1;  // valid top-left corners
  const int bw = B.width - s + 1, bh = B.height - s + 1;
  const std::size_t n = static_cast<std::size_t>(aw) * ah;
  std::vector<int> nx(n), ny(n);
  std::vector<float> nd(n);
  std::mt19937_64 rng(seed);
  std::uniform_int_distribution<int> rx(0, bw - 1), ry(0, bh - 1);
  const float inf = std::numeric_limits<float>::infinity();
  for (int y = 0; y < ah; ++y)
    for (int x = 0; x < aw; ++x) {
      const std::size_t i = static_cast<std::size_t>(y) * aw + x;
      nx[i] = rx(rng);
      ny[i] = ry(rng);
      nd[i] = patch_ssd(A, x, y, B, nx[i], ny[i], s, inf);
    }
  auto try_match = [&](std::size_t i, int x, int y, int cx, int cy) {
    if (cx < 0 || cy < 0 || cx >= bw || cy >= bh) return;
    const float d = patch_ssd(A, x, y, B, cx, cy, s, nd[i]);
    if (d < nd[i]) {
      nd[i] = d;
      nx[i] = cx;
      ny[i] = cy;
    }
  };
  const int max_radius = std::max(bw, bh);
  for (int it = 0; it < o.iterations; ++it) {
    const bool forward = it % 2 == 0;
    const int step = forward ? 1 : -1;
    for (int yy = 0; yy < ah; ++yy) {
      const int y = forward ? yy : ah - 1 - yy;
      for (int xx = 0; xx < aw; ++xx) {
        const int x = forward ? xx : aw - 1 - xx;
        const std::size_t i = static_cast<std::size_t>(y) * aw + x;
        // Propagation: the neighbour's match, shifted by one.
        if (x - step >= 0 && x - step < aw) {
          const std::size_t j = i - step;
          try_match(i, x, y, nx[j] + step, ny[j]);
        }
        if (y - step >= 0 && y - step < ah) {
          const std::size_t j = i - static_cast<std::size_t>(step) * aw;
          try_match(i, x, y, nx[j], ny[j] + step);
        }
        // Random search around the current match with exponentially shrinking radius.
        for (int r = max_radius; r >= 1; r /= 2) {
          std::uniform_int_distribution<int> d(-r, r);
          try_match(i, x, y, nx[i] + d(rng), ny[i] + d(rng));
        }
      }
    }
  }
  const float per_sample = 1.0f / static_cast<float>(s * s * A.channels);
  for (float& d : nd) d *= per_sample;
  return nd;
}

double mean_of(const std::vector<float>& v) {
  double total = 0.0;
  for (float d : v) total += d;
  return total / static_cast<double>(v.size());
}

// Both images as planes at the evaluation scale, checked.
struct Planes {
  Plane source, output;
};

Planes checked_planes(const Image& source, const Image& output, const SimilarityOptions& o) {
  if (o.patch_size < 1 || o.patch_size % 2 == 0)
    throw Error(ErrorKind::usage, "patch size " + std::to_string(o.patch_size) + " must be odd and positive");
  if (source.empty() || output.empty())
    throw Error(ErrorKind::usage, "bidirectional similarity of an empty image");
  const bool grey_s = source.channels() <= 2, grey_o = output.channels() <= 2;
  if (grey_s != grey_o)
    throw Error(ErrorKind::usage, "bidirectional similarity needs both images grey or both colour");
  const double scale =
      std::min(1.0, static_cast<double>(o.max_side) / std::max(source.width(), source.height()));
  Planes p{to_plane(source, scale), to_plane(output, scale)};
  for (const Plane* q : {&p.source, &p.output})
    if (q->width < o.patch_size || q->height < o.patch_size)
      throw Error(ErrorKind::usage, "image of " + std::to_string(q->width) + "x" + std::to_string(q->height) +
                                        " px (after scaling) is smaller than a " +
                                        std::to_string(o.patch_size) + " px patch");
  return p;
}

}  // namespace

Similarity bidirectional_similarity(const Image& source, const Image& output, const SimilarityOptions& o) {
  const Planes p = checked_planes(source, output, o);
  Similarity sim;
  sim.coherence = mean_of(nn_distances(p.output, p.source, o, o.seed));
  sim.completeness = mean_of(nn_distances(p.source, p.output, o, o.seed + 1));
  return sim;
}

Coherence coherence(const Image& source, const Image& output, const SimilarityOptions& o) {
  const Planes p = checked_planes(source, output, o);
  std::vector<float> d = nn_distances(p.output, p.source, o, o.seed);
  Coherence c;
  c.mean = mean_of(d);
  const std::size_t worst = std::max<std::size_t>(1, d.size() / 100);
  std::nth_element(d.begin(), d.begin() + static_cast<std::ptrdiff_t>(worst), d.end(), std::greater<>());
  c.worst = mean_of(std::vector<float>(d.begin(), d.begin() + static_cast<std::ptrdiff_t>(worst)));
  return c;
}

}  // namespace retarget
