// The in-app file dialog (ImGui + std::filesystem): browse folders, filter by extension, pick a
// file to open or type a name to save to (asking before replacing a file). Holds only UI state:
// the folder shown, its cached listing and the name being typed.
#pragma once

#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

namespace studio {

class FileBrowser {
 public:
  enum class Purpose { open_photo, open_session, save_session, export_photo };
  struct Choice {
    Purpose purpose;
    std::filesystem::path path;
    bool overwrite = false;  // a save whose file exists: the user agreed to replace it
  };

  // Opens the dialog in `folder` (the current directory when empty) with `name` typed in (saves).
  void open(Purpose purpose, const std::filesystem::path& folder, const std::string& name = {});
  bool is_open() const { return open_; }
  // Draws the modal; returns the chosen file once, when the user confirms.
  std::optional<Choice> draw();

 private:
  bool saving() const { return purpose_ == Purpose::save_session || purpose_ == Purpose::export_photo; }
  bool matches(const std::filesystem::path& p) const;
  void refresh();
  void go(const std::filesystem::path& folder);

  struct Entry {
    std::string name;
    bool folder = false;
    std::uintmax_t size = 0;
  };
  bool open_ = false, just_opened_ = false, show_all_ = false;
  std::filesystem::path replace_;  // the existing file the user was asked about
  Purpose purpose_ = Purpose::open_photo;
  std::filesystem::path folder_;
  std::string folder_text_, name_, error_;
  std::vector<Entry> entries_;
  int selected_ = -1;
};

}  // namespace studio
