// The status bar along the bottom: file, sizes, zoom, cursor position, engine state and the
// frame time (the UI's promise: under 20 ms while the engine works).
#pragma once

#include "editor_state.hpp"
#include "panel_context.hpp"

namespace studio {

class StatusBar {
 public:
  static float height();  // logical pixels
  void draw(const PanelContext& ctx, const EditorState& editor);
};

}  // namespace studio
