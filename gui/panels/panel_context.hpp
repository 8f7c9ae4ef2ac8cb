// What panels may read each frame: the document, the engine's state and a few facts the App
// works out once (is the result current, is a file being loaded). Panels keep only their own UI
// state; they edit the document's plain settings in place and queue Commands for everything else.
#pragma once

#include <string>

#include "document.hpp"
#include "engine_session.hpp"
#include "frame_stats.hpp"
#include "recent_files.hpp"
#include "view_transform.hpp"

namespace studio {

struct PanelContext {
  const Document* doc = nullptr;          // null until a photo is open
  const EngineSession* engine = nullptr;  // null until a photo is open
  const RecentFiles* recent = nullptr;
  const FrameStats* frames = nullptr;
  std::string loading;            // non-empty while a file is being opened: its name
  std::string exporting;          // non-empty while an export is being written
  bool analysis_current = false;  // T-mask and significance match the strokes
  bool result_current = false;    // the result matches strokes, target and method
  bool has_result = false;        // some result (maybe out of date) can be shown
  bool has_initial = false;
  bool has_preview = false;
  bool cuda_available = false;
  std::string cuda_note;  // why not, for the backend menu
  Vec2 cursor_world;      // photo pixel under the mouse
  bool cursor_on_canvas = false;
  std::string status;  // one line: what the engine is doing
};

}  // namespace studio
