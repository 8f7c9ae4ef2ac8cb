// Private to core: helpers for connected components and masks. Their boxes, grown and clipped;
// discs for morphology; and a blob with the ring of pixels around it, with which the object
// detectors ask whether a blob stands out from its surroundings.
#pragma once

#include <cstddef>
#include <cstdint>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>
#include <utility>
#include <vector>

namespace retarget::detail {

inline cv::Mat disc(int radius) {
  return cv::getStructuringElement(cv::MORPH_ELLIPSE, cv::Size(2 * radius + 1, 2 * radius + 1));
}

// The bounding box of component i of cv::connectedComponentsWithStats' `stats`.
inline cv::Rect component_box(const cv::Mat& stats, int i) {
  return {stats.at<int>(i, cv::CC_STAT_LEFT), stats.at<int>(i, cv::CC_STAT_TOP),
          stats.at<int>(i, cv::CC_STAT_WIDTH), stats.at<int>(i, cv::CC_STAT_HEIGHT)};
}

// Whether a box runs from one side of an image of `size` to the opposite one: scenery (sky, a
// field, a river) rather than an object.
inline bool spans_image(const cv::Rect& box, cv::Size size) {
  return (box.x == 0 && box.br().x == size.width) || (box.y == 0 && box.br().y == size.height);
}

// `box` grown by `by` pixels on every side, clipped to an image of `size`.
inline cv::Rect grown_box(const cv::Rect& box, int by, cv::Size size) {
  return (box + cv::Size(2 * by, 2 * by) - cv::Point(by, by)) & cv::Rect(cv::Point(0, 0), size);
}

// The blob and its ring as masks over `around`: the blob's bounding box grown by the ring's width
// and clipped to the image. Cheap for small blobs in a large image: nothing outside `around`.
struct BlobRing {
  cv::Rect around;
  cv::Mat blob, ring;  // 8-bit masks of around's size
};

// `labels` is CV_32S (connectedComponents'), `box` the component's bounding box.
inline BlobRing blob_and_ring(const cv::Mat& labels, int label, const cv::Rect& box, int width) {
  BlobRing r;
  r.around = grown_box(box, width, labels.size());
  r.blob = labels(r.around) == label;
  cv::dilate(r.blob, r.ring, disc(width));
  r.ring &= ~r.blob;
  return r;
}

// Mean of `values` over the blob and over its ring (0 for an empty ring).
inline std::pair<double, double> blob_and_ring_means(const cv::Mat& values, const BlobRing& r) {
  const double inside = cv::mean(values(r.around), r.blob)[0];
  const double outside = cv::countNonZero(r.ring) ? cv::mean(values(r.around), r.ring)[0] : 0.0;
  return {inside, outside};
}

// The bounding box of each label 1..n of a CV_16U label image, in one scan (empty where a label
// does not occur; labels above n are ignored).
inline std::vector<cv::Rect> label_boxes(const cv::Mat& labels, std::size_t n) {
  std::vector<cv::Rect> boxes(n);
  for (int y = 0; y < labels.rows; ++y) {
    const std::uint16_t* l = labels.ptr<std::uint16_t>(y);
    for (int x = 0; x < labels.cols; ++x)
      if (l[x] && static_cast<std::size_t>(l[x]) <= n) boxes[l[x] - 1u] |= cv::Rect(x, y, 1, 1);
  }
  return boxes;
}

}  // namespace retarget::detail
