// Inputs for the CUDA synthesis tests and benchmark: seeded photo-like and random images, a binary
// PPM reader (the standalone build has no image codecs), area resampling, and a "scale the width"
// SynthesisInput with its BackwardMap — everything a synthesis needs without the engine's planner.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <random>
#include <string>
#include <vector>

#include "retarget/image.hpp"
#include "retarget/synthesis.hpp"

namespace cuda_inputs {

using retarget::Image;
using retarget::SampleType;

// A smooth colour field, an oriented texture of varying scale, two hard edges and fine noise:
// near-ties in the flat parts, distinct matches in the textured ones.
inline Image photo_like(int w, int h, std::uint32_t seed) {
  Image img(w, h, 3, SampleType::f32);
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> u(0.0f, 1.0f);
  std::normal_distribution<float> noise(0.0f, 0.015f);
  const float a = u(rng) * 6.28f, f1 = 0.15f + 0.3f * u(rng), f2 = 0.05f + 0.1f * u(rng);
  const float ex = (0.3f + 0.4f * u(rng)) * w, ey = (0.3f + 0.4f * u(rng)) * h;
  for (int y = 0; y < h; ++y) {
    float* p = img.row<float>(y);
    for (int x = 0; x < w; ++x) {
      const float fx = static_cast<float>(x) / w, fy = static_cast<float>(y) / h;
      const float t =
          std::sin(f1 * (x * std::cos(a) + y * std::sin(a))) * std::sin(f2 * (x - y)) * (0.5f + 0.5f * fy);
      const bool edge = (x - ex) * 0.7f + (y - ey) > 0.0f;
      const float base[3] = {0.35f + 0.3f * fx, 0.45f + 0.2f * fy, 0.3f + 0.25f * (1 - fx) * fy};
      for (int k = 0; k < 3; ++k) {
        float v =
            base[k] + 0.12f * t * (k == 1 ? 1.0f : 0.6f) + (edge ? 0.12f : 0.0f) * (k == 2 ? -1.0f : 1.0f);
        p[3 * x + k] = std::clamp(v + noise(rng), 0.0f, 1.0f);
      }
    }
  }
  return img;
}

inline Image random_rgb(int w, int h, std::uint32_t seed) {
  Image img(w, h, 3, SampleType::f32);
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> u(0.0f, 1.0f);
  for (int y = 0; y < h; ++y)
    for (int i = 0; i < 3 * w; ++i) img.row<float>(y)[i] = u(rng);
  return img;
}

// Binary 8-bit PPM (P6) as RGB f32, or an empty image when the file is missing or not a P6.
inline Image load_ppm(const std::string& path) {
  std::FILE* f = std::fopen(path.c_str(), "rb");
  if (!f) return {};
  int w = 0, h = 0, maxval = 0;
  char magic[3] = {0, 0, 0};
  Image img;
  if (std::fscanf(f, "%2s %d %d %d", magic, &w, &h, &maxval) == 4 && std::string(magic) == "P6" &&
      maxval == 255 && w > 0 && h > 0 && std::fgetc(f) != EOF) {
    std::vector<unsigned char> bytes(static_cast<std::size_t>(w) * h * 3);
    if (std::fread(bytes.data(), 1, bytes.size(), f) == bytes.size()) {
      img = Image(w, h, 3, SampleType::f32);
      for (int y = 0; y < h; ++y)
        for (int i = 0; i < 3 * w; ++i)
          img.row<float>(y)[i] = bytes[static_cast<std::size_t>(y) * w * 3 + i] / 255.0f;
    }
  }
  std::fclose(f);
  return img;
}

// Exact area averaging of an f32 image (any channel count) to w x h; enlarging repeats pixels.
inline Image area_resize(const Image& src, int w, int h) {
  const int c = src.channels();
  Image dst(w, h, c, SampleType::f32);
  const double sx = static_cast<double>(src.width()) / w, sy = static_cast<double>(src.height()) / h;
  for (int y = 0; y < h; ++y) {
    const double y0 = y * sy, y1 = std::max((y + 1) * sy, y0 + 1e-9);
    for (int x = 0; x < w; ++x) {
      const double x0 = x * sx, x1 = std::max((x + 1) * sx, x0 + 1e-9);
      double acc[4] = {0, 0, 0, 0}, wsum = 0;
      for (int j = static_cast<int>(y0); j < std::min<int>(src.height(), static_cast<int>(std::ceil(y1)));
           ++j) {
        const double wy = std::min<double>(y1, j + 1) - std::max<double>(y0, j);
        if (wy <= 0) continue;
        for (int i = static_cast<int>(x0); i < std::min<int>(src.width(), static_cast<int>(std::ceil(x1)));
             ++i) {
          const double wx = std::min<double>(x1, i + 1) - std::max<double>(x0, i);
          if (wx <= 0) continue;
          for (int k = 0; k < c; ++k) acc[k] += wx * wy * src.row<float>(j)[c * i + k];
          wsum += wx * wy;
        }
      }
      for (int k = 0; k < c; ++k) dst.row<float>(y)[c * x + k] = static_cast<float>(acc[k] / wsum);
    }
  }
  return dst;
}

// A synthesis of `photo` scaled to target_width (height kept): the initial result is the scaled
// photo and the BackwardMap the scaling. `tmask` (u8, photo-sized, 255 = texture) may be empty
// (whole image); T-mask' is its scaled copy.
inline retarget::SynthesisInput scaled_input(const Image& photo, int target_width, const Image& tmask = {}) {
  retarget::SynthesisInput in;
  const int W = photo.width(), H = photo.height(), w = target_width;
  in.exemplar = photo;
  in.initial = area_resize(photo, w, H);
  Image map(w, H, 2, SampleType::f32);
  for (int y = 0; y < H; ++y)
    for (int x = 0; x < w; ++x) {
      map.row<float>(y)[2 * x] = static_cast<float>((x + 0.5) * W / w - 0.5);
      map.row<float>(y)[2 * x + 1] = static_cast<float>(y);
    }
  in.backward_map = std::move(map);
  if (!tmask.empty()) {
    in.exemplar_mask = tmask;
    Image f(W, H, 1, SampleType::f32);
    for (int y = 0; y < H; ++y)
      for (int x = 0; x < W; ++x) f.row<float>(y)[x] = tmask.row<std::uint8_t>(y)[x] ? 1.0f : 0.0f;
    const Image small = area_resize(f, w, H);
    Image mask(w, H, 1, SampleType::u8);
    for (int y = 0; y < H; ++y)
      for (int x = 0; x < w; ++x) mask.row<std::uint8_t>(y)[x] = small.row<float>(y)[x] >= 0.5f ? 255 : 0;
    in.initial_mask = std::move(mask);
  }
  return in;
}

// A T-region of about `fraction` of the photo: the pixels below a gently curved line.
inline Image lower_region(int w, int h, double fraction) {
  Image m(w, h, 1, SampleType::u8);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      const double line = (1.0 - fraction) * h + 0.06 * h * std::sin(6.28 * x / w);
      m.row<std::uint8_t>(y)[x] = y >= line ? 255 : 0;
    }
  return m;
}

}  // namespace cuda_inputs
