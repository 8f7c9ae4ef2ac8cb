// MessageBox (see message_box.hpp).
#include "message_box.hpp"

#include <imgui.h>

#include <utility>

namespace studio {

void MessageBox::error(std::string title, std::string text) {
  errors_.push_back({std::move(title), std::move(text)});
}

void MessageBox::ask(std::string question, Command on_yes, std::string yes_label, bool enter_is_yes) {
  question_ = Question{std::move(question), std::move(yes_label), std::move(on_yes), enter_is_yes};
}

void MessageBox::draw(CommandQueue& out) {
  const ImGuiViewport* vp = ImGui::GetMainViewport();
  const ImVec2 centre(vp->WorkPos.x + vp->WorkSize.x / 2, vp->WorkPos.y + vp->WorkSize.y / 2);
  if (!errors_.empty()) {
    if (!ImGui::IsPopupOpen("Error##message")) ImGui::OpenPopup("Error##message");
    ImGui::SetNextWindowPos(centre, ImGuiCond_Appearing, ImVec2(0.5f, 0.5f));
    ImGui::SetNextWindowSizeConstraints(ImVec2(360, 0), ImVec2(720, 600));
    if (ImGui::BeginPopupModal("Error##message", nullptr, ImGuiWindowFlags_AlwaysAutoResize)) {
      ImGui::TextUnformatted(errors_.front().title.c_str());
      ImGui::Separator();
      ImGui::PushTextWrapPos(680);
      ImGui::TextUnformatted(errors_.front().text.c_str());
      ImGui::PopTextWrapPos();
      if (ImGui::Button("OK", ImVec2(120, 0)) || ImGui::IsKeyPressed(ImGui::GetKeyIndex(ImGuiKey_Enter)) ||
          ImGui::IsKeyPressed(ImGui::GetKeyIndex(ImGuiKey_Escape))) {
        errors_.pop_front();
        ImGui::CloseCurrentPopup();
      }
      ImGui::EndPopup();
    }
    return;  // one modal at a time
  }
  if (question_) {
    if (!ImGui::IsPopupOpen("Confirm##message")) ImGui::OpenPopup("Confirm##message");
    ImGui::SetNextWindowPos(centre, ImGuiCond_Appearing, ImVec2(0.5f, 0.5f));
    if (ImGui::BeginPopupModal("Confirm##message", nullptr, ImGuiWindowFlags_AlwaysAutoResize)) {
      ImGui::PushTextWrapPos(600);
      ImGui::TextUnformatted(question_->text.c_str());
      ImGui::PopTextWrapPos();
      if (ImGui::Button(question_->yes.c_str(), ImVec2(120, 0)) ||
          (question_->enter_is_yes && ImGui::IsKeyPressed(ImGui::GetKeyIndex(ImGuiKey_Enter)))) {
        post(out, std::move(question_->on_yes));
        question_.reset();
        ImGui::CloseCurrentPopup();
      }
      ImGui::SameLine();
      if (ImGui::Button("Cancel", ImVec2(120, 0)) ||
          ImGui::IsKeyPressed(ImGui::GetKeyIndex(ImGuiKey_Escape))) {
        question_.reset();
        ImGui::CloseCurrentPopup();
      }
      ImGui::EndPopup();
    }
  }
}

}  // namespace studio
