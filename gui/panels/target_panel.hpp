// Target size (pixels or percent, aspect lock, live sliders), method, backend, run/cancel. The size and the
// parameters are document state and edited in place; the App notices the change and re-runs.
#pragma once

#include "commands.hpp"
#include "document.hpp"
#include "editor_state.hpp"
#include "panel_context.hpp"

namespace studio {

class TargetPanel {
 public:
  // `doc` is the open document (null: the panel shows itself disabled).
  void draw(const PanelContext& ctx, Document* doc, EditorState& editor, CommandQueue& out);

  Rect width_slider;  // where the width slider was last drawn, in window pixels (--stats prints it)
};

}  // namespace studio
