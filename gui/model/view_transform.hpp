// Zoom and pan of the canvas: maps "world" coordinates (photo pixels; target-sized images are
// centred on the photo's frame) to canvas pixels and back. Plain math, unit-tested.
#pragma once

namespace studio {

struct Vec2 {
  float x = 0, y = 0;
};

struct Rect {
  float x = 0, y = 0, w = 0, h = 0;
  bool contains(Vec2 p) const { return p.x >= x && p.y >= y && p.x < x + w && p.y < y + h; }
};

// The smallest rectangle holding both.
Rect united(const Rect& a, const Rect& b);

class ViewTransform {
 public:
  static constexpr float kMinZoom = 1.0f / 64.0f;
  static constexpr float kMaxZoom = 64.0f;

  float zoom() const { return zoom_; }     // canvas pixels per world pixel
  Vec2 offset() const { return offset_; }  // canvas position of world (0, 0)

  Vec2 to_canvas(Vec2 world) const { return {offset_.x + world.x * zoom_, offset_.y + world.y * zoom_}; }
  Vec2 to_world(Vec2 canvas) const {
    return {(canvas.x - offset_.x) / zoom_, (canvas.y - offset_.y) / zoom_};
  }

  // Multiplies the zoom by `factor` (clamped), keeping the world point under `canvas_point` fixed:
  // zooming with the wheel around the cursor.
  void zoom_at(Vec2 canvas_point, float factor);
  // Sets an absolute zoom around a point (e.g. 100% around the canvas centre).
  void set_zoom_at(Vec2 canvas_point, float zoom);
  void pan(Vec2 canvas_delta);
  // Fits `world` into a canvas of the given size with `margin` canvas pixels on each side, centred.
  void fit(const Rect& world, Vec2 canvas_size, float margin = 16.0f);
  // The same view in units `s` times smaller (logical -> framebuffer pixels on a HiDPI screen).
  ViewTransform scaled(float s) const {
    ViewTransform t = *this;
    t.zoom_ *= s;
    t.offset_ = {offset_.x * s, offset_.y * s};
    return t;
  }

 private:
  float zoom_ = 1.0f;
  Vec2 offset_;
};

}  // namespace studio
