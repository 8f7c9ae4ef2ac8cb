// Stroke rasterization: distance to the brush path, a hardness profile, bounding-box traversal.
#include "retarget/strokes.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <string>

#include "retarget/error.hpp"

namespace retarget {
namespace {

float segment_distance(float px, float py, const StrokePoint& a, const StrokePoint& b) {
  const float dx = b.x - a.x, dy = b.y - a.y;
  const float len2 = dx * dx + dy * dy;
  float t = len2 > 0 ? ((px - a.x) * dx + (py - a.y) * dy) / len2 : 0.0f;
  t = std::clamp(t, 0.0f, 1.0f);
  const float ex = a.x + t * dx - px, ey = a.y + t * dy - py;
  return std::sqrt(ex * ex + ey * ey);
}

struct Box {
  int x0, y0, x1, y1;  // inclusive-exclusive, clamped to the mask
  bool empty() const { return x0 >= x1 || y0 >= y1; }
};

Box bounding_box(const Stroke& s, float scale, int width, int height) {
  float lo_x = 1e30f, lo_y = 1e30f, hi_x = -1e30f, hi_y = -1e30f;
  for (const auto& p : s.points) {
    lo_x = std::min(lo_x, p.x);
    lo_y = std::min(lo_y, p.y);
    hi_x = std::max(hi_x, p.x);
    hi_y = std::max(hi_y, p.y);
  }
  const float r = s.radius;
  auto clampi = [](float v, int hi) { return static_cast<int>(std::clamp(v, 0.0f, static_cast<float>(hi))); };
  return {clampi(std::floor((lo_x - r) * scale), width), clampi(std::floor((lo_y - r) * scale), height),
          clampi(std::ceil((hi_x + r) * scale) + 1, width),
          clampi(std::ceil((hi_y + r) * scale) + 1, height)};
}

void check_map(const Image* map, SampleType type, const char* what) {
  if (map && !map->empty() && (map->channels() != 1 || map->type() != type))
    throw Error(ErrorKind::usage, std::string("apply_strokes: the ") + what + " must be a 1-channel " +
                                      (type == SampleType::u8 ? "u8" : "f32") + " image");
}

}  // namespace

float stroke_coverage(const Stroke& stroke, float mask_x, float mask_y, float scale) {
  if (stroke.points.empty() || stroke.radius <= 0 || scale <= 0) return 0.0f;
  // Work in photo pixels so the brush profile does not depend on the mask resolution.
  const float px = mask_x / scale, py = mask_y / scale;
  float d = 1e30f;
  if (stroke.points.size() == 1) d = segment_distance(px, py, stroke.points[0], stroke.points[0]);
  for (std::size_t i = 1; i < stroke.points.size(); ++i)
    d = std::min(d, segment_distance(px, py, stroke.points[i - 1], stroke.points[i]));
  const float r = stroke.radius;
  const float core = std::clamp(stroke.hardness, 0.0f, 1.0f) * r;
  if (d <= core) return 1.0f;
  if (d >= r) return 0.0f;
  return (r - d) / (r - core);
}

void apply_strokes(const std::vector<Stroke>& strokes, float scale, Image* tmask, Image* significance) {
  check_map(tmask, SampleType::u8, "T-mask");
  check_map(significance, SampleType::f32, "significance map");
  if (tmask && significance && !tmask->empty() && !significance->empty() &&
      (tmask->width() != significance->width() || tmask->height() != significance->height()))
    throw Error(ErrorKind::usage, "apply_strokes: the T-mask and the significance map differ in size");
  for (const Stroke& s : strokes) {
    const bool t_tool = s.tool == StrokeTool::tmask_add || s.tool == StrokeTool::tmask_remove;
    Image* target = t_tool ? tmask : significance;
    if (!target || target->empty()) continue;
    const Box box = bounding_box(s, scale, target->width(), target->height());
    if (box.empty()) continue;
    for (int y = box.y0; y < box.y1; ++y)
      for (int x = box.x0; x < box.x1; ++x) {
        const float c = stroke_coverage(s, static_cast<float>(x), static_cast<float>(y), scale);
        if (c <= 0) continue;
        switch (s.tool) {
          case StrokeTool::tmask_add:
            if (c >= 0.5f) target->row<std::uint8_t>(y)[x] = 255;
            break;
          case StrokeTool::tmask_remove:
            if (c >= 0.5f) target->row<std::uint8_t>(y)[x] = 0;
            break;
          case StrokeTool::protect: {
            float& v = target->row<float>(y)[x];
            v = c >= 1.0f ? 1.0f : v + c * (1.0f - v);
            break;
          }
          case StrokeTool::discard: {
            float& v = target->row<float>(y)[x];
            v = c >= 1.0f ? 0.0f : v * (1.0f - c);
            break;
          }
        }
      }
  }
}

Image rasterize_strokes(const std::vector<Stroke>& strokes, int width, int height, float scale) {
  Image mask(width, height, 1, SampleType::u8);
  for (const Stroke& s : strokes) {
    const Box box = bounding_box(s, scale, width, height);
    for (int y = box.y0; y < box.y1; ++y)
      for (int x = box.x0; x < box.x1; ++x) {
        const float c = stroke_coverage(s, static_cast<float>(x), static_cast<float>(y), scale);
        auto& m = mask.row<std::uint8_t>(y)[x];
        m = std::max(m, static_cast<std::uint8_t>(std::lround(c * 255.0f)));
      }
  }
  return mask;
}

}  // namespace retarget
