// StrokeBuilder: point thinning of a brush drag (see stroke_builder.hpp).
#include "stroke_builder.hpp"

#include <algorithm>
#include <cmath>
#include <utility>

namespace studio {

void StrokeBuilder::begin(retarget::StrokeTool tool, float radius, float hardness, float x, float y) {
  stroke_ = {};
  stroke_.tool = tool;
  stroke_.radius = std::max(0.5f, radius);
  stroke_.hardness = std::clamp(hardness, 0.0f, 1.0f);
  stroke_.points.push_back({x, y});
  active_ = true;
}

void StrokeBuilder::add(float x, float y) {
  if (!active_) return;
  const retarget::StrokePoint& last = stroke_.points.back();
  const float spacing = std::max(0.5f, stroke_.radius * kSpacing);
  if (std::hypot(x - last.x, y - last.y) >= spacing) stroke_.points.push_back({x, y});
}

std::optional<retarget::Stroke> StrokeBuilder::finish(float x, float y) {
  if (!active_) return std::nullopt;
  active_ = false;
  const retarget::StrokePoint& last = stroke_.points.back();
  if (x != last.x || y != last.y) stroke_.points.push_back({x, y});
  return std::move(stroke_);
}

}  // namespace studio
