// Distinct objects from a patch-distinctness map: candidates well above the photo's typical
// distinctness, kept when they are about the most distinct thing in the photo and stand out from
// their surroundings; and the cores of those objects, their most distinct parts.
#include <algorithm>
#include <cmath>
#include <opencv2/imgproc.hpp>
#include <vector>

#include "components.hpp"
#include "cv_bridge.hpp"
#include "retarget/distinctness.hpp"
#include "retarget/error.hpp"

namespace retarget {
namespace {

void check(const Image& map, const DistinctObjectOptions& o) {
  if (map.empty() || map.channels() != 1 || map.type() != SampleType::f32)
    throw Error(ErrorKind::usage, "distinct_objects needs a non-empty 1-channel f32 distinctness map");
  const auto in = [](float v, float lo, float hi) { return std::isfinite(v) && v >= lo && v <= hi; };
  if (!in(o.candidate_ratio, 0.0f, 100.0f) || !in(o.min_distance, 0.0f, 1000.0f) ||
      !in(o.min_peak_ratio, 0.0f, 100.0f) || !in(o.min_relative_peak, 0.0f, 1.0f) ||
      !in(o.min_ring_contrast, 0.0f, 100.0f) || !in(o.min_area, 0.0f, 1.0f) ||
      !in(o.max_area, o.min_area, 1.0f) || !in(o.margin, 0.0f, 0.25f) || !in(o.core_fraction, 0.0f, 1.0f) ||
      !in(o.max_core_share, 0.0f, 1.0f))
    throw Error(ErrorKind::usage, "distinct_objects: an option is out of range");
}

float median(const cv::Mat& m) {
  std::vector<float> v;
  v.reserve(m.total());
  for (int y = 0; y < m.rows; ++y) v.insert(v.end(), m.ptr<float>(y), m.ptr<float>(y) + m.cols);
  auto mid = v.begin() + static_cast<std::ptrdiff_t>(v.size() / 2);
  std::nth_element(v.begin(), mid, v.end());
  return *mid;
}

// The growth of an object's mask in pixels: the margin of the longer side, at least 1.
int margin_pixels(const DistinctObjectOptions& o, int w, int h) {
  return std::max(1, static_cast<int>(std::lround(o.margin * std::max(w, h))));
}

struct Candidate {
  int label;
  double peak;
  cv::Rect box;
};

}  // namespace

Image distinct_objects(const Image& map, const DistinctObjectOptions& o, std::vector<float>* strength,
                       Image* labels_out) {
  check(map, o);
  const cv::Mat d = detail::as_mat(map);
  const int w = d.cols, h = d.rows;
  const double image_area = static_cast<double>(w) * h;
  Image out(w, h, 1, SampleType::u8);
  cv::Mat result = detail::as_mat(out);
  cv::Mat labels_all = cv::Mat::zeros(h, w, CV_16U);
  if (strength) strength->clear();

  const double typical = std::max(1e-3f, median(d));
  const cv::Mat candidates = (d >= o.candidate_ratio * typical) & (d >= o.min_distance);
  cv::Mat labels, stats, centroids;
  const int n = cv::connectedComponentsWithStats(candidates, labels, stats, centroids, 8, CV_32S);
  struct Region {
    int label, area;
    cv::Rect box;
  };
  std::vector<Region> regions;
  for (int i = 1; i < n; ++i)
    regions.push_back({i, stats.at<int>(i, cv::CC_STAT_AREA), detail::component_box(stats, i)});
  // A candidate too large to be an object, or one running across the photo, may hold an object
  // that touches a larger distinct region (a ladybug on a bowl's rim): where one of its parts at
  // core_fraction of its peak is object-sized, that part is a candidate in its place. Several
  // such parts are the texels of a texture standing out from a plain host (leaves against the
  // sky), not an object.
  int next = n;
  for (std::size_t r = 0, end = regions.size(); r < end; ++r) {
    const Region big = regions[r];
    if (big.area <= o.max_area * image_area && !detail::spans_image(big.box, d.size())) continue;
    const cv::Mat mine = labels(big.box) == big.label;
    double peak = 0.0;
    cv::minMaxLoc(d(big.box), nullptr, &peak, nullptr, nullptr, mine);
    cv::Mat parts, part_stats, part_centroids;
    const int m = cv::connectedComponentsWithStats(mine & (d(big.box) >= o.core_fraction * peak), parts,
                                                   part_stats, part_centroids, 8, CV_32S);
    cv::Mat in_box = labels(big.box);
    in_box.setTo(0, mine);
    int sized = 0, the_one = 0;
    for (int j = 1; j < m; ++j)
      if (part_stats.at<int>(j, cv::CC_STAT_AREA) >= o.min_area * image_area) ++sized, the_one = j;
    if (sized != 1) continue;
    // The part reaches back into the region by a quarter of its size: its fainter rim.
    const cv::Rect part_box = detail::component_box(part_stats, the_one);
    const int reach = std::max(1, std::min(part_box.width, part_box.height) / 4);
    cv::Mat part;
    cv::dilate(parts == the_one, part, detail::disc(reach));
    part &= mine;
    in_box.setTo(next, part);
    regions.push_back({next++, cv::countNonZero(part), cv::boundingRect(part) + big.box.tl()});
  }
  std::vector<Candidate> kept;
  double strongest = 0.0, strongest_split = 0.0;
  for (const auto& [i, area, box] : regions) {
    if (area < o.min_area * image_area || area > o.max_area * image_area) continue;
    if (detail::spans_image(box, d.size())) continue;
    double peak = 0.0;
    cv::minMaxLoc(d(box), nullptr, &peak, nullptr, nullptr, labels(box) == i);
    peak /= typical;
    // The photo's most distinct candidate sets the bar; the parts split off a larger region (a
    // glare's centre, say) do not raise it for the rest.
    if (i < n)
      strongest = std::max(strongest, peak);
    else
      strongest_split = std::max(strongest_split, peak);
    if (peak < o.min_peak_ratio) continue;
    // Distinctness against a ring around the candidate.
    const detail::BlobRing br =
        detail::blob_and_ring(labels, i, box, std::max(3, std::min(box.width, box.height) / 2));
    const auto [inside, outside] = detail::blob_and_ring_means(d, br);
    if (inside < o.min_ring_contrast * outside) continue;
    kept.push_back({i, peak, box});
  }

  if (strongest == 0.0) strongest = strongest_split;  // only split-off parts: the strongest of them
  const int grow = margin_pixels(o, w, h);
  int count = 0;
  for (const Candidate& c : kept) {
    if (c.peak < o.min_relative_peak * strongest) continue;
    if (count == 65535) break;  // the label type's limit
    ++count;
    const cv::Rect box = detail::grown_box(c.box, grow, d.size());
    cv::Mat grown;
    cv::dilate(labels(box) == c.label, grown, detail::disc(grow));
    result(box).setTo(255, grown);
    labels_all(box).setTo(count, grown);
    if (strength)
      strength->push_back(strongest > 0.0 ? static_cast<float>(std::min(1.0, c.peak / strongest)) : 1.0f);
  }
  if (labels_out) *labels_out = detail::to_image(labels_all);
  return out;
}

Image distinct_cores(const Image& map, const Image& labels, const DistinctObjectOptions& o,
                     std::vector<int>* core_object) {
  check(map, o);
  if (labels.type() != SampleType::u16 || labels.channels() != 1 || labels.width() != map.width() ||
      labels.height() != map.height())
    throw Error(ErrorKind::usage, "distinct_cores needs 1-channel u16 labels of the map's size");
  const cv::Mat d = detail::as_mat(map), objects = detail::as_mat(labels);
  const int w = d.cols, h = d.rows;
  const double min_core = 0.25 * o.min_area * w * h;
  const int grow = margin_pixels(o, w, h);
  cv::Mat cores = cv::Mat::zeros(h, w, CV_16U);
  if (core_object) core_object->clear();
  // Each object's bounding box in one scan; then each object is looked at inside its box only.
  double top = 0.0;
  cv::minMaxLoc(objects, nullptr, &top);
  const std::vector<cv::Rect> boxes = detail::label_boxes(objects, static_cast<std::size_t>(top));
  int count = 0;
  for (int k = 1; k <= static_cast<int>(boxes.size()) && count < 65535; ++k) {
    const cv::Rect box = boxes[static_cast<std::size_t>(k) - 1];
    if (box.empty()) continue;
    const cv::Mat object = objects(box) == k;
    const int area = cv::countNonZero(object);
    double peak = 0.0;
    cv::minMaxLoc(d(box), nullptr, &peak, nullptr, nullptr, object);
    const cv::Mat strong = object & (d(box) >= o.core_fraction * peak);
    cv::Mat parts, stats, centroids;
    const int n = cv::connectedComponentsWithStats(strong, parts, stats, centroids, 8, CV_32S);
    for (int i = 1; i < n && count < 65535; ++i) {
      const int a = stats.at<int>(i, cv::CC_STAT_AREA);
      if (a > o.max_core_share * area || a < min_core) continue;
      const cv::Rect core_box = detail::component_box(stats, i) + box.tl();
      const cv::Rect grown_box = detail::grown_box(core_box, grow, d.size());
      cv::Mat core = cv::Mat::zeros(grown_box.size(), CV_8U);
      core(core_box - grown_box.tl()).setTo(255, parts(detail::component_box(stats, i)) == i);
      cv::dilate(core, core, detail::disc(grow));
      cores(grown_box).setTo(++count, core & (cores(grown_box) == 0));
      if (core_object) core_object->push_back(k);
    }
  }
  return detail::to_image(cores);
}

}  // namespace retarget
