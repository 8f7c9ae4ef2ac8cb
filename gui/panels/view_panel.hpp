// View selection (original, overlays, results, before/after), overlay strength and zoom.
#pragma once

#include "commands.hpp"
#include "editor_state.hpp"
#include "panel_context.hpp"

namespace studio {

class ViewPanel {
 public:
  void draw(const PanelContext& ctx, EditorState& editor, CommandQueue& out);
};

}  // namespace studio
