// Thin structures: a side-contrast map (how much each pixel differs from both of its sides),
// searched for long runs along a few directions near vertical and, on the transposed photo, near
// horizontal. Each direction is a shear that makes it vertical, so a run is a column.
#include "retarget/thin_structures.hpp"

#include <algorithm>
#include <cmath>
#include <opencv2/imgproc.hpp>

#include "components.hpp"
#include "cv_bridge.hpp"
#include "dominant_colours.hpp"
#include "retarget/error.hpp"

namespace retarget {
namespace {

void check(const Image& photo, const ThinStructureOptions& o) {
  if (photo.empty()) throw Error(ErrorKind::usage, "thin_structures: the photo is empty");
  const auto in = [](float v, float lo, float hi) { return std::isfinite(v) && v >= lo && v <= hi; };
  if (o.max_offset < 1 || o.max_offset > 16 || !in(o.min_contrast, 0.0f, 1000.0f) ||
      !in(o.contrast_ratio, 0.0f, 100.0f) || !in(o.texture_ratio, 0.0f, 100.0f) ||
      !in(o.max_angle, 0.0f, 45.0f) || o.angles < 1 || o.angles > 31 || !in(o.window, 0.0f, 1.0f) ||
      !in(o.min_fill, 0.0f, 1.0f) || !in(o.min_length, 0.0f, 1.0f) || !in(o.max_length, o.min_length, 1.0f) ||
      !in(o.max_width, 1.0f, 1000.0f) || o.max_count < 1 || !in(o.attach, 0.0f, 0.5f))
    throw Error(ErrorKind::usage, "thin_structures: an option is out of range");
}

// For every pixel of a CIELAB image, the largest over offsets d = 1..max_offset of the smaller of
// its distances to the pixels d to the left and d to the right: high on a vertical line narrower
// than 2 * max_offset, low on flat ground and on edges (one side matches).
cv::Mat side_contrast(const cv::Mat& lab, int max_offset) {
  cv::Mat out(lab.size(), CV_32F);
  const auto squared = [](const float* a, const float* b) {
    const float d0 = a[0] - b[0], d1 = a[1] - b[1], d2 = a[2] - b[2];
    return d0 * d0 + d1 * d1 + d2 * d2;
  };
  cv::parallel_for_(cv::Range(0, lab.rows), [&](const cv::Range& r) {
    for (int y = r.start; y < r.end; ++y) {
      const float* p = lab.ptr<float>(y);
      float* o = out.ptr<float>(y);
      const int last = lab.cols - 1;
      for (int x = 0; x < lab.cols; ++x) {
        float best = 0.0f;  // squared distances until the end: the order is the same
        for (int d = 1; d <= max_offset; ++d) {
          const float* c = p + 3 * x;
          const float left = squared(c, p + 3 * std::max(0, x - d));
          const float right = squared(c, p + 3 * std::min(last, x + d));
          best = std::max(best, std::min(left, right));
        }
        o[x] = std::sqrt(best);
      }
    }
  });
  return out;
}

// The q-quantile of non-empty values (reordered).
float percentile(std::vector<float> v, double q) {
  auto at = v.begin() + static_cast<std::ptrdiff_t>(q * static_cast<double>(v.size() - 1));
  std::nth_element(v.begin(), at, v.end());
  return *at;
}

// The accepted vertical runs of a sheared side-contrast mask `differs` (u8 0/255).
cv::Mat vertical_runs(const cv::Mat& differs, int window, const ThinStructureOptions& o, int extent) {
  cv::Mat fill, on;
  cv::boxFilter(differs, fill, CV_32F, cv::Size(1, window), cv::Point(-1, -1), true, cv::BORDER_CONSTANT);
  cv::Mat centres = fill >= 255.0f * o.min_fill;
  // A window that passes marks all of itself; the structure is its differing pixels.
  cv::dilate(centres, on, cv::Mat::ones(window, 1, CV_8U));
  on &= differs;
  // Bridges short gaps along the run: where a crossbar or a band of the background's colour
  // interrupts it.
  const int gap = std::max(3, window / 3) | 1;
  cv::morphologyEx(on, on, cv::MORPH_CLOSE, cv::Mat::ones(gap, 1, CV_8U));
  cv::Mat labels, stats, centroids;
  const int n = cv::connectedComponentsWithStats(on, labels, stats, centroids, 8, CV_32S);
  cv::Mat runs = cv::Mat::zeros(on.size(), CV_8U);
  for (int i = 1; i < n; ++i) {
    const cv::Rect box = detail::component_box(stats, i);
    const double area = stats.at<int>(i, cv::CC_STAT_AREA);
    if (box.height < o.min_length * extent || box.height > o.max_length * extent) continue;
    if (area / box.height > o.max_width) continue;
    runs(box).setTo(255, labels(box) == i);
  }
  return runs;
}

// The structures within max_angle of vertical in a CIELAB image, as a u8 0/255 mask; the image's
// side contrast in `upright` and the pixels that differ from their sides (u8 0/255) in
// `differs_out`.
cv::Mat near_vertical(const cv::Mat& lab, const ThinStructureOptions& o, cv::Mat& upright,
                      cv::Mat& differs_out) {
  const int w = lab.cols, h = lab.rows;
  upright = side_contrast(lab, o.max_offset);
  const float threshold = std::max(
      o.min_contrast,
      o.contrast_ratio * percentile(std::vector<float>(upright.begin<float>(), upright.end<float>()), 0.95));
  differs_out = upright >= threshold;
  const int window = std::max(5, static_cast<int>(std::lround(o.window * h)));
  cv::Mat found = cv::Mat::zeros(h, w, CV_8U);
  for (int k = 0; k < o.angles; ++k) {
    const double angle = o.angles == 1 ? 0.0 : o.max_angle * (2.0 * k / (o.angles - 1) - 1.0);
    const double t = std::tan(angle * CV_PI / 180.0);
    if (std::abs(t) < 1e-9) {
      found |= vertical_runs(differs_out, window, o, h);
      continue;
    }
    // x' = x + t * y (+ offset to stay non-negative): the direction (-t, 1) becomes vertical.
    const double offset = -std::min(0.0, t * (h - 1));
    const cv::Matx23d shear(1, t, offset, 0, 1, 0);
    const int sheared_w = static_cast<int>(std::ceil(w + std::abs(t) * (h - 1)));
    cv::Mat sheared;
    cv::warpAffine(lab, sheared, shear, cv::Size(sheared_w, h), cv::INTER_LINEAR, cv::BORDER_REPLICATE);
    const cv::Mat differs = side_contrast(sheared, o.max_offset) >= threshold;
    cv::Mat back, inverse;
    cv::invertAffineTransform(shear, inverse);
    cv::warpAffine(vertical_runs(differs, window, o, h), back, inverse, cv::Size(w, h), cv::INTER_NEAREST,
                   cv::BORDER_CONSTANT, 0);
    found |= back;
  }
  cv::morphologyEx(found, found, cv::MORPH_CLOSE, cv::Mat::ones(3, 3, CV_8U));
  cv::Mat labels;
  // Many structures in one direction are a texture of lines.
  if (cv::connectedComponents(found, labels, 8, CV_32S) - 1 > o.max_count) found.setTo(0);
  return found;
}

}  // namespace

Image thin_structures(const Image& photo, const Image& tmask, const ThinStructureOptions& o,
                      std::vector<float>* strength, Image* labels_out) {
  check(photo, o);
  if (!tmask.empty() && (tmask.width() != photo.width() || tmask.height() != photo.height() ||
                         tmask.channels() != 1 || tmask.type() != SampleType::u8))
    throw Error(ErrorKind::usage, "thin_structures: the T-mask must be 1-channel u8 of the photo's size");
  const Image lab_image = detail::to_lab(photo);  // as_mat only views: the image must outlive it
  const cv::Mat lab = detail::as_mat(lab_image);
  const int w = lab.cols, h = lab.rows;
  cv::Mat side_v, side_h, differs_v, differs_h;
  const cv::Mat vertical = near_vertical(lab, o, side_v, differs_v);
  const cv::Mat horizontal = near_vertical(lab.t(), o, side_h, differs_h).t();
  const cv::Mat lines = vertical | horizontal;

  // Each structure with what belongs to it: the differing pixels connected to it within the
  // attach distance of it (of it alone: texture between two structures must not join them).
  const int reach = std::max(1, static_cast<int>(std::lround(o.attach * std::min(w, h))));
  const cv::Mat differs = differs_v | differs_h.t() | lines;
  const cv::Mat side = cv::max(side_v, side_h.t());
  // Inside a texture, a structure stands out from the texture's own lines, not just the photo's.
  const cv::Mat t = tmask.empty() ? cv::Mat() : detail::as_mat(tmask) != 0;
  float texture_busiest = 0.0f;
  if (!t.empty() && cv::countNonZero(t) > 0) {
    std::vector<float> v;
    for (int y = 0; y < h; ++y)
      for (int x = 0; x < w; ++x)
        if (t.at<std::uint8_t>(y, x)) v.push_back(side.at<float>(y, x));
    texture_busiest = percentile(std::move(v), 0.95);
  }
  cv::Mat line_labels, stats, centroids;
  const int n = cv::connectedComponentsWithStats(lines, line_labels, stats, centroids, 8, CV_32S);
  Image out(w, h, 1, SampleType::u8);
  cv::Mat result = detail::as_mat(out);
  cv::Mat labels_all = cv::Mat::zeros(h, w, CV_16U);
  std::vector<double> contrast;
  for (int i = 1; i < n && contrast.size() < 65535; ++i) {
    const cv::Rect box = detail::component_box(stats, i);
    const cv::Rect around = detail::grown_box(box, reach, lines.size());
    const cv::Mat line = line_labels(around) == i;
    cv::Mat near, near_labels;
    cv::dilate(line, near, cv::Mat::ones(2 * reach + 1, 2 * reach + 1, CV_8U));  // separable: fast
    near &= differs(around);
    near &= labels_all(around) == 0;  // an earlier structure keeps what it took
    const int parts = cv::connectedComponents(near, near_labels, 8, CV_32S);
    std::vector<bool> touches(static_cast<std::size_t>(parts), false);
    for (int y = 0; y < near.rows; ++y)
      for (int x = 0; x < near.cols; ++x)
        if (line.at<std::uint8_t>(y, x)) touches[near_labels.at<int>(y, x)] = true;
    cv::Mat own = cv::Mat::zeros(near.size(), CV_8U);
    for (int y = 0; y < near.rows; ++y)
      for (int x = 0; x < near.cols; ++x) {
        const int l = near_labels.at<int>(y, x);
        if (l && touches[l]) own.at<std::uint8_t>(y, x) = 255;
      }
    cv::Rect extent = cv::boundingRect(own);
    extent += around.tl();
    if (extent.empty() || detail::spans_image(extent, lines.size())) continue;
    const double mean_contrast = cv::mean(side(around), line)[0];
    if (!t.empty() && 2 * cv::countNonZero(line & t(around)) >= cv::countNonZero(line) &&
        mean_contrast < o.texture_ratio * texture_busiest)
      continue;
    contrast.push_back(mean_contrast);
    result(around).setTo(255, own);
    labels_all(around).setTo(static_cast<int>(contrast.size()), own);
  }
  const double strongest = contrast.empty() ? 1.0 : *std::max_element(contrast.begin(), contrast.end());
  std::vector<float> relative;
  for (double c : contrast) relative.push_back(static_cast<float>(c / strongest));
  if (strength) *strength = std::move(relative);
  if (labels_out) *labels_out = detail::to_image(labels_all);
  return out;
}

}  // namespace retarget
