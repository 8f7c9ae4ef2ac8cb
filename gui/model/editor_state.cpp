// Names of views and tools (see editor_state.hpp).
#include "editor_state.hpp"

#include <array>

namespace studio {
namespace {
constexpr std::array<const char*, kViewCount> kNames = {"original", "tmask",  "saliency", "initial",
                                                        "live",     "result", "split"};
constexpr std::array<const char*, kViewCount> kLabels = {
    "Original",       "T-mask overlay", "Saliency heat map", "Initial result (multi-operator)",
    "Live synthesis", "Result",         "Before / after"};
}  // namespace

const char* view_name(View v) {
  return kNames[static_cast<int>(v)];
}
const char* view_label(View v) {
  return kLabels[static_cast<int>(v)];
}

std::optional<View> parse_view(const std::string& name) {
  for (int i = 0; i < kViewCount; ++i)
    if (name == kNames[i]) return static_cast<View>(i);
  if (name == "mask" || name == "t-mask") return View::tmask;
  if (name == "significance" || name == "heat") return View::saliency;
  if (name == "before-after" || name == "compare") return View::split;
  return std::nullopt;
}

bool is_photo_view(View v) {
  return v == View::original || v == View::tmask || v == View::saliency;
}

View next_overlay(View v, bool backwards) {
  switch (v) {
    case View::original: return backwards ? View::saliency : View::tmask;
    case View::tmask: return backwards ? View::original : View::saliency;
    case View::saliency: return backwards ? View::tmask : View::original;
    default: return View::original;
  }
}

const char* tool_label(retarget::StrokeTool t) {
  switch (t) {
    case retarget::StrokeTool::tmask_add: return "T-mask brush";
    case retarget::StrokeTool::tmask_remove: return "T-mask eraser";
    case retarget::StrokeTool::protect: return "Protect";
    case retarget::StrokeTool::discard: return "Discard";
  }
  return "";
}

}  // namespace studio
