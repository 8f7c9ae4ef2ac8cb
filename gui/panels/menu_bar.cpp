// MenuBar (see menu_bar.hpp).
#include "menu_bar.hpp"

#include <imgui.h>

#include <string>

namespace studio {

float MenuBar::draw(const PanelContext& ctx, EditorState& editor, bool& show_help, CommandQueue& out) {
  float height = 0;
  if (!ImGui::BeginMainMenuBar()) return height;
  height = ImGui::GetWindowSize().y;
  const bool doc = ctx.doc != nullptr;
  const bool idle_files = ctx.loading.empty();
  if (ImGui::BeginMenu("File")) {
    if (ImGui::MenuItem("Open photo...", "Ctrl+O", false, idle_files)) post(out, Action::open_photo_dialog);
    if (ImGui::MenuItem("Open session...", "Ctrl+Shift+O", false, idle_files))
      post(out, Action::open_session_dialog);
    if (ImGui::BeginMenu("Open recent", ctx.recent && !ctx.recent->paths().empty() && idle_files)) {
      for (const auto& p : ctx.recent->paths())
        if (ImGui::MenuItem(p.filename().string().c_str(), nullptr)) post(out, OpenPath{p});
      ImGui::EndMenu();
    }
    ImGui::Separator();
    if (ImGui::MenuItem("Save session", "Ctrl+S", false, doc)) post(out, Action::save_session);
    if (ImGui::MenuItem("Save session as...", "Ctrl+Shift+S", false, doc))
      post(out, Action::save_session_as_dialog);
    if (ImGui::MenuItem("Export result...", "Ctrl+E", false, doc && ctx.has_result && ctx.exporting.empty()))
      post(out, Action::export_dialog);
    ImGui::Separator();
    if (ImGui::MenuItem("Quit", "Ctrl+Q")) post(out, Action::quit);
    ImGui::EndMenu();
  }
  if (ImGui::BeginMenu("Edit")) {
    if (ImGui::MenuItem("Undo stroke", "Ctrl+Z", false, doc && ctx.doc->history.can_undo()))
      post(out, Action::undo);
    if (ImGui::MenuItem("Redo stroke", "Ctrl+Shift+Z", false, doc && ctx.doc->history.can_redo()))
      post(out, Action::redo);
    ImGui::Separator();
    using retarget::StrokeTool;
    const std::pair<StrokeTool, const char*> tools[] = {{StrokeTool::tmask_add, "B"},
                                                        {StrokeTool::tmask_remove, "E"},
                                                        {StrokeTool::protect, "P"},
                                                        {StrokeTool::discard, "D"}};
    for (const auto& [tool, key] : tools)
      if (ImGui::MenuItem(tool_label(tool), key, editor.brush.tool == tool)) editor.brush.tool = tool;
    ImGui::EndMenu();
  }
  if (ImGui::BeginMenu("View")) {
    for (int i = 0; i < kViewCount; ++i) {
      const View v = static_cast<View>(i);
      const std::string key = std::to_string(i + 1);
      if (ImGui::MenuItem(view_label(v), key.c_str(), editor.view == v)) post(out, ShowView{v});
    }
    ImGui::Separator();
    if (ImGui::MenuItem("Next overlay", "Tab")) post(out, Action::cycle_overlay);
    if (ImGui::MenuItem("Fit to window", "F")) post(out, Action::fit);
    if (ImGui::MenuItem("Actual pixels (100%)", "Ctrl+1")) post(out, Action::zoom_actual);
    ImGui::MenuItem("Show painted strokes", nullptr, &editor.show_strokes);
    ImGui::EndMenu();
  }
  if (ImGui::BeginMenu("Run")) {
    const bool busy = ctx.engine && ctx.engine->busy();
    if (ImGui::MenuItem("Run", "R / Ctrl+Enter", false, doc)) post(out, Action::run);
    if (ImGui::MenuItem("Cancel", "Esc", false, busy)) post(out, Action::cancel);
    ImGui::MenuItem("Re-run after edits", nullptr, &editor.live_update);
    ImGui::EndMenu();
  }
  if (ImGui::BeginMenu("Help")) {
    ImGui::MenuItem("Keyboard shortcuts", nullptr, &show_help);
    ImGui::EndMenu();
  }
  ImGui::EndMainMenuBar();
  return height;
}

}  // namespace studio
