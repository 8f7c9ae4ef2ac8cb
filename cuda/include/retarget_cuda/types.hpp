// The plain records of the CUDA synthesis API (views, sites, windows, matches), apart from
// synthesis.hpp so that the kernels, compiled as C++17, share them.
#pragma once

#include <cstddef>
#include <cstdint>

namespace retarget_cuda {

// Interleaved RGB f32 (3 floats a pixel); stride in bytes from one row to the next.
struct RgbView {
  const float* data = nullptr;
  int width = 0, height = 0;
  std::size_t stride = 0;
};
struct RgbViewMut {
  float* data = nullptr;
  int width = 0, height = 0;
  std::size_t stride = 0;
};
// 1-channel u8; nonzero = set.
struct MaskView {
  const std::uint8_t* data = nullptr;
  int width = 0, height = 0;
  std::size_t stride = 0;
};

// Same layout and meaning as retarget::PatchSite / SearchWindow / Match.
struct Site {
  int x = 0, y = 0;
  int x0 = 0, x1 = 0, y0 = 0, y1 = 0;
  float cx = 0.0f, cy = 0.0f, spread = 0.0f;
};
struct Window {
  int x0 = 0, y0 = 0, x1 = 0, y1 = 0;
};
struct Match {
  std::int32_t index = -1;
  float cost = 0.0f;
};

}  // namespace retarget_cuda
