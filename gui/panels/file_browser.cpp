// FileBrowser (see file_browser.hpp). Listing a folder is quick enough for the UI thread; it is
// done once when the folder changes, not every frame.
#include "file_browser.hpp"

#include <imgui.h>
#include <imgui_stdlib.h>

#include <algorithm>
#include <cctype>
#include <cstdlib>

namespace studio {
namespace {

const char* title_of(FileBrowser::Purpose p) {
  switch (p) {
    case FileBrowser::Purpose::open_photo: return "Open photo###filebrowser";
    case FileBrowser::Purpose::open_session: return "Open session###filebrowser";
    case FileBrowser::Purpose::save_session: return "Save session as###filebrowser";
    case FileBrowser::Purpose::export_photo: return "Export to###filebrowser";
  }
  return "###filebrowser";
}

std::string lower(std::string s) {
  std::transform(s.begin(), s.end(), s.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return s;
}

}  // namespace

void FileBrowser::open(Purpose purpose, const std::filesystem::path& folder, const std::string& name) {
  purpose_ = purpose;
  name_ = name;
  error_.clear();
  replace_.clear();
  std::error_code ec;
  go(folder.empty() ? std::filesystem::current_path(ec) : folder);
  open_ = true;
  just_opened_ = true;
}

bool FileBrowser::matches(const std::filesystem::path& p) const {
  if (show_all_) return true;
  const std::string ext = lower(p.extension().string());
  if (purpose_ == Purpose::open_session || purpose_ == Purpose::save_session) return ext == ".json";
  return ext == ".jpg" || ext == ".jpeg" || ext == ".png" || ext == ".tif" || ext == ".tiff" ||
         ext == ".webp";
}

void FileBrowser::go(const std::filesystem::path& folder) {
  std::error_code ec;
  std::filesystem::path abs = std::filesystem::absolute(folder, ec).lexically_normal();
  if (abs.has_filename() == false && abs != abs.root_path()) abs = abs.parent_path();
  if (!std::filesystem::is_directory(abs, ec)) {
    error_ = folder.string() + " is not a folder";
    folder_text_ = folder_.string();
    return;
  }
  folder_ = abs;
  folder_text_ = folder_.string();
  selected_ = -1;
  refresh();
}

void FileBrowser::refresh() {
  entries_.clear();
  error_.clear();
  std::error_code ec;
  // Unreadable entries (dangling links, no permission) are skipped, not fatal.
  for (std::filesystem::directory_iterator
           it(folder_, std::filesystem::directory_options::skip_permission_denied, ec),
       end;
       !ec && it != end; it.increment(ec)) {
    const std::string name = it->path().filename().string();
    if (name.empty() || name[0] == '.') continue;
    std::error_code e2;
    const bool dir = it->is_directory(e2);
    if (!dir && !matches(it->path())) continue;
    entries_.push_back({name, dir, dir ? 0 : it->file_size(e2)});
  }
  if (ec) error_ = folder_.string() + ": " + ec.message();
  std::sort(entries_.begin(), entries_.end(), [](const Entry& a, const Entry& b) {
    return a.folder != b.folder ? a.folder : lower(a.name) < lower(b.name);
  });
}

std::optional<FileBrowser::Choice> FileBrowser::draw() {
  if (!open_) return std::nullopt;
  std::optional<Choice> chosen;
  if (just_opened_) {
    ImGui::OpenPopup(title_of(purpose_));
    just_opened_ = false;
  }
  const ImGuiViewport* vp = ImGui::GetMainViewport();
  ImGui::SetNextWindowPos(ImVec2(vp->WorkPos.x + vp->WorkSize.x / 2, vp->WorkPos.y + vp->WorkSize.y / 2),
                          ImGuiCond_Appearing, ImVec2(0.5f, 0.5f));
  ImGui::SetNextWindowSize(ImVec2(640, 460), ImGuiCond_Appearing);
  if (!ImGui::BeginPopupModal(title_of(purpose_), &open_)) return std::nullopt;

  if (ImGui::Button("Up")) go(folder_.parent_path());
  ImGui::SameLine();
  if (ImGui::Button("Home"))
    if (const char* home = std::getenv("HOME")) go(home);
  ImGui::SameLine();
  ImGui::SetNextItemWidth(-1);
  if (ImGui::InputText("##folder", &folder_text_, ImGuiInputTextFlags_EnterReturnsTrue)) go(folder_text_);

  const float footer = ImGui::GetFrameHeightWithSpacing() * (saving() ? 3.2f : 2.2f);
  ImGui::BeginChild("##entries", ImVec2(0, -footer), true);
  std::optional<std::filesystem::path> enter;
  for (int i = 0; i < static_cast<int>(entries_.size()); ++i) {
    const Entry& e = entries_[i];
    const std::string label = e.folder ? "[" + e.name + "]" : e.name;
    if (ImGui::Selectable(label.c_str(), selected_ == i, ImGuiSelectableFlags_AllowDoubleClick)) {
      selected_ = i;
      if (!e.folder && saving()) name_ = e.name;
      if (ImGui::IsMouseDoubleClicked(0)) enter = folder_ / e.name;
    }
    if (!e.folder) {
      ImGui::SameLine(ImGui::GetWindowWidth() - 110);
      ImGui::TextDisabled("%8.1f KB", static_cast<double>(e.size) / 1024.0);
    }
  }
  if (entries_.empty()) ImGui::TextDisabled("(no matching files)");
  ImGui::EndChild();

  if (!error_.empty()) ImGui::TextColored(ImVec4(1, 0.45f, 0.4f, 1), "%s", error_.c_str());
  bool confirm = false;
  if (saving()) {
    ImGui::SetNextItemWidth(-1);
    if (ImGui::IsWindowAppearing()) ImGui::SetKeyboardFocusHere();
    if (ImGui::InputTextWithHint("##name", "file name", &name_, ImGuiInputTextFlags_EnterReturnsTrue))
      confirm = true;
  }
  if (ImGui::Checkbox("Show all files", &show_all_)) refresh();
  ImGui::SameLine(ImGui::GetWindowWidth() - 2 * 110 - 16);
  if (ImGui::Button(saving() ? "Save" : "Open", ImVec2(110, 0))) confirm = true;
  ImGui::SameLine();
  if (ImGui::Button("Cancel", ImVec2(110, 0)) || ImGui::IsKeyPressed(ImGui::GetKeyIndex(ImGuiKey_Escape)))
    open_ = false;

  if (confirm && !enter) {
    if (saving() && !name_.empty())
      enter = folder_ / name_;
    else if (!saving() && selected_ >= 0)
      enter = folder_ / entries_[selected_].name;
  }
  if (enter) {
    std::error_code ec;
    if (std::filesystem::is_directory(*enter, ec)) {
      go(*enter);
    } else if (saving() && std::filesystem::exists(*enter, ec) && replace_ != *enter) {
      replace_ = *enter;  // asked here; Save again on the same name means yes
      error_ = enter->filename().string() + " exists: press Save again to replace it";
    } else {
      chosen = Choice{purpose_, *enter, saving() && replace_ == *enter};
      open_ = false;
    }
  }
  if (!open_) ImGui::CloseCurrentPopup();
  ImGui::EndPopup();
  return chosen;
}

}  // namespace studio
