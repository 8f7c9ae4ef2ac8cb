// EnginePanel (see engine_panel.hpp).
#include "engine_panel.hpp"

#include <imgui.h>

#include <algorithm>
#include <cfloat>
#include <cstdio>
#include <vector>

namespace studio {
namespace {

void section(const char* title) {
  ImGui::Spacing();
  ImGui::TextDisabled("%s", title);
  ImGui::Separator();
}

}  // namespace

void EnginePanel::draw(const PanelContext& ctx) {
  if (!ctx.engine) {
    ImGui::TextDisabled("%s", ctx.loading.empty() ? "No photo open" : "Opening...");
    return;
  }
  const EngineState& s = ctx.engine->state();
  ImGui::TextWrapped("%s", ctx.status.c_str());
  if (s.status == EngineStatus::running) {
    char overlay[96];
    std::snprintf(overlay, sizeof overlay, "%s %.0f%%",
                  s.progress.stage.empty() ? "starting" : s.progress.stage.c_str(),
                  s.progress.fraction * 100.0);
    ImGui::ProgressBar(static_cast<float>(s.progress.fraction), ImVec2(-1, 0), overlay);
    ImGui::TextDisabled("%.1f s", s.elapsed_ms / 1000.0);
  }
  if (s.status == EngineStatus::failed) ImGui::TextColored(ImVec4(1, 0.45f, 0.4f, 1), "%s", s.error.c_str());
  if (!s.note.empty()) ImGui::TextWrapped("%s", s.note.c_str());
  if (!s.results.backend.empty()) {
    const retarget::BackendReport& b = s.results.backend_report;
    ImGui::TextDisabled("Synthesis backend: %s%s%s", s.results.backend.c_str(),
                        b.device.empty() ? "" : " on ", b.device.c_str());
    if (!b.notice.empty()) ImGui::TextWrapped("%s", b.notice.c_str());
  }

  section("Live synthesis");
  if (s.preview.image) {
    ImGui::Text("Level %d of %d, iteration %d", s.preview.level + 1, s.preview.levels,
                s.preview.iteration + 1);
    ImGui::Text("Energy %.4g", s.preview.energy);
  } else if (s.energies.empty()) {
    ImGui::TextDisabled("No synthesis yet (method \"synthesis\", then Run)");
  }
  // One plot per pyramid level: energies of different levels differ in scale by the pixel count.
  int levels = 0;
  for (const EnergySample& e : s.energies) levels = std::max(levels, e.level + 1);
  for (int l = 0; l < levels; ++l) {
    std::vector<float> values;
    for (const EnergySample& e : s.energies)
      if (e.level == l) values.push_back(static_cast<float>(e.energy));
    char label[48];
    std::snprintf(label, sizeof label, "##energy%d", l);
    char overlay[64];
    std::snprintf(overlay, sizeof overlay, "level %d: %zu it, %.4g", l + 1, values.size(),
                  values.empty() ? 0.0 : values.back());
    ImGui::PlotLines(label, values.data(), static_cast<int>(values.size()), 0, overlay, FLT_MAX, FLT_MAX,
                     ImVec2(ImGui::GetContentRegionAvail().x, 40));
  }

  section("Stages");
  if (ImGui::BeginTable("stages", 3, ImGuiTableFlags_RowBg | ImGuiTableFlags_BordersInnerV)) {
    ImGui::TableSetupColumn("stage");
    ImGui::TableSetupColumn("last run", ImGuiTableColumnFlags_WidthFixed, 80);
    ImGui::TableSetupColumn("state", ImGuiTableColumnFlags_WidthFixed, 70);
    ImGui::TableHeadersRow();
    const bool running = s.status == EngineStatus::running;
    for (int i = 0; i < retarget::kStageCount; ++i) {
      const auto stage = static_cast<retarget::Stage>(i);
      const retarget::StageStats& st = s.stats[i];
      ImGui::TableNextRow();
      ImGui::TableNextColumn();
      const bool now = running && s.progress.stage == retarget::to_string(stage);
      if (now)
        ImGui::TextColored(ImVec4(1, 0.8f, 0.3f, 1), "> %s", retarget::to_string(stage));
      else
        ImGui::TextUnformatted(retarget::to_string(stage));
      ImGui::TableNextColumn();
      if (st.runs > 0)
        ImGui::Text("%8.0f ms", st.last_ms);
      else
        ImGui::TextDisabled("%8s", "-");
      ImGui::TableNextColumn();
      if (st.valid)
        ImGui::TextUnformatted("cached");
      else if (st.runs > 0)
        ImGui::TextDisabled("stale");
      else
        ImGui::TextDisabled("-");
      if (ImGui::IsItemHovered() && st.runs > 0) ImGui::SetTooltip("computed %d time(s)", st.runs);
    }
    ImGui::EndTable();
  }
  if (s.dropped_events > 0)
    ImGui::TextDisabled("%llu stale event(s) dropped", static_cast<unsigned long long>(s.dropped_events));
}

}  // namespace studio
