// Resource lookup (see resources.hpp).
#include "resources.hpp"

namespace studio {

std::vector<std::filesystem::path> resource_dirs(const std::filesystem::path& executable,
                                                 const std::filesystem::path& source_resources) {
  std::vector<std::filesystem::path> dirs;
  if (!executable.empty())
    dirs.push_back(executable.parent_path().parent_path() / "share" / "retarget-studio");
  if (!source_resources.empty()) dirs.push_back(source_resources);
  return dirs;
}

std::optional<std::filesystem::path> find_resource(const std::vector<std::filesystem::path>& dirs,
                                                   const std::filesystem::path& relative) {
  std::error_code ec;
  for (const auto& d : dirs)
    if (std::filesystem::is_regular_file(d / relative, ec)) return d / relative;
  return std::nullopt;
}

std::filesystem::path executable_path(const char* argv0) {
  std::error_code ec;
  auto p = std::filesystem::read_symlink("/proc/self/exe", ec);
  if (!ec) return p;
  if (!argv0) return {};
  return std::filesystem::absolute(argv0, ec);
}

}  // namespace studio
