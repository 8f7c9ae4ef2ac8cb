// Salient objects from the global saliency: adaptive threshold, blobs joined and filled, then
// kept when they are compact, stand out from their surroundings and do not span the photo.
#include "retarget/objects.hpp"

#include <algorithm>
#include <cmath>
#include <opencv2/imgproc.hpp>
#include <string>

#include "components.hpp"
#include "cv_bridge.hpp"
#include "dominant_colours.hpp"
#include "retarget/error.hpp"

namespace retarget {
namespace {

// Sets the holes of a binary mask (background not connected to the border).
void fill_holes(cv::Mat& mask) {
  cv::Mat padded;
  cv::copyMakeBorder(mask, padded, 1, 1, 1, 1, cv::BORDER_CONSTANT, 0);
  cv::floodFill(padded, cv::Point(0, 0), 128);
  const cv::Mat inner = padded(cv::Rect(1, 1, mask.cols, mask.rows));
  mask.setTo(255, inner == 0);
}

void check(const Image& saliency, const Image& photo, const Image& tmask, const ObjectOptions& o) {
  if (saliency.empty() || saliency.channels() != 1 || saliency.type() != SampleType::f32)
    throw Error(ErrorKind::usage, "salient_objects needs a non-empty 1-channel f32 saliency map");
  if (photo.width() != saliency.width() || photo.height() != saliency.height())
    throw Error(ErrorKind::usage, "salient_objects: the photo's size differs from the saliency map's");
  if (!tmask.empty() && (tmask.width() != saliency.width() || tmask.height() != saliency.height() ||
                         tmask.channels() != 1 || tmask.type() != SampleType::u8))
    throw Error(ErrorKind::usage, "salient_objects: the T-mask must be 1-channel u8 of the map's size");
  const auto in = [](float v, float lo, float hi) { return std::isfinite(v) && v >= lo && v <= hi; };
  if (!in(o.threshold_factor, 0.0f, 100.0f) || !in(o.min_threshold, 0.0f, 1.0f) ||
      !in(o.join_radius, 0.0f, 0.25f) || !in(o.min_area, 0.0f, 1.0f) || !in(o.max_area, o.min_area, 1.0f) ||
      !in(o.min_contrast, 0.0f, 100.0f) || !in(o.min_saliency, 0.0f, 1.0f) || !in(o.margin, 0.0f, 0.25f) ||
      !in(o.min_texture_colour_contrast, 0.0f, 300.0f) || !in(o.max_texture_share, 0.0f, 1.0f) ||
      !in(o.min_texture_solidity, 0.0f, 1.0f) || o.texel_pieces < 2)
    throw Error(ErrorKind::usage, "salient_objects: an option is out of range");
}

// A blob that is mostly T-region is that texture (or more of it), not an object in it, unless its
// colour stands out from its ring and it is only part of the texture region it overlaps.
bool is_texture(const cv::Mat& blob, const cv::Mat& ring, const cv::Mat& raw, const cv::Rect& around,
                const cv::Mat& tmask, const cv::Mat& t_labels, const cv::Mat& t_stats, const cv::Mat& lab,
                const ObjectOptions& o) {
  const cv::Mat t_in_blob = tmask(around) & blob;
  const int area = cv::countNonZero(blob), textured = cv::countNonZero(t_in_blob);
  if (2 * textured <= area) return false;
  // Texels: salient pieces of similar size that only the joining made one blob (bright stripes of
  // a wave pattern, a row of cups), or a blob far from convex.
  cv::Mat piece_labels, piece_stats, piece_centroids;
  const int pieces =
      cv::connectedComponentsWithStats(raw & blob, piece_labels, piece_stats, piece_centroids, 8);
  int largest = 0;
  for (int i = 1; i < pieces; ++i) largest = std::max(largest, piece_stats.at<int>(i, cv::CC_STAT_AREA));
  int similar = 0;
  for (int i = 1; i < pieces; ++i) similar += piece_stats.at<int>(i, cv::CC_STAT_AREA) * 4 >= largest;
  if (similar >= o.texel_pieces) return true;
  std::vector<std::vector<cv::Point>> contours;
  cv::findContours(blob.clone(), contours, cv::RETR_EXTERNAL, cv::CHAIN_APPROX_SIMPLE);
  double hull_area = 0.0;
  for (const auto& c : contours) {
    std::vector<cv::Point> hull;
    cv::convexHull(c, hull);
    hull_area += cv::contourArea(hull);
  }
  if (hull_area > 0.0 && area < o.min_texture_solidity * hull_area) return true;
  const cv::Scalar a = cv::mean(lab(around), blob), b = cv::mean(lab(around), ring);
  const double colour = std::sqrt((a[0] - b[0]) * (a[0] - b[0]) + (a[1] - b[1]) * (a[1] - b[1]) +
                                  (a[2] - b[2]) * (a[2] - b[2]));
  if (colour < o.min_texture_colour_contrast) return true;
  // The T-components the blob overlaps, by their whole area.
  std::vector<int> seen;
  long long region = 0;
  for (int y = 0; y < t_in_blob.rows; ++y) {
    const std::uint8_t* m = t_in_blob.ptr<std::uint8_t>(y);
    const int* l = t_labels.ptr<int>(around.y + y) + around.x;
    for (int x = 0; x < t_in_blob.cols; ++x)
      if (m[x] && std::find(seen.begin(), seen.end(), l[x]) == seen.end()) {
        seen.push_back(l[x]);
        region += t_stats.at<int>(l[x], cv::CC_STAT_AREA);
      }
  }
  return textured > o.max_texture_share * static_cast<double>(region);
}

}  // namespace

Image salient_objects(const Image& global_saliency, const Image& photo, const Image& tmask_in,
                      const ObjectOptions& o, std::vector<float>* strength, Image* labels_out) {
  check(global_saliency, photo, tmask_in, o);
  const cv::Mat s = detail::as_mat(global_saliency);
  const int w = s.cols, h = s.rows, side = std::max(w, h);
  const double image_area = static_cast<double>(w) * h;
  Image out(w, h, 1, SampleType::u8);
  cv::Mat result = detail::as_mat(out);
  cv::Mat labels_all = cv::Mat::zeros(h, w, CV_16U);
  if (strength) strength->clear();

  const float threshold = std::max(o.min_threshold, o.threshold_factor * static_cast<float>(cv::mean(s)[0]));
  cv::Mat salient = s >= threshold;
  const cv::Mat raw = salient.clone();  // before the blobs are joined: texels stay apart here
  if (cv::countNonZero(salient) == 0) {
    if (labels_out) *labels_out = detail::to_image(labels_all);
    return out;
  }
  const int join = std::max(1, static_cast<int>(std::lround(o.join_radius * side)));
  cv::morphologyEx(salient, salient, cv::MORPH_CLOSE, detail::disc(join));
  fill_holes(salient);

  const Image lab_image = detail::to_lab(photo);  // as_mat only views: the image must outlive it
  const cv::Mat lab = detail::as_mat(lab_image);
  const cv::Mat tmask = tmask_in.empty() ? cv::Mat::zeros(h, w, CV_8U) : detail::as_mat(tmask_in) != 0;
  cv::Mat t_labels, t_stats, t_centroids;
  cv::connectedComponentsWithStats(tmask, t_labels, t_stats, t_centroids, 8, CV_32S);

  cv::Mat labels, stats, centroids;
  const int n = cv::connectedComponentsWithStats(salient, labels, stats, centroids, 8, CV_32S);
  const int grow = std::max(1, static_cast<int>(std::lround(o.margin * side)));
  int kept = 0;
  for (int i = 1; i < n; ++i) {
    const int area = stats.at<int>(i, cv::CC_STAT_AREA);
    if (area < o.min_area * image_area || area > o.max_area * image_area) continue;
    const cv::Rect box = detail::component_box(stats, i);
    if (detail::spans_image(box, s.size())) continue;
    // Contrast against a ring around the blob.
    const detail::BlobRing br =
        detail::blob_and_ring(labels, i, box, std::max(2, std::min(box.width, box.height) / 4));
    const cv::Rect& around = br.around;
    const auto [inside, outside] = detail::blob_and_ring_means(s, br);
    if (inside < o.min_saliency || inside < o.min_contrast * outside) continue;
    if (is_texture(br.blob, br.ring, raw(around), around, tmask, t_labels, t_stats, lab, o)) continue;
    if (kept == 65535) break;  // the label type's limit; no photo has that many objects
    ++kept;
    const cv::Rect grown_box = detail::grown_box(around, grow, s.size());
    cv::Mat grown;
    cv::dilate(labels(grown_box) == i, grown, detail::disc(grow));
    result(grown_box).setTo(255, grown);
    labels_all(grown_box).setTo(kept, grown);
    if (strength) strength->push_back(static_cast<float>(inside));
  }

  if (labels_out) *labels_out = detail::to_image(labels_all);
  return out;
}

}  // namespace retarget
