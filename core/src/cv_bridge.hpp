// Private to core: wraps our Image as a cv::Mat header (no copy) and back. OpenCV stays out of the
// public headers so that gui/ and cuda/ never see it.
#pragma once

#include <opencv2/core.hpp>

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

}  // namespace retarget::detail
