// The dominant colour descriptor: a k-means palette in CIELAB, per-colour percentages and the
// MPEG-7 style distance between two sets of percentages over that palette.
#include "dominant_colours.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <opencv2/imgproc.hpp>
#include <random>

#include "cv_bridge.hpp"
#include "lab_conversion.hpp"
#include "retarget/error.hpp"

namespace retarget::detail {
namespace {

float distance2(const float* a, const std::array<float, 3>& b) {
  const float d0 = a[0] - b[0], d1 = a[1] - b[1], d2 = a[2] - b[2];
  return d0 * d0 + d1 * d1 + d2 * d2;
}

int nearest(const float* p, const std::vector<std::array<float, 3>>& centres) {
  int best = 0;
  float bd = std::numeric_limits<float>::infinity();
  for (int k = 0; k < static_cast<int>(centres.size()); ++k) {
    const float d = distance2(p, centres[k]);
    if (d < bd) bd = d, best = k;
  }
  return best;
}

// A uniform double in [0,1) from the generator's bits, the same on every platform (the standard
// distributions are not specified bit for bit).
double unit(std::mt19937_64& rng) {
  return static_cast<double>(rng() >> 11) * 0x1.0p-53;
}

}  // namespace

Image to_lab(const Image& image) {
  if (image.empty()) throw Error(ErrorKind::usage, "to_lab: the image is empty");
  const cv::Mat src = as_mat(image);
  const double scale = image.type() == SampleType::u8    ? 1.0 / 255.0
                       : image.type() == SampleType::u16 ? 1.0 / 65535.0
                                                         : 1.0;
  Image out(image.width(), image.height(), 3, SampleType::f32);
  cv::Mat lab = as_mat(out);
  // Bands of rows through small buffers: whole-image temporaries cost more in page faults than
  // the conversion itself.
  cv::parallel_for_(cv::Range(0, (image.height() + 15) / 16), [&](const cv::Range& r) {
    cv::Mat f, rgb;
    for (int band = r.start; band < r.end; ++band) {
      const cv::Range rows(band * 16, std::min(image.height(), band * 16 + 16));
      src.rowRange(rows).convertTo(f, CV_MAKETYPE(CV_32F, image.channels()), scale);
      switch (image.channels()) {
        case 1: cv::cvtColor(f, rgb, cv::COLOR_GRAY2RGB); break;
        case 2: {
          cv::Mat grey;
          cv::extractChannel(f, grey, 0);
          cv::cvtColor(grey, rgb, cv::COLOR_GRAY2RGB);
          break;
        }
        case 3: rgb = f; break;
        default: cv::cvtColor(f, rgb, cv::COLOR_RGBA2RGB); break;
      }
      cv::patchNaNs(rgb, 0.0);
      cv::min(cv::max(rgb, 0.0), 1.0, rgb);  // the MatExpr forms clamp every channel
      cv::Mat dst = lab.rowRange(rows);
      rgb_to_lab(rgb, dst);
    }
  });
  return out;
}

Palette dominant_colours(const Image& lab, int count, const JobControl& job) {
  if (lab.empty() || lab.channels() != 3 || lab.type() != SampleType::f32)
    throw Error(ErrorKind::usage, "dominant_colours: expects a 3-channel f32 Lab image");
  if (count < 1 || count > 255)
    throw Error(ErrorKind::usage,
                "dominant colour count " + std::to_string(count) + " is out of range 1..255");
  // Every pixel takes part up to ~64K of them; beyond that a regular subsample does as well.
  const std::size_t total = static_cast<std::size_t>(lab.width()) * lab.height();
  const std::size_t step = std::max<std::size_t>(1, total / 65536);
  std::vector<const float*> points;
  points.reserve(total / step + 1);
  const float* base = lab.row<float>(0);
  for (std::size_t i = 0; i < total; i += step) points.push_back(base + 3 * i);
  const std::size_t n = points.size();

  // k-means++ seeding: each new centre is drawn with probability proportional to its squared
  // distance from the centres so far.
  std::mt19937_64 rng(0x5eed'd0c0'1ab5ULL);
  std::vector<std::array<float, 3>> centres;
  const float* first = points[static_cast<std::size_t>(unit(rng) * static_cast<double>(n))];
  centres.push_back({first[0], first[1], first[2]});
  std::vector<double> d2(n);
  for (std::size_t i = 0; i < n; ++i) d2[i] = distance2(points[i], centres[0]);
  while (static_cast<int>(centres.size()) < count) {
    double sum = 0.0;
    for (double d : d2) sum += d;
    if (!(sum > 0.0)) break;  // no pixel differs from the centres: the image has fewer colours
    double target = unit(rng) * sum;
    std::size_t pick = n - 1;
    for (std::size_t i = 0; i < n; ++i) {
      target -= d2[i];
      if (target < 0.0) {
        pick = i;
        break;
      }
    }
    centres.push_back({points[pick][0], points[pick][1], points[pick][2]});
    for (std::size_t i = 0; i < n; ++i)
      d2[i] = std::min(d2[i], static_cast<double>(distance2(points[i], centres.back())));
  }

  // Lloyd iterations.
  std::vector<int> label(n, -1);
  for (int iter = 0; iter < 30; ++iter) {
    job.check_cancel();
    bool changed = false;
    std::vector<std::array<double, 3>> sums(centres.size(), {0.0, 0.0, 0.0});
    std::vector<std::size_t> counts(centres.size(), 0);
    for (std::size_t i = 0; i < n; ++i) {
      const int k = nearest(points[i], centres);
      changed |= k != label[i];
      label[i] = k;
      for (int c = 0; c < 3; ++c) sums[k][c] += points[i][c];
      ++counts[k];
    }
    if (!changed) break;
    for (std::size_t k = 0; k < centres.size(); ++k)
      if (counts[k] > 0)  // an empty cluster keeps its centre
        for (int c = 0; c < 3; ++c)
          centres[k][c] = static_cast<float>(sums[k][c] / static_cast<double>(counts[k]));
  }

  Palette palette;
  palette.lab = centres;
  const int k = palette.size();
  const double d_max = 1.2 * kDcdThreshold;
  palette.similarity.assign(static_cast<std::size_t>(k) * k, 0.0);
  for (int i = 0; i < k; ++i)
    for (int j = 0; j < k; ++j) {
      const double d = std::sqrt(static_cast<double>(distance2(centres[i].data(), centres[j])));
      palette.similarity[static_cast<std::size_t>(i) * k + j] = d <= kDcdThreshold ? 1.0 - d / d_max : 0.0;
    }
  return palette;
}

Image palette_labels(const Image& lab, const Palette& palette) {
  Image out(lab.width(), lab.height(), 1, SampleType::u8);
  for (int y = 0; y < lab.height(); ++y) {
    const float* p = lab.row<float>(y);
    std::uint8_t* o = out.row<std::uint8_t>(y);
    for (int x = 0; x < lab.width(); ++x) o[x] = static_cast<std::uint8_t>(nearest(p + 3 * x, palette.lab));
  }
  return out;
}

std::vector<double> colour_histogram(const Image& labels, int palette_size) {
  std::vector<double> h(palette_size, 0.0);
  for (int y = 0; y < labels.height(); ++y) {
    const std::uint8_t* l = labels.row<std::uint8_t>(y);
    for (int x = 0; x < labels.width(); ++x) h[l[x]] += 1.0;
  }
  return h;
}

double dcd_distance(const std::vector<double>& p, const std::vector<double>& q, const Palette& palette) {
  const int k = palette.size();
  double sp = 0.0, sq = 0.0;
  for (int i = 0; i < k; ++i) sp += p[i], sq += q[i];
  if (!(sp > 0.0) || !(sq > 0.0)) return 0.0;
  std::vector<double> d(k);
  for (int i = 0; i < k; ++i) d[i] = p[i] / sp - q[i] / sq;
  double s = 0.0;
  for (int i = 0; i < k; ++i)
    for (int j = 0; j < k; ++j) s += d[i] * palette.similarity[static_cast<std::size_t>(i) * k + j] * d[j];
  return std::sqrt(std::max(s, 0.0));  // A need not be positive definite: clamp rounding below 0
}

}  // namespace retarget::detail
