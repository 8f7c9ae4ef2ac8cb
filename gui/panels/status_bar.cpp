// StatusBar (see status_bar.hpp).
#include "status_bar.hpp"

#include <imgui.h>

#include <cstdio>

#include "proxy.hpp"

namespace studio {

float StatusBar::height() {
  return ImGui::GetFrameHeight() + 6;
}

void StatusBar::draw(const PanelContext& ctx, const EditorState& editor) {
  const ImGuiViewport* vp = ImGui::GetMainViewport();
  ImGui::SetNextWindowPos(ImVec2(vp->WorkPos.x, vp->WorkPos.y + vp->WorkSize.y - height()));
  ImGui::SetNextWindowSize(ImVec2(vp->WorkSize.x, height()));
  const ImGuiWindowFlags flags = ImGuiWindowFlags_NoDecoration | ImGuiWindowFlags_NoMove |
                                 ImGuiWindowFlags_NoSavedSettings | ImGuiWindowFlags_NoFocusOnAppearing |
                                 ImGuiWindowFlags_NoNav | ImGuiWindowFlags_NoBringToFrontOnFocus;
  ImGui::PushStyleVar(ImGuiStyleVar_WindowPadding, ImVec2(8, 3));
  if (ImGui::Begin("##status", nullptr, flags)) {
    if (ctx.doc) {
      const Document& d = *ctx.doc;
      ImGui::Text("%s%s  %dx%d -> %dx%d", d.photo_path.filename().string().c_str(), d.modified() ? "*" : "",
                  d.photo_width(), d.photo_height(), d.target.width_px(), d.target.height_px());
      // Which resolution the masks, the live view and the result show.
      if (ctx.engine && ctx.engine->scale() < 1.0) {
        ImGui::SameLine();
        ImGui::TextDisabled("(views at %dx%d, the export at full size)",
                            to_proxy(d.photo_width(), ctx.engine->scale()),
                            to_proxy(d.photo_height(), ctx.engine->scale()));
      }
      ImGui::SameLine();
      ImGui::TextDisabled("|");
      ImGui::SameLine();
      ImGui::Text("%.0f%%", editor.transform.zoom() * 100.0f);
      if (ctx.cursor_on_canvas) {
        ImGui::SameLine();
        ImGui::TextDisabled("|");
        ImGui::SameLine();
        ImGui::Text("x %.0f  y %.0f", ctx.cursor_world.x, ctx.cursor_world.y);
      }
      ImGui::SameLine();
      ImGui::TextDisabled("|");
      ImGui::SameLine();
    }
    ImGui::TextUnformatted(ctx.status.c_str());
    if (ctx.frames) {
      const FrameSummary f = ctx.frames->recent();
      char text[64];
      std::snprintf(text, sizeof text, "frame %.1f ms (max %.1f)", f.mean_ms, f.max_ms);
      ImGui::SameLine(ImGui::GetWindowWidth() - ImGui::CalcTextSize(text).x - 12);
      if (f.max_ms > 20.0)
        ImGui::TextColored(ImVec4(1, 0.6f, 0.3f, 1), "%s", text);
      else
        ImGui::TextDisabled("%s", text);
    }
  }
  ImGui::End();
  ImGui::PopStyleVar();
}

}  // namespace studio
