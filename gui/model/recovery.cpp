// RecoveryStore: one session file per photo (see recovery.hpp).
#include "recovery.hpp"

#include <cstdint>
#include <cstdio>
#include <system_error>

namespace studio {

namespace {

std::filesystem::path absolute_photo(const std::filesystem::path& photo) {
  std::error_code ec;
  std::filesystem::path abs = std::filesystem::absolute(photo, ec);
  return (ec ? photo : abs).lexically_normal();
}

// FNV-1a, 64 bits: a stable name for a path (std::hash may differ between builds).
std::uint64_t fnv1a(const std::string& s) {
  std::uint64_t h = 1469598103934665603ull;
  for (unsigned char c : s) {
    h ^= c;
    h *= 1099511628211ull;
  }
  return h;
}

}  // namespace

std::optional<std::filesystem::path> recovery_dir(const char* xdg_state_home, const char* home) {
  // The XDG spec: a relative XDG_STATE_HOME is invalid and must be ignored.
  if (xdg_state_home && *xdg_state_home && std::filesystem::path(xdg_state_home).is_absolute())
    return std::filesystem::path(xdg_state_home) / "retarget-studio" / "recovery";
  if (home && *home) return std::filesystem::path(home) / ".local" / "state" / "retarget-studio" / "recovery";
  return std::nullopt;
}

std::filesystem::path RecoveryStore::path_for(const std::filesystem::path& photo) const {
  const std::filesystem::path abs = absolute_photo(photo);
  char hex[17];
  std::snprintf(hex, sizeof hex, "%016llx", static_cast<unsigned long long>(fnv1a(abs.string())));
  return dir_ / (abs.filename().string() + "-" + hex + ".retarget.json");
}

std::string RecoveryStore::save(const std::filesystem::path& photo, retarget::Session session) const {
  try {
    std::error_code ec;
    std::filesystem::create_directories(dir_, ec);
    if (ec) return "cannot create " + dir_.string() + ": " + ec.message();
    session.photo = absolute_photo(photo);
    retarget::save_session(path_for(photo), session, true);
    return {};
  } catch (const std::exception& e) {
    return e.what();
  }
}

std::optional<retarget::Session> RecoveryStore::load(const std::filesystem::path& photo) const {
  const std::filesystem::path file = path_for(photo);
  std::error_code ec;
  if (!std::filesystem::exists(file, ec)) return std::nullopt;
  try {
    retarget::Session s = retarget::load_session(file);
    if (absolute_photo(s.photo) != absolute_photo(photo)) return std::nullopt;
    return s;
  } catch (const std::exception&) {
    return std::nullopt;
  }
}

void RecoveryStore::remove(const std::filesystem::path& photo) const {
  std::error_code ec;
  std::filesystem::remove(path_for(photo), ec);
}

}  // namespace studio
