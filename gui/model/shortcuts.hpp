// The keyboard shortcuts, as a pure table from (GLFW key, modifiers) to a Command, so that the
// bindings are unit-tested and listed in one place (the user guide copies this table).
// The App asks only when no ImGui text field has the keyboard and no dialog is open.
#pragma once

#include <optional>
#include <span>

#include "commands.hpp"

namespace studio {

struct KeyChord {
  int key = 0;  // GLFW_KEY_*
  bool ctrl = false, shift = false, alt = false;
};

std::optional<Command> shortcut_for(const KeyChord& chord);

// Keys shortcut_for() may answer, for the App's per-frame "was it pressed" scan.
std::span<const int> shortcut_keys();  // immutable table

}  // namespace studio
