// Target size (pixels or percent, aspect lock), method, backend, run/cancel. The size and the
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
};

}  // namespace studio
