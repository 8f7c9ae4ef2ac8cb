// Mouse input over the canvas: wheel zoom around the cursor, pan (Space+drag or middle drag),
// painting strokes in the photo views, dragging the before/after divider; and the ImGui-drawn
// decorations on top of the GL canvas (the stroke being painted, the divider handle, hints).
// The canvas pixels themselves are drawn by CanvasRenderer. The stroke being dragged is UI
// state here; on release it becomes a CommitStroke command (one stroke = one undo step).
#pragma once

#include <span>
#include <string>

#include "commands.hpp"
#include "editor_state.hpp"
#include "stroke_builder.hpp"
#include "view_transform.hpp"

namespace studio {

struct CanvasGeometry {
  Rect photo;    // world rectangle of the photo (strokes live here)
  Rect compare;  // before/after: the span the divider moves over
  bool can_paint = false;
  bool split = false;
  std::string hint;        // centred text when there is nothing to show ("press R to run")
  std::string badge;       // corner text ("out of date", "level 2/3, iteration 4")
  std::string resolution;  // top-right corner: the size of what the view shows ("preview 640x853 ...")
  // Committed strokes the overlay texture does not show yet (it is rebuilt on a task): drawn
  // like the stroke in progress so nothing flickers between release and the new overlay.
  std::span<const retarget::Stroke> pending;
};

struct CanvasInfo {
  bool hovered = false;
  Vec2 cursor_world;  // world coordinates under the mouse
  bool show_brush = false;
};

class CanvasPanel {
 public:
  // `area` is the canvas in logical pixels (ImGui coordinates); `trail` holds every cursor
  // position since the last frame, so a fast stroke on a slow frame keeps its shape.
  CanvasInfo draw(const Rect& area, const CanvasGeometry& g, EditorState& editor, CommandQueue& out,
                  std::span<const Vec2> trail);
  bool dragging() const { return drag_ != Drag::none; }

 private:
  enum class Drag { none, paint, pan, divider };
  Drag drag_ = Drag::none;
  int drag_button_ = 0;
  StrokeBuilder stroke_;
  void draw_stroke(const retarget::Stroke& s, const ViewTransform& view, float ox, float oy) const;
};

}  // namespace studio
