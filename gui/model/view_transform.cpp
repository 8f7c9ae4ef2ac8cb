// ViewTransform: zoom around a point, pan, fit (see view_transform.hpp).
#include "view_transform.hpp"

#include <algorithm>

namespace studio {

Rect united(const Rect& a, const Rect& b) {
  const float x0 = std::min(a.x, b.x), y0 = std::min(a.y, b.y);
  const float x1 = std::max(a.x + a.w, b.x + b.w), y1 = std::max(a.y + a.h, b.y + b.h);
  return {x0, y0, x1 - x0, y1 - y0};
}

void ViewTransform::zoom_at(Vec2 canvas_point, float factor) {
  set_zoom_at(canvas_point, zoom_ * factor);
}

void ViewTransform::set_zoom_at(Vec2 canvas_point, float zoom) {
  const Vec2 anchor = to_world(canvas_point);
  zoom_ = std::clamp(zoom, kMinZoom, kMaxZoom);
  offset_ = {canvas_point.x - anchor.x * zoom_, canvas_point.y - anchor.y * zoom_};
}

void ViewTransform::pan(Vec2 d) {
  offset_.x += d.x;
  offset_.y += d.y;
}

void ViewTransform::fit(const Rect& world, Vec2 canvas, float margin) {
  if (world.w <= 0 || world.h <= 0 || canvas.x <= 0 || canvas.y <= 0) return;
  const float aw = std::max(1.0f, canvas.x - 2 * margin), ah = std::max(1.0f, canvas.y - 2 * margin);
  zoom_ = std::clamp(std::min(aw / world.w, ah / world.h), kMinZoom, kMaxZoom);
  offset_ = {canvas.x / 2 - (world.x + world.w / 2) * zoom_, canvas.y / 2 - (world.y + world.h / 2) * zoom_};
}

}  // namespace studio
