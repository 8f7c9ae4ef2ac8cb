// TargetPanel (see target_panel.hpp).
#include "target_panel.hpp"

#include <imgui.h>

namespace studio {

void TargetPanel::draw(const PanelContext& ctx, Document* doc, EditorState& editor, CommandQueue& out) {
  ImGui::BeginDisabled(doc == nullptr);
  TargetSize dummy;
  TargetSize& t = doc ? doc->target : dummy;

  int unit = t.unit() == SizeUnit::pixels ? 0 : 1;
  ImGui::TextUnformatted("Unit");
  ImGui::SameLine();
  if (ImGui::RadioButton("px", &unit, 0)) t.set_unit(SizeUnit::pixels);
  ImGui::SameLine();
  if (ImGui::RadioButton("%", &unit, 1)) t.set_unit(SizeUnit::percent);
  ImGui::SameLine();
  bool lock = t.aspect_locked();
  if (ImGui::Checkbox("Lock aspect", &lock)) t.set_aspect_locked(lock);

  ImGui::PushItemWidth(130);
  if (t.unit() == SizeUnit::pixels) {
    int w = t.width_px(), h = t.height_px();
    if (ImGui::InputInt("Width##px", &w, 1, 10)) t.set_width_px(w);
    if (ImGui::InputInt("Height##px", &h, 1, 10)) t.set_height_px(h);
  } else {
    double w = t.width_percent(), h = t.height_percent();
    if (ImGui::InputDouble("Width %", &w, 1.0, 10.0, "%.2f")) t.set_width_percent(w);
    if (ImGui::InputDouble("Height %", &h, 1.0, 10.0, "%.2f")) t.set_height_percent(h);
  }
  ImGui::PopItemWidth();
  // Live size: while a slider is held the result view follows as a multi-operator sketch, and the
  // synthesis runs once the size rests. Ctrl+click types a value; the fields above take 1..400%.
  ImGui::PushItemWidth(-1);
  float wp = static_cast<float>(t.width_percent()), hp = static_cast<float>(t.height_percent());
  if (ImGui::SliderFloat("##width_slider", &wp, 10.0f, 200.0f, "width %.0f%%")) t.set_width_percent(wp);
  bool dragging = ImGui::IsItemActive();
  width_slider = {ImGui::GetItemRectMin().x, ImGui::GetItemRectMin().y, ImGui::GetItemRectSize().x,
                  ImGui::GetItemRectSize().y};
  if (ImGui::IsItemHovered()) ImGui::SetTooltip("Drag: the result follows live; Ctrl+click to type");
  if (ImGui::SliderFloat("##height_slider", &hp, 10.0f, 200.0f, "height %.0f%%")) t.set_height_percent(hp);
  dragging |= ImGui::IsItemActive();
  if (ImGui::IsItemHovered()) ImGui::SetTooltip("Drag: the result follows live; Ctrl+click to type");
  ImGui::PopItemWidth();
  editor.size_dragging = doc && dragging;
  if (doc)
    ImGui::TextDisabled("%s; source %d x %d", t.describe().c_str(), t.source_width(), t.source_height());

  using retarget::ResizeMethod;
  const ResizeMethod methods[] = {ResizeMethod::synthesis, ResizeMethod::multiop, ResizeMethod::seam,
                                  ResizeMethod::scale, ResizeMethod::crop};
  const char* method_help[] = {"content-aware synthesis of the texture regions (the paper)",
                               "multi-operator: crop + seams + scaling, no synthesis (fast)",
                               "seam carving only", "uniform scaling",
                               "cropping to the most significant window"};
  ResizeMethod dummy_method = ResizeMethod::synthesis;
  ResizeMethod& method = doc ? doc->method : dummy_method;
  if (ImGui::BeginCombo("Method", retarget::to_string(method))) {
    for (int i = 0; i < 5; ++i) {
      if (ImGui::Selectable(retarget::to_string(methods[i]), method == methods[i])) method = methods[i];
      if (ImGui::IsItemHovered()) ImGui::SetTooltip("%s", method_help[i]);
    }
    ImGui::EndCombo();
  }

  using retarget::BackendChoice;
  BackendChoice dummy_backend = BackendChoice::automatic;
  BackendChoice& backend = doc ? doc->backend : dummy_backend;
  const char* backend_label = backend == BackendChoice::cuda  ? "CUDA"
                              : backend == BackendChoice::cpu ? "CPU"
                                                              : "Auto";
  if (ImGui::BeginCombo("Backend", backend_label)) {
    if (ImGui::Selectable(ctx.cuda_available ? "Auto (CUDA when available)" : "Auto (CPU)",
                          backend == BackendChoice::automatic))
      backend = BackendChoice::automatic;
    if (ImGui::Selectable("CPU", backend == BackendChoice::cpu)) backend = BackendChoice::cpu;
    const std::string cuda = ctx.cuda_available ? "CUDA" : "CUDA (unavailable)";
    if (ImGui::Selectable(cuda.c_str(), backend == BackendChoice::cuda,
                          ctx.cuda_available ? 0 : ImGuiSelectableFlags_Disabled))
      backend = BackendChoice::cuda;
    if (!ctx.cuda_available && ImGui::IsItemHovered(ImGuiHoveredFlags_AllowWhenDisabled))
      ImGui::SetTooltip("%s", ctx.cuda_note.c_str());
    ImGui::EndCombo();
  }

  ImGui::Checkbox("Re-run after edits", &editor.live_update);
  if (ImGui::IsItemHovered())
    ImGui::SetTooltip(
        "Once you have pressed Run, strokes and size changes start a new run in the background");

  const bool busy = ctx.engine && ctx.engine->busy();
  if (ImGui::Button("Run (R)", ImVec2(120, 0))) post(out, Action::run);
  ImGui::SameLine();
  ImGui::BeginDisabled(!busy);
  if (ImGui::Button("Cancel (Esc)", ImVec2(120, 0))) post(out, Action::cancel);
  ImGui::EndDisabled();
  ImGui::EndDisabled();
}

}  // namespace studio
