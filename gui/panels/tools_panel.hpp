// Brush tools: T-mask brush / eraser, protect, discard; size and hardness; undo/redo buttons.
// Edits the BrushSettings in place (they are editor state, not document state).
#pragma once

#include "commands.hpp"
#include "editor_state.hpp"
#include "panel_context.hpp"

namespace studio {

class ToolsPanel {
 public:
  void draw(const PanelContext& ctx, EditorState& editor, CommandQueue& out);
};

}  // namespace studio
