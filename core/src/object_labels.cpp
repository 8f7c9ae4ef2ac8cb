// Joining the objects of several detectors into one set of labels.
#include "object_labels.hpp"

#include <algorithm>
#include <opencv2/core.hpp>
#include <string>

#include "cv_bridge.hpp"
#include "retarget/error.hpp"

namespace retarget::detail {
namespace {

// The earlier object (label 1..n of `all`) that shares most pixels with `mine`, or 0 for none.
int most_shared(const cv::Mat& mine, const cv::Mat& all, std::size_t n) {
  std::vector<int> shared(n + 1, 0);
  for (int y = 0; y < all.rows; ++y) {
    const std::uint8_t* m = mine.ptr<std::uint8_t>(y);
    const std::uint16_t* l = all.ptr<std::uint16_t>(y);
    for (int x = 0; x < all.cols; ++x)
      if (m[x] && l[x] && l[x] < shared.size()) ++shared[l[x]];
  }
  shared[0] = 0;
  return static_cast<int>(std::max_element(shared.begin(), shared.end()) - shared.begin());
}

void check_labels(const Image& a, const Image& b, const char* what) {
  if (a.width() != b.width() || a.height() != b.height() || a.type() != SampleType::u16 ||
      b.type() != SampleType::u16 || a.channels() != 1 || b.channels() != 1)
    throw Error(ErrorKind::usage, std::string(what) + " needs two 1-channel u16 label images of one size");
}

}  // namespace

void join_objects(const Image& found_labels, const std::vector<float>& found_strength, Image& labels,
                  std::vector<float>& strength, ObjectParts* parts) {
  check_labels(found_labels, labels, "join_objects");
  constexpr double kSameThing = 0.2;  // share of an object's pixels on an earlier one
  const cv::Mat found = as_mat(found_labels);
  cv::Mat all = as_mat(labels);
  for (std::size_t i = 0; i < found_strength.size() && strength.size() < 65535; ++i) {
    const cv::Mat mine = found == static_cast<int>(i + 1);
    const cv::Mat own = mine & (all == 0);
    const int area = cv::countNonZero(mine), free = cv::countNonZero(own);
    if (area == 0 || (free == 0 && !parts)) continue;
    if (area - free > kSameThing * area) {
      const int joined = most_shared(mine, all, strength.size());
      all.setTo(joined, own);
      if (parts && parts->object.size() < 65535) {
        if (parts->labels.empty()) parts->labels = Image(labels.width(), labels.height(), 1, SampleType::u16);
        parts->object.push_back(joined);
        parts->strength.push_back(found_strength[i]);
        as_mat(parts->labels)
            .setTo(static_cast<int>(parts->object.size()), mine & (as_mat(parts->labels) == 0));
      }
      continue;
    }
    strength.push_back(found_strength[i]);
    all.setTo(static_cast<int>(strength.size()), own);
  }
}

void add_parts(const Image& found_labels, const std::vector<float>& found_strength, const Image& labels,
               ObjectParts& parts) {
  check_labels(found_labels, labels, "add_parts");
  const cv::Mat found = as_mat(found_labels), all = as_mat(labels);
  double objects = 0.0;
  cv::minMaxLoc(all, nullptr, &objects);
  for (std::size_t i = 0; i < found_strength.size() && parts.object.size() < 65535; ++i) {
    const cv::Mat mine = found == static_cast<int>(i + 1);
    const int on = most_shared(mine, all, static_cast<std::size_t>(objects));
    if (on == 0) continue;
    if (parts.labels.empty()) parts.labels = Image(labels.width(), labels.height(), 1, SampleType::u16);
    parts.object.push_back(on);
    parts.strength.push_back(found_strength[i]);
    as_mat(parts.labels).setTo(static_cast<int>(parts.object.size()), mine);
  }
}

}  // namespace retarget::detail
