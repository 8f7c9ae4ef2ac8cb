// Stroke overlay rasterization (see stroke_overlay.hpp), over each stroke's bounding box only.
#include "stroke_overlay.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>

namespace studio {

float overlay_scale(int photo_width, int photo_height, int max_side) {
  const int side = std::max(photo_width, photo_height);
  return side <= max_side ? 1.0f : static_cast<float>(max_side) / side;
}

void paint_overlay(retarget::Image& overlay, const retarget::Stroke& stroke, float scale) {
  if (stroke.points.empty()) return;
  float x0 = stroke.points[0].x, x1 = x0, y0 = stroke.points[0].y, y1 = y0;
  for (const auto& p : stroke.points) {
    x0 = std::min(x0, p.x);
    x1 = std::max(x1, p.x);
    y0 = std::min(y0, p.y);
    y1 = std::max(y1, p.y);
  }
  const float r = stroke.radius + 1;
  const int ix0 = std::max(0, static_cast<int>(std::floor((x0 - r) * scale)));
  const int iy0 = std::max(0, static_cast<int>(std::floor((y0 - r) * scale)));
  const int ix1 = std::min(overlay.width() - 1, static_cast<int>(std::ceil((x1 + r) * scale)));
  const int iy1 = std::min(overlay.height() - 1, static_cast<int>(std::ceil((y1 + r) * scale)));
  const int channel = static_cast<int>(stroke.tool);  // tmask_add, tmask_remove, protect, discard
  const int opposite = channel ^ 1;                   // add <-> remove, protect <-> discard
  for (int y = iy0; y <= iy1; ++y) {
    std::uint8_t* row = overlay.row<std::uint8_t>(y);
    for (int x = ix0; x <= ix1; ++x) {
      const float c = retarget::stroke_coverage(stroke, static_cast<float>(x), static_cast<float>(y), scale);
      if (c <= 0) continue;
      std::uint8_t* px = row + 4 * x;
      const int v = static_cast<int>(std::lround(c * 255));
      px[channel] = static_cast<std::uint8_t>(std::max<int>(px[channel], v));
      px[opposite] = static_cast<std::uint8_t>(std::lround(px[opposite] * (1.0f - c)));
    }
  }
}

retarget::Image stroke_overlay(const std::vector<retarget::Stroke>& strokes, int photo_width,
                               int photo_height, int max_side) {
  const float scale = overlay_scale(photo_width, photo_height, max_side);
  const int w = std::max(1, static_cast<int>(std::lround(photo_width * scale)));
  const int h = std::max(1, static_cast<int>(std::lround(photo_height * scale)));
  retarget::Image overlay(w, h, 4, retarget::SampleType::u8);
  for (const auto& s : strokes) paint_overlay(overlay, s, scale);
  return overlay;
}

}  // namespace studio
