// What the editor shows and which tool is in hand: the views of the canvas, the brush settings and
// the canvas's zoom/pan. Editor state, not document state: none of it goes into a session.
#pragma once

#include <optional>
#include <string>

#include "retarget/strokes.hpp"
#include "view_transform.hpp"

namespace studio {

enum class View { original, tmask, saliency, initial, live, result, split };
constexpr int kViewCount = 7;

const char* view_name(View v);   // "original", "tmask", ... (command line, screenshots)
const char* view_label(View v);  // "T-mask overlay", ... (menus)
std::optional<View> parse_view(const std::string& name);
// The photo-sized views, where brushes paint; the others show target-sized images.
bool is_photo_view(View v);
// Tab: original -> T-mask -> saliency -> original (the overlays over the photo); from any
// target-sized view it goes back to the photo.
View next_overlay(View v, bool backwards = false);

const char* tool_label(retarget::StrokeTool t);

struct BrushSettings {
  retarget::StrokeTool tool = retarget::StrokeTool::tmask_add;
  float radius = 20.0f;   // photo pixels (what a stroke stores)
  float hardness = 0.8f;  // 0..1
  static constexpr float kMinRadius = 0.5f, kMaxRadius = 2000.0f;
  // '[' and ']': a multiplicative step feels the same at every size.
  void smaller() { radius = radius / 1.25f < kMinRadius ? kMinRadius : radius / 1.25f; }
  void larger() { radius = radius * 1.25f > kMaxRadius ? kMaxRadius : radius * 1.25f; }
};

struct EditorState {
  View view = View::tmask;
  BrushSettings brush;
  float overlay_opacity = 0.55f;  // T-mask tint and heat map over the photo
  bool show_strokes = true;       // tint the painted strokes over the photo views
  bool live_update = true;        // after the first Run, edits and new sizes re-run the result
  bool size_dragging = false;     // a size slider is held (the Target panel sets it every frame)
  float split = 0.5f;             // before/after divider, fraction of the compared width
  ViewTransform transform;
  bool fit_pending = true;  // fit on the next frame (new photo, new view geometry, F)
};

}  // namespace studio
