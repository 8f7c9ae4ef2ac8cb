// HelpPanel (see help_panel.hpp).
#include "help_panel.hpp"

#include <imgui.h>

namespace studio {

void HelpPanel::draw() {
  if (!visible) return;
  ImGui::SetNextWindowSize(ImVec2(420, 0), ImGuiCond_FirstUseEver);
  if (ImGui::Begin("Keyboard shortcuts", &visible, ImGuiWindowFlags_NoSavedSettings)) {
    const char* rows[][2] = {
        {"Ctrl+O / Ctrl+Shift+O", "open photo / session"},
        {"Ctrl+S / Ctrl+Shift+S", "save session / save session as"},
        {"Ctrl+E", "export the result"},
        {"Ctrl+Z / Ctrl+Shift+Z", "undo / redo a stroke"},
        {"B / E", "T-mask brush / eraser"},
        {"P / D", "protect / discard brush"},
        {"[ / ]", "smaller / larger brush"},
        {"Tab / Shift+Tab", "cycle the overlay (none, T-mask, saliency)"},
        {"1 .. 7", "views: original .. before/after"},
        {"F / Ctrl+1", "fit to window / 100%"},
        {"wheel, Space+drag, middle drag", "zoom at the cursor, pan"},
        {"R or Ctrl+Enter", "run"},
        {"Esc", "cancel the run"},
        {"Ctrl+Q", "quit"},
    };
    if (ImGui::BeginTable("keys", 2, ImGuiTableFlags_RowBg)) {
      for (const auto& r : rows) {
        ImGui::TableNextRow();
        ImGui::TableNextColumn();
        ImGui::TextUnformatted(r[0]);
        ImGui::TableNextColumn();
        ImGui::TextUnformatted(r[1]);
      }
      ImGui::EndTable();
    }
  }
  ImGui::End();
}

}  // namespace studio
