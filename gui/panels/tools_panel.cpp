// ToolsPanel (see tools_panel.hpp).
#include "tools_panel.hpp"

#include <imgui.h>

#include <string>

namespace studio {

void ToolsPanel::draw(const PanelContext& ctx, EditorState& editor, CommandQueue& out) {
  using retarget::StrokeTool;
  struct Item {
    StrokeTool tool;
    const char* key;
    const char* help;
  };
  const Item items[] = {
      {StrokeTool::tmask_add, "B", "Paint texture into the T-mask: these pixels are re-synthesized"},
      {StrokeTool::tmask_remove, "E", "Erase texture from the T-mask: these pixels are kept as structure"},
      {StrokeTool::protect, "P", "Significance 1: never carved or cropped away"},
      {StrokeTool::discard, "D", "Significance 0: removed first"},
  };
  // Two columns of tools; the label carries the shortcut so the panel teaches the keys.
  for (int i = 0; i < 4; ++i) {
    const Item& it = items[i];
    const std::string label = std::string(tool_label(it.tool)) + " (" + it.key + ")";
    if (i % 2 == 1) ImGui::SameLine(ImGui::GetContentRegionAvail().x * 0.5f + 8);
    if (ImGui::RadioButton(label.c_str(), editor.brush.tool == it.tool)) editor.brush.tool = it.tool;
    if (ImGui::IsItemHovered()) ImGui::SetTooltip("%s", it.help);
  }
  ImGui::SliderFloat("Size", &editor.brush.radius, BrushSettings::kMinRadius, BrushSettings::kMaxRadius,
                     "%.1f px", ImGuiSliderFlags_Logarithmic);
  if (ImGui::IsItemHovered()) ImGui::SetTooltip("Brush radius in photo pixels ([ and ] change it)");
  ImGui::SliderFloat("Hardness", &editor.brush.hardness, 0.0f, 1.0f, "%.2f");
  if (ImGui::IsItemHovered()) ImGui::SetTooltip("Fraction of the radius painted at full strength");

  const bool doc = ctx.doc != nullptr;
  ImGui::BeginDisabled(!doc || !ctx.doc->history.can_undo());
  if (ImGui::Button("Undo")) post(out, Action::undo);
  ImGui::EndDisabled();
  ImGui::SameLine();
  ImGui::BeginDisabled(!doc || !ctx.doc->history.can_redo());
  if (ImGui::Button("Redo")) post(out, Action::redo);
  ImGui::EndDisabled();
  if (doc) {
    ImGui::SameLine();
    ImGui::TextDisabled("%zu stroke(s), %zu to redo", ctx.doc->history.undo_steps(),
                        ctx.doc->history.redo_steps());
  }
}

}  // namespace studio
