// The shortcut table (see shortcuts.hpp). GLFW is included for its key constants only.
#include "shortcuts.hpp"

#define GLFW_INCLUDE_NONE
#include <GLFW/glfw3.h>

namespace studio {

std::optional<Command> shortcut_for(const KeyChord& c) {
  if (c.alt) return std::nullopt;
  if (c.ctrl) {
    switch (c.key) {
      case GLFW_KEY_O:
        return c.shift ? Command{Action::open_session_dialog} : Command{Action::open_photo_dialog};
      case GLFW_KEY_S:
        return c.shift ? Command{Action::save_session_as_dialog} : Command{Action::save_session};
      case GLFW_KEY_E: return Command{Action::export_dialog};
      case GLFW_KEY_Z: return c.shift ? Command{Action::redo} : Command{Action::undo};
      case GLFW_KEY_Y: return Command{Action::redo};
      case GLFW_KEY_ENTER:
      case GLFW_KEY_KP_ENTER: return Command{Action::run};
      case GLFW_KEY_Q: return Command{Action::quit};
      case GLFW_KEY_0: return Command{Action::fit};
      case GLFW_KEY_1: return Command{Action::zoom_actual};
      default: return std::nullopt;
    }
  }
  if (c.key == GLFW_KEY_TAB) return Command{c.shift ? Action::cycle_overlay_back : Action::cycle_overlay};
  if (c.shift) return std::nullopt;
  switch (c.key) {
    case GLFW_KEY_B: return Command{Action::tool_tmask_add};
    case GLFW_KEY_E: return Command{Action::tool_tmask_remove};
    case GLFW_KEY_P: return Command{Action::tool_protect};
    case GLFW_KEY_D: return Command{Action::tool_discard};
    case GLFW_KEY_LEFT_BRACKET: return Command{Action::brush_smaller};
    case GLFW_KEY_RIGHT_BRACKET: return Command{Action::brush_larger};
    case GLFW_KEY_F: return Command{Action::fit};
    case GLFW_KEY_R: return Command{Action::run};
    case GLFW_KEY_ESCAPE: return Command{Action::cancel};
    default: break;
  }
  if (c.key >= GLFW_KEY_1 && c.key < GLFW_KEY_1 + kViewCount)
    return Command{ShowView{static_cast<View>(c.key - GLFW_KEY_1)}};
  return std::nullopt;
}

std::span<const int> shortcut_keys() {
  static constexpr int kKeys[] = {GLFW_KEY_O,
                                  GLFW_KEY_S,
                                  GLFW_KEY_E,
                                  GLFW_KEY_Z,
                                  GLFW_KEY_Y,
                                  GLFW_KEY_ENTER,
                                  GLFW_KEY_KP_ENTER,
                                  GLFW_KEY_Q,
                                  GLFW_KEY_0,
                                  GLFW_KEY_1,
                                  GLFW_KEY_2,
                                  GLFW_KEY_3,
                                  GLFW_KEY_4,
                                  GLFW_KEY_5,
                                  GLFW_KEY_6,
                                  GLFW_KEY_7,
                                  GLFW_KEY_TAB,
                                  GLFW_KEY_B,
                                  GLFW_KEY_P,
                                  GLFW_KEY_D,
                                  GLFW_KEY_LEFT_BRACKET,
                                  GLFW_KEY_RIGHT_BRACKET,
                                  GLFW_KEY_F,
                                  GLFW_KEY_R,
                                  GLFW_KEY_ESCAPE};
  return kKeys;
}

}  // namespace studio
