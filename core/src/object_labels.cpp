// Joining the objects of several detectors into one set of labels.
#include "object_labels.hpp"

#include <algorithm>
#include <opencv2/core.hpp>

#include "cv_bridge.hpp"
#include "retarget/error.hpp"

namespace retarget::detail {

void join_objects(const Image& found_labels, const std::vector<float>& found_strength, Image& labels,
                  std::vector<float>& strength, ObjectParts* parts) {
  if (found_labels.width() != labels.width() || found_labels.height() != labels.height() ||
      found_labels.type() != SampleType::u16 || labels.type() != SampleType::u16 ||
      found_labels.channels() != 1 || labels.channels() != 1)
    throw Error(ErrorKind::usage, "join_objects needs two 1-channel u16 label images of one size");
  constexpr double kSameThing = 0.2;  // share of an object's pixels on an earlier one
  const cv::Mat found = as_mat(found_labels);
  cv::Mat all = as_mat(labels);
  for (std::size_t i = 0; i < found_strength.size() && strength.size() < 65535; ++i) {
    const cv::Mat mine = found == static_cast<int>(i + 1);
    const cv::Mat own = mine & (all == 0);
    const int area = cv::countNonZero(mine), free = cv::countNonZero(own);
    if (area == 0 || (free == 0 && !parts)) continue;
    if (area - free > kSameThing * area) {
      std::vector<int> shared(strength.size() + 1, 0);
      for (int y = 0; y < all.rows; ++y) {
        const std::uint8_t* m = mine.ptr<std::uint8_t>(y);
        const std::uint16_t* l = all.ptr<std::uint16_t>(y);
        for (int x = 0; x < all.cols; ++x)
          if (m[x] && l[x] && l[x] < shared.size()) ++shared[l[x]];
      }
      const int joined = static_cast<int>(std::max_element(shared.begin(), shared.end()) - shared.begin());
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

}  // namespace retarget::detail
