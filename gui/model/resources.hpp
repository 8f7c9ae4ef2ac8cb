// Where the editor finds its bundled files: the installed share/retarget-studio next to the
// executable's prefix first, then the source tree it was built from (running from a build dir).
#pragma once

#include <filesystem>
#include <optional>
#include <vector>

namespace studio {

// Folders that may hold "samples/", in the order they are searched: <exe>/../share/retarget-studio,
// then `source_resources` (the build's RETARGET_SOURCE_DIR/resources; empty to skip).
std::vector<std::filesystem::path> resource_dirs(const std::filesystem::path& executable,
                                                 const std::filesystem::path& source_resources);
// The first existing `relative` below one of the folders.
std::optional<std::filesystem::path> find_resource(const std::vector<std::filesystem::path>& dirs,
                                                   const std::filesystem::path& relative);
// /proc/self/exe, or argv0 made absolute when that is unavailable.
std::filesystem::path executable_path(const char* argv0);

}  // namespace studio
