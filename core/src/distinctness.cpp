// Patch distinctness: every grid patch's distance to its most similar patch outside an exclusion
// disc, by exhaustive search over a grid of candidates in a PCA space of the patches.
#include "retarget/distinctness.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include "cv_bridge.hpp"
#include "dominant_colours.hpp"
#include "retarget/error.hpp"

namespace retarget {
namespace {

constexpr int kMaxDimensions = 12;  // features are padded to this: a fixed-length inner loop
using Feature = std::array<float, kMaxDimensions>;

void check(const Image& photo, const DistinctnessOptions& o) {
  if (photo.empty()) throw Error(ErrorKind::usage, "patch_distinctness: the photo is empty");
  if (o.max_side < 16 || o.max_side > 1024 || o.patch < 3 || o.patch > 31 || o.patch % 2 == 0 ||
      o.dimensions < 1 || o.dimensions > kMaxDimensions || o.stride < 1 || o.stride > 8 ||
      !std::isfinite(o.exclusion) || o.exclusion <= 0.0f || o.exclusion > 0.5f)
    throw Error(ErrorKind::usage, "patch_distinctness: an option is out of range");
}

// Squared distances of q to the candidates [begin, end): returns the smallest, and lowers each
// candidate's own nearest so far (`theirs`, aligned with begin) where q is nearer to it.
float nearest_both_ways(const Feature& q, const Feature* begin, const Feature* end, float* theirs) {
  float best = std::numeric_limits<float>::infinity();
  for (const Feature* c = begin; c < end; ++c, ++theirs) {
    float s = 0.0f;
    for (int d = 0; d < kMaxDimensions; ++d) {
      const float diff = q[d] - (*c)[d];
      s += diff * diff;
    }
    best = std::min(best, s);
    *theirs = std::min(*theirs, s);
  }
  return best;
}

}  // namespace

Image patch_distinctness(const Image& photo, const DistinctnessOptions& o, const JobControl& job) {
  check(photo, o);
  const Image lab_full = detail::to_lab(photo);
  const double k = std::min(1.0, static_cast<double>(o.max_side) / std::max(photo.width(), photo.height()));
  const int w = std::max(o.patch, static_cast<int>(std::lround(photo.width() * k)));
  const int h = std::max(o.patch, static_cast<int>(std::lround(photo.height() * k)));
  cv::Mat lab;
  cv::resize(detail::as_mat(lab_full), lab, cv::Size(w, h), 0, 0, cv::INTER_AREA);
  const int r = o.patch / 2;
  cv::Mat padded;
  cv::copyMakeBorder(lab, padded, r, r, r, r, cv::BORDER_REFLECT);

  // Every patch on the grid as one row of CIELAB values.
  const int gw = (w + o.stride - 1) / o.stride, gh = (h + o.stride - 1) / o.stride, n = gw * gh;
  const int len = o.patch * o.patch * 3;
  cv::Mat patches(n, len, CV_32F);
  for (int gy = 0; gy < gh; ++gy)
    for (int gx = 0; gx < gw; ++gx) {
      float* dst = patches.ptr<float>(gy * gw + gx);
      for (int dy = 0; dy < o.patch; ++dy) {
        const float* src = padded.ptr<float>(gy * o.stride + dy) + 3 * gx * o.stride;
        std::copy(src, src + 3 * o.patch, dst + 3 * o.patch * dy);
      }
    }
  job.check_cancel();

  // The principal components from a sample of at most 2048 patches: distances in this space are
  // the patches' distances less what the dropped components hold.
  const int step = std::max(1, n / 2048);
  cv::Mat sample;
  for (int i = 0; i < n; i += step) sample.push_back(patches.row(i));
  const int dims = std::min({o.dimensions, sample.rows, len});
  const cv::PCA pca(sample, cv::noArray(), cv::PCA::DATA_AS_ROW, dims);
  const cv::Mat projected = pca.project(patches);
  std::vector<Feature> features(static_cast<std::size_t>(n));
  for (int i = 0; i < n; ++i) {
    Feature& f = features[static_cast<std::size_t>(i)];
    f.fill(0.0f);
    for (int d = 0; d < projected.cols; ++d) f[d] = projected.at<float>(i, d);
  }

  // Candidates in a grid row closer than the exclusion radius are skipped in one span per row.
  // Distances are symmetric: each pair is computed once, from its site that comes first in
  // row-major order, and lowers both sites' nearest. Blocks of interleaved rows (equal shares of
  // the pairs) keep minima of their own, merged at the end.
  const double radius = o.exclusion * std::min(w, h);
  constexpr float kNone = std::numeric_limits<float>::infinity();
  const int blocks = std::min(gh, 2 * std::max(1, cv::getNumThreads()));
  std::vector<std::vector<float>> nearest(static_cast<std::size_t>(blocks),
                                          std::vector<float>(static_cast<std::size_t>(n), kNone));
  cv::parallel_for_(cv::Range(0, blocks), [&](const cv::Range& range) {
    for (int b = range.start; b < range.end; ++b) {
      float* best = nearest[static_cast<std::size_t>(b)].data();
      for (int gy = b; gy < gh; gy += blocks) {
        if (job.stop_requested()) return;  // rethrown as Error(cancelled) below
        for (int gx = 0; gx < gw; ++gx) {
          const std::size_t i = static_cast<std::size_t>(gy) * gw + gx;
          const Feature& q = features[i];
          float mine = kNone;
          for (int cy = gy; cy < gh; ++cy) {
            const std::size_t first = static_cast<std::size_t>(cy) * gw;
            const Feature* row = features.data() + first;
            float* theirs = best + first;
            const double dy = static_cast<double>(cy - gy) * o.stride;
            if (dy >= radius) {
              mine = std::min(mine, nearest_both_ways(q, row, row + gw, theirs));
              continue;
            }
            const double half = std::sqrt(radius * radius - dy * dy) / o.stride;  // in grid steps
            const int lo = gx - static_cast<int>(std::ceil(half)) + 1;            // first excluded
            const int hi = gx + static_cast<int>(std::ceil(half));                // first after them
            // In the query's own row only the later sites: the earlier ones paired with it already.
            if (cy > gy && lo > 0)
              mine = std::min(mine, nearest_both_ways(q, row, row + std::min(lo, gw), theirs));
            if (hi < gw) {
              const int from = std::max(hi, 0);
              mine = std::min(mine, nearest_both_ways(q, row + from, row + gw, theirs + from));
            }
          }
          best[i] = std::min(best[i], mine);
        }
      }
    }
  });
  job.check_cancel();

  cv::Mat grid(gh, gw, CV_32F);
  const float norm = 1.0f / static_cast<float>(o.patch * o.patch);
  for (int gy = 0; gy < gh; ++gy)
    for (int gx = 0; gx < gw; ++gx) {
      const std::size_t i = static_cast<std::size_t>(gy) * gw + gx;
      float d2 = kNone;
      for (const std::vector<float>& block : nearest) d2 = std::min(d2, block[i]);
      // A photo too small for any candidate outside the disc has nothing distinct in it.
      grid.at<float>(gy, gx) = std::isfinite(d2) ? std::sqrt(d2 * norm) : 0.0f;
    }

  Image out(photo.width(), photo.height(), 1, SampleType::f32);
  cv::Mat full = detail::as_mat(out);
  cv::resize(grid, full, full.size(), 0, 0, cv::INTER_LINEAR);
  return out;
}

}  // namespace retarget
