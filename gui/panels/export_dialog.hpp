// Export: the destination (format by extension), JPEG/WebP quality, and what will be written
// (size, whether the result is out of date). Confirms with Enter in the file name field. The App
// asks before replacing an existing file and writes on a background task.
#pragma once

#include <filesystem>
#include <string>

#include "commands.hpp"
#include "panel_context.hpp"

namespace studio {

class ExportDialog {
 public:
  void open(const std::filesystem::path& suggested, int quality);
  bool is_open() const { return open_; }
  void set_path(const std::filesystem::path& p) { path_ = p.string(); }
  // Returns true when the user pressed "Browse..." (the App opens the file browser).
  bool draw(const PanelContext& ctx, CommandQueue& out);

 private:
  bool open_ = false, just_opened_ = false;
  std::string path_;
  int quality_ = 95;
};

}  // namespace studio
