// RecentFiles: the list and its JSON file (see recent_files.hpp).
#include "recent_files.hpp"

#include <algorithm>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

namespace studio {

std::optional<std::filesystem::path> config_dir(const char* xdg_config_home, const char* home) {
  // The XDG spec: a relative XDG_CONFIG_HOME is invalid and must be ignored.
  if (xdg_config_home && *xdg_config_home && std::filesystem::path(xdg_config_home).is_absolute())
    return std::filesystem::path(xdg_config_home) / "retarget-studio";
  if (home && *home) return std::filesystem::path(home) / ".config" / "retarget-studio";
  return std::nullopt;
}

void RecentFiles::add(const std::filesystem::path& path) {
  std::error_code ec;
  std::filesystem::path abs = std::filesystem::absolute(path, ec);
  if (ec) abs = path;
  abs = abs.lexically_normal();
  remove(abs);
  paths_.insert(paths_.begin(), abs);
  if (paths_.size() > kMax) paths_.resize(kMax);
}

void RecentFiles::remove(const std::filesystem::path& path) {
  std::erase(paths_, path.lexically_normal());
}

bool RecentFiles::load(const std::filesystem::path& file) {
  paths_.clear();
  std::ifstream in(file, std::ios::binary);
  if (!in) return false;
  std::stringstream ss;
  ss << in.rdbuf();
  const nlohmann::json j = nlohmann::json::parse(ss.str(), nullptr, /*allow_exceptions=*/false);
  if (!j.is_object() || !j.contains("recent") || !j["recent"].is_array()) return false;
  for (const auto& item : j["recent"]) {
    if (!item.is_string()) continue;
    const std::filesystem::path p(item.get<std::string>());
    if (p.empty() || std::find(paths_.begin(), paths_.end(), p) != paths_.end()) continue;
    paths_.push_back(p);
    if (paths_.size() == kMax) break;
  }
  return true;
}

std::string RecentFiles::save(const std::filesystem::path& file) const {
  nlohmann::json list = nlohmann::json::array();
  for (const auto& p : paths_) list.push_back(p.string());
  const nlohmann::json j = {{"version", 1}, {"recent", list}};
  std::error_code ec;
  std::filesystem::create_directories(file.parent_path(), ec);
  if (ec) return file.parent_path().string() + ": " + ec.message();
  const std::filesystem::path tmp = file.string() + ".tmp";
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    out << j.dump(1) << "\n";
    if (!out) return tmp.string() + ": cannot write";
  }
  std::filesystem::rename(tmp, file, ec);
  if (ec) {
    std::filesystem::remove(tmp, ec);
    return file.string() + ": cannot replace";
  }
  return {};
}

}  // namespace studio
