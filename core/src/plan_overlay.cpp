// Draws an OpPlan on its source image. It replays the plan op by op on a coordinate image with
// nearest resampling, so every pixel of every intermediate image knows which source pixel it is;
// seam pixels are then marked at those source positions.
#include "retarget/plan_overlay.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <variant>

#include "retarget/error.hpp"

namespace retarget {
namespace {

Image coordinate_image(int width, int height) {
  Image coords(width, height, 2, SampleType::f32);
  for (int y = 0; y < height; ++y) {
    float* row = coords.row<float>(y);
    for (int x = 0; x < width; ++x) {
      row[2 * x] = static_cast<float>(x);
      row[2 * x + 1] = static_cast<float>(y);
    }
  }
  return coords;
}

// Source pixel under pixel (x, y) of the current coordinate image.
void source_of(const Image& coords, int x, int y, int& sx, int& sy) {
  const float* p = coords.row<float>(y) + 2 * x;
  sx = static_cast<int>(std::lround(p[0]));
  sy = static_cast<int>(std::lround(p[1]));
}

void paint(Image& rgb, int x, int y, std::uint8_t r, std::uint8_t g, std::uint8_t b) {
  if (x < 0 || y < 0 || x >= rgb.width() || y >= rgb.height()) return;
  std::uint8_t* p = rgb.row<std::uint8_t>(y) + 3 * x;
  p[0] = r;
  p[1] = g;
  p[2] = b;
}

Image to_rgb8(const Image& source) {
  const Image src8 = convert(source, SampleType::u8);
  Image rgb(src8.width(), src8.height(), 3, SampleType::u8);
  const int c = src8.channels();
  for (int y = 0; y < src8.height(); ++y) {
    const std::uint8_t* s = src8.row<std::uint8_t>(y);
    std::uint8_t* d = rgb.row<std::uint8_t>(y);
    for (int x = 0; x < src8.width(); ++x) {
      const bool grey = c < 3;
      d[3 * x] = s[c * x];
      d[3 * x + 1] = grey ? s[c * x] : s[c * x + 1];
      d[3 * x + 2] = grey ? s[c * x] : s[c * x + 2];
    }
  }
  return rgb;
}

}  // namespace

Image draw_plan(const OpPlan& plan, const Image& source) {
  if (source.width() != plan.source_width || source.height() != plan.source_height)
    throw Error(ErrorKind::usage, "draw_plan: image is " + std::to_string(source.width()) + "x" +
                                      std::to_string(source.height()) + ", the plan's source is " +
                                      std::to_string(plan.source_width) + "x" +
                                      std::to_string(plan.source_height));
  Image rgb = to_rgb8(source);
  Image coords = coordinate_image(plan.source_width, plan.source_height);

  for (const Op& op : plan.ops) {
    if (const auto* crop = std::get_if<CropOp>(&op)) {
      // Darken every source pixel still visible before the crop that falls outside its window.
      for (int y = 0; y < coords.height(); ++y)
        for (int x = 0; x < coords.width(); ++x) {
          if (x >= crop->x && x < crop->x + crop->width && y >= crop->y && y < crop->y + crop->height)
            continue;
          int sx, sy;
          source_of(coords, x, y, sx, sy);
          std::uint8_t* p = rgb.row<std::uint8_t>(sy) + 3 * sx;
          for (int k = 0; k < 3; ++k) p[k] = static_cast<std::uint8_t>(p[k] / 3);
        }
    } else if (const auto* seams = std::get_if<SeamOp>(&op)) {
      // Sequential removal seams are drawn one at a time on the image they were found on;
      // insertion seams all refer to the image before the op.
      OpPlan step;
      const bool horizontal = seams->axis == Axis::height;
      for (std::size_t i = 0; i < seams->seams.size(); ++i) {
        const Seam& seam = seams->seams[i];
        for (std::size_t t = 0; t < seam.size(); ++t) {
          const int x = horizontal ? static_cast<int>(t) : seam[t];
          const int y = horizontal ? seam[t] : static_cast<int>(t);
          if (x < 0 || y < 0 || x >= coords.width() || y >= coords.height()) continue;
          int sx, sy;
          source_of(coords, x, y, sx, sy);
          if (seams->insert)
            paint(rgb, sx, sy, 40, 220, 60);
          else
            paint(rgb, sx, sy, 230, 30, 30);
        }
        if (!seams->insert) {
          step = OpPlan{coords.width(), coords.height(), 0, 0, "", {}, 0.0};
          step.target_width = coords.width() - (horizontal ? 0 : 1);
          step.target_height = coords.height() - (horizontal ? 1 : 0);
          step.ops.push_back(SeamOp{seams->axis, false, {seam}});
          coords = apply_plan(step, coords, Resample::nearest);
        }
      }
      if (seams->insert) {
        step = OpPlan{coords.width(), coords.height(), 0, 0, "", {op}, 0.0};
        const int n = static_cast<int>(seams->seams.size());
        step.target_width = coords.width() + (horizontal ? 0 : n);
        step.target_height = coords.height() + (horizontal ? n : 0);
        coords = apply_plan(step, coords, Resample::nearest);
      }
    } else {
      // Scaling moves no content in or out; replay it so later ops see the right coordinates.
      const auto& scale = std::get<ScaleOp>(op);
      OpPlan step{coords.width(), coords.height(), scale.width, scale.height, "", {op}, 0.0};
      coords = apply_plan(step, coords, Resample::nearest);
    }
  }
  return rgb;
}

}  // namespace retarget
