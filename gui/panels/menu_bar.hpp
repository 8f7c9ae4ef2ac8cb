// The main menu bar: File, Edit, View, Run, Help. Every item shows its shortcut and queues the
// same Command the shortcut does, so menu and keyboard can never disagree.
#pragma once

#include "commands.hpp"
#include "editor_state.hpp"
#include "panel_context.hpp"

namespace studio {

class MenuBar {
 public:
  // `show_help` toggles the shortcuts window. Returns the menu bar's height (logical pixels).
  float draw(const PanelContext& ctx, EditorState& editor, bool& show_help, CommandQueue& out);
};

}  // namespace studio
