// The "Open Recent" list: most recent first, no duplicates, at most kMax entries, stored as a small
// JSON file under the user's config folder ($XDG_CONFIG_HOME/retarget-studio/recent.json, else
// ~/.config/retarget-studio/recent.json). A missing or unreadable file is an empty list: recent
// files are a convenience and must never stop the editor from starting.
#pragma once

#include <filesystem>
#include <optional>
#include <string>
#include <vector>

namespace studio {

// The folder for the editor's settings, from the two environment values (either may be null).
// nullopt when neither is set.
std::optional<std::filesystem::path> config_dir(const char* xdg_config_home, const char* home);

class RecentFiles {
 public:
  static constexpr std::size_t kMax = 10;

  const std::vector<std::filesystem::path>& paths() const { return paths_; }
  // Moves `path` (made absolute) to the front.
  void add(const std::filesystem::path& path);
  void remove(const std::filesystem::path& path);
  void clear() { paths_.clear(); }

  // Replaces the list with the file's; returns false (and leaves an empty list) when it is
  // missing or malformed.
  bool load(const std::filesystem::path& file);
  // Writes through a temporary sibling and a rename. Returns an error message, empty on success.
  std::string save(const std::filesystem::path& file) const;

 private:
  std::vector<std::filesystem::path> paths_;
};

}  // namespace studio
