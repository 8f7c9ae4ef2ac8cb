// What panels and shortcuts ask the application to do. Panels hold only UI state: they read the
// document, edit plain settings in place, and queue a Command for anything that touches files,
// the history or the engine; the App carries the queue out once per frame, after the UI pass.
#pragma once

#include <filesystem>
#include <type_traits>
#include <utility>
#include <variant>
#include <vector>

#include "editor_state.hpp"
#include "retarget/strokes.hpp"

namespace studio {

enum class Action {
  open_photo_dialog,
  open_session_dialog,
  save_session,  // to the session's file, or the photo's sidecar when it has none yet
  save_session_as_dialog,
  export_dialog,
  undo,
  redo,
  run,
  cancel,
  fit,
  zoom_actual,  // 100%
  cycle_overlay,
  cycle_overlay_back,
  brush_smaller,
  brush_larger,
  tool_tmask_add,
  tool_tmask_remove,
  tool_protect,
  tool_discard,
  quit,                     // asks first when there are unsaved strokes or settings
  quit_discarding_changes,  // the user said so
  restore_recovered,        // the unsaved changes recovered after a crash, on offer
};

struct OpenPath {  // a photo, or a session when it ends in .json
  std::filesystem::path path;
  bool discard_changes = false;  // the user said so: the open document's unsaved edits may go
};
struct SaveSessionTo {
  std::filesystem::path path;
  bool overwrite = false;  // the dialog asked already
};
struct ExportTo {
  std::filesystem::path path;
  int quality = 95;
  bool overwrite = false;  // the dialog asked already
};
struct CommitStroke {
  retarget::Stroke stroke;
};
struct ShowView {
  View view;
};

using Command = std::variant<Action, OpenPath, SaveSessionTo, ExportTo, CommitStroke, ShowView>;
using CommandQueue = std::vector<Command>;

// Queues a command, constructing the variant in place. (Converting a temporary instead trips a
// false -Wmaybe-uninitialized in GCC 12's std::variant at -O2 and above.)
template <class T>
void post(CommandQueue& queue, T&& command) {
  if constexpr (std::is_same_v<std::decay_t<T>, Command>)
    queue.push_back(std::forward<T>(command));
  else
    queue.emplace_back(std::in_place_type<std::decay_t<T>>, std::forward<T>(command));
}

}  // namespace studio
