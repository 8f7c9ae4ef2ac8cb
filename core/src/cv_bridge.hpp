// Private to core: wraps our Image as a cv::Mat header (no copy) and back. OpenCV stays out of the
// public headers so that gui/ and cuda/ never see it.
#pragma once

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include "retarget/image.hpp"

namespace retarget::detail {

inline int cv_type(SampleType t, int channels) {
  const int depth = t == SampleType::u8 ? CV_8U : t == SampleType::u16 ? CV_16U : CV_32F;
  return CV_MAKETYPE(depth, channels);
}

// A cv::Mat that aliases the image's pixels; valid while the image lives and is not resized.
inline cv::Mat as_mat(Image& img) {
  return cv::Mat(img.height(), img.width(), cv_type(img.type(), img.channels()), img.data(), img.stride());
}
inline cv::Mat as_mat(const Image& img) {
  return cv::Mat(img.height(), img.width(), cv_type(img.type(), img.channels()),
                 const_cast<std::byte*>(img.data()), img.stride());
}

// Copies a cv::Mat of depth 8U, 16U or 32F and 1..4 channels into a new Image.
inline Image to_image(const cv::Mat& m) {
  const SampleType t = m.depth() == CV_8U    ? SampleType::u8
                       : m.depth() == CV_16U ? SampleType::u16
                                             : SampleType::f32;
  Image img(m.cols, m.rows, m.channels(), t);
  cv::Mat dst = as_mat(img);
  if (m.depth() == CV_8U || m.depth() == CV_16U || m.depth() == CV_32F)
    m.copyTo(dst);
  else
    m.convertTo(dst, dst.type());
  return img;
}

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
