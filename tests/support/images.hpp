// Synthetic test images (constant, noise, smooth, a blank photo), the copying of rectangles between
// images, and how much of one mask another covers.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <memory>
#include <random>

#include "retarget/image.hpp"
#include "retarget/io.hpp"

namespace retarget::test {

// 1-channel f32, every pixel v.
// A shared, black RGB photo of w x h: what the editor's document holds when pixels do not matter.
inline std::shared_ptr<const Photo> blank_photo(int w, int h) {
  auto p = std::make_shared<Photo>();
  p->pixels = Image(w, h, 3, SampleType::u8);
  return p;
}

inline Image filled(int w, int h, float v) {
  Image img(w, h, 1, SampleType::f32);
  for (int y = 0; y < h; ++y) std::fill_n(img.row<float>(y), w, v);
  return img;
}

// 1-channel f32, uniform in [lo, hi) from std::mt19937(seed), row by row.
inline Image noise_f32(int w, int h, unsigned seed, float lo = 0.0f, float hi = 1.0f) {
  Image img(w, h, 1, SampleType::f32);
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> u(lo, hi);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) img.row<float>(y)[x] = u(rng);
  return img;
}

// RGB u8, every sample the low byte of std::mt19937(seed)'s next value.
inline Image noise_rgb8(int w, int h, unsigned seed) {
  Image img(w, h, 3, SampleType::u8);
  std::mt19937 rng(seed);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w * 3; ++x) img.row<std::uint8_t>(y)[x] = static_cast<std::uint8_t>(rng());
  return img;
}

// RGB f32 of low frequencies only, so that area averaging and bilinear sampling agree on it.
inline Image smooth_rgb(int w, int h) {
  Image img(w, h, 3, SampleType::f32);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      float* p = img.row<float>(y) + 3 * x;
      p[0] = 0.5f + 0.4f * std::sin(0.05f * x + 0.03f * y);
      p[1] = 0.5f + 0.4f * std::cos(0.04f * y - 0.02f * x);
      p[2] = 0.3f + 0.2f * std::sin(0.03f * (x + y));
    }
  return img;
}

// The w x h rectangle of src at (x0, y0), which must lie inside it.
inline Image crop(const Image& src, int x0, int y0, int w, int h) {
  Image out(w, h, src.channels(), src.type());
  const std::size_t pixel = src.stride() / static_cast<std::size_t>(src.width());
  for (int y = 0; y < h; ++y)
    std::memcpy(out.row<std::byte>(y), src.row<std::byte>(y0 + y) + x0 * pixel, w * pixel);
  return out;
}

// Copies src into dst with its top left corner at (x0, y0); same channels and type, inside dst.
inline void paste(Image& dst, const Image& src, int x0, int y0) {
  const std::size_t pixel = src.stride() / static_cast<std::size_t>(src.width());
  for (int y = 0; y < src.height(); ++y)
    std::memcpy(dst.row<std::byte>(y0 + y) + x0 * pixel, src.row<std::byte>(y), src.width() * pixel);
}

// The share of the set pixels of u8 `mask` that are also set in u8 `found` (0 for an empty mask).
inline double coverage(const Image& found, const Image& mask) {
  int in = 0, n = 0;
  for (int y = 0; y < mask.height(); ++y)
    for (int x = 0; x < mask.width(); ++x)
      if (mask.row<std::uint8_t>(y)[x]) in += found.row<std::uint8_t>(y)[x] != 0, ++n;
  return n ? static_cast<double>(in) / n : 0.0;
}

}  // namespace retarget::test
