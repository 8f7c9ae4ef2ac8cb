// Private to core: RGB to CIELAB through OpenCV, made safe for parallel callers.
#pragma once

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

namespace retarget::detail {

// cv::cvtColor(rgb, lab, cv::COLOR_RGB2Lab), safe to call from parallel_for_ bodies. OpenCV builds
// its Lab lookup tables on first use behind a plain (non-atomic) flag, so first calls racing on
// several threads each build them: all but one set leak, and a thread can read a table that
// another is still filling. One conversion under a thread-safe static builds them first.
inline void rgb_to_lab(cv::InputArray rgb, cv::OutputArray lab) {
  static const bool tables_built = [] {
    const cv::Mat pixel(1, 1, CV_32FC3, cv::Scalar::all(0.5));
    cv::Mat out;
    cv::cvtColor(pixel, out, cv::COLOR_RGB2Lab);
    return true;
  }();
  (void)tables_built;
  cv::cvtColor(rgb, lab, cv::COLOR_RGB2Lab);
}

}  // namespace retarget::detail
