// ExportDialog (see export_dialog.hpp).
#include "export_dialog.hpp"

#include <imgui.h>
#include <imgui_stdlib.h>

#include <algorithm>
#include <cctype>

namespace studio {

void ExportDialog::open(const std::filesystem::path& suggested, int quality) {
  path_ = suggested.string();
  quality_ = quality;
  open_ = true;
  just_opened_ = true;
}

bool ExportDialog::draw(const PanelContext& ctx, CommandQueue& out) {
  if (!open_) return false;
  bool browse = false;
  if (just_opened_) {
    ImGui::OpenPopup("Export result");
    just_opened_ = false;
  }
  const ImGuiViewport* vp = ImGui::GetMainViewport();
  ImGui::SetNextWindowPos(ImVec2(vp->WorkPos.x + vp->WorkSize.x / 2, vp->WorkPos.y + vp->WorkSize.y / 2),
                          ImGuiCond_Appearing, ImVec2(0.5f, 0.5f));
  ImGui::SetNextWindowSize(ImVec2(560, 0), ImGuiCond_Appearing);
  if (!ImGui::BeginPopupModal("Export result", &open_)) return false;

  bool go = false;
  ImGui::TextUnformatted("File (the extension picks the format: .jpg, .png, .tif, .webp)");
  ImGui::SetNextItemWidth(-100);
  if (ImGui::IsWindowAppearing()) ImGui::SetKeyboardFocusHere();
  if (ImGui::InputText("##exportpath", &path_, ImGuiInputTextFlags_EnterReturnsTrue)) go = true;
  ImGui::SameLine();
  if (ImGui::Button("Browse...")) browse = true;

  std::string ext = std::filesystem::path(path_).extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  const bool lossy = ext == ".jpg" || ext == ".jpeg" || ext == ".webp";
  ImGui::BeginDisabled(!lossy);
  ImGui::SliderInt("Quality", &quality_, 1, 100);
  ImGui::EndDisabled();
  if (ext == ".webp" && quality_ == 100) ImGui::TextDisabled("quality 100 writes lossless WebP");
  if (ctx.engine && ctx.engine->state().results.result) {
    const retarget::Image& r = *ctx.engine->state().results.result;
    ImGui::Text("%d x %d, ICC profile and EXIF carried over", r.width(), r.height());
  }
  if (!ctx.result_current)
    ImGui::TextColored(ImVec4(1, 0.7f, 0.3f, 1), "The result is out of date (edits since the last run).");

  if (ImGui::Button("Export", ImVec2(120, 0))) go = true;
  ImGui::SameLine();
  if (ImGui::Button("Cancel", ImVec2(120, 0)) || ImGui::IsKeyPressed(ImGui::GetKeyIndex(ImGuiKey_Escape)))
    open_ = false;
  if (go && !path_.empty()) {
    post(out, ExportTo{path_, quality_, false});
    open_ = false;
  }
  if (!open_) ImGui::CloseCurrentPopup();
  ImGui::EndPopup();
  return browse;
}

}  // namespace studio
