// ViewPanel (see view_panel.hpp).
#include "view_panel.hpp"

#include <imgui.h>

namespace studio {

void ViewPanel::draw(const PanelContext& ctx, EditorState& editor, CommandQueue& out) {
  // Two columns with short names (the View menu has the long ones); the number is the shortcut.
  const char* names[kViewCount] = {"1 Original",       "2 T-mask", "3 Saliency",    "4 Initial",
                                   "5 Live synthesis", "6 Result", "7 Before/after"};
  for (int i = 0; i < kViewCount; ++i) {
    const View v = static_cast<View>(i);
    // What is not computed yet stays selectable: the canvas says what to do to get it.
    const bool available = v == View::original || v == View::tmask || v == View::saliency ? ctx.doc != nullptr
                           : v == View::initial                                           ? ctx.has_initial
                           : v == View::live ? ctx.has_preview || ctx.has_initial
                                             : ctx.has_result;
    if (i % 2 == 1) ImGui::SameLine(ImGui::GetContentRegionAvail().x * 0.5f + 8);
    if (!available) ImGui::PushStyleColor(ImGuiCol_Text, ImGui::GetStyleColorVec4(ImGuiCol_TextDisabled));
    if (ImGui::RadioButton(names[i], editor.view == v)) post(out, ShowView{v});
    if (!available) ImGui::PopStyleColor();
    if (ImGui::IsItemHovered()) ImGui::SetTooltip("%s", view_label(v));
  }
  ImGui::SliderFloat("Overlay", &editor.overlay_opacity, 0.0f, 1.0f, "%.2f");
  if (ImGui::IsItemHovered())
    ImGui::SetTooltip("Strength of the T-mask tint and the heat map (Tab cycles them)");
  if (ImGui::Button("Fit (F)")) post(out, Action::fit);
  ImGui::SameLine();
  if (ImGui::Button("100%")) post(out, Action::zoom_actual);
  ImGui::SameLine();
  ImGui::Text("zoom %.0f%%", editor.transform.zoom() * 100.0f);
  ImGui::Checkbox("Show painted strokes", &editor.show_strokes);
}

}  // namespace studio
