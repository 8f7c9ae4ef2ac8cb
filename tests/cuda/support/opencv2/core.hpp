// Test-only stand-in for the OpenCV calls core's synthesis_steps.cpp makes (cv::resize with INTER_AREA
// and INTER_LINEAR on our Image buffers; band_sums.hpp's cv::parallel_for_, run serially), so that
// the standalone cuda/ build — on the GPU machine, which has no OpenCV — runs the engine's own
// synthesize() against the CPU reference and the CUDA backend. Only the pieces cv_bridge.hpp and
// synthesis_steps.cpp use exist; the full build uses the real OpenCV and never sees this directory.
// INTER_AREA here is exact area averaging (what OpenCV computes for reductions), so pyramids match
// OpenCV's to rounding; they need not be identical, since both backends under test see the same
// pyramid.
#pragma once

#include <cstddef>
#include <cstdint>
#include <cstring>

#define CV_8U 0
#define CV_16U 2
#define CV_32F 5
#define CV_CN_SHIFT 3
#define CV_MAKETYPE(depth, cn) ((depth) + (((cn)-1) << CV_CN_SHIFT))

namespace cv {

struct Size {
  int width = 0, height = 0;
  Size() = default;
  Size(int w, int h) : width(w), height(h) {}
};

class Mat {
 public:
  Mat() = default;
  Mat(int r, int c, int type, void* data, std::size_t step)
      : rows(r), cols(c), data(static_cast<unsigned char*>(data)), step(step), type_(type) {}
  int type() const { return type_; }
  int depth() const { return type_ & ((1 << CV_CN_SHIFT) - 1); }
  int channels() const { return (type_ >> CV_CN_SHIFT) + 1; }
  std::size_t elem_size() const {
    return static_cast<std::size_t>(channels()) * (depth() == CV_8U ? 1 : depth() == CV_16U ? 2 : 4);
  }
  // Copies into a header of the same size and type (the only use cv_bridge makes of it).
  void copyTo(Mat& dst) const {
    for (int y = 0; y < rows; ++y) std::memcpy(dst.data + y * dst.step, data + y * step, cols * elem_size());
  }
  void convertTo(Mat& dst, int) const { copyTo(dst); }

  int rows = 0, cols = 0;
  unsigned char* data = nullptr;
  std::size_t step = 0;

 private:
  int type_ = 0;
};

// Serial: band_sums adds its bands' sums in band order, so the result is the same bits as with
// OpenCV's thread pool.
struct Range {
  int start = 0, end = 0;
  Range(int s, int e) : start(s), end(e) {}
};
template <class Body>
void parallel_for_(const Range& range, const Body& body) {
  body(range);
}

}  // namespace cv
