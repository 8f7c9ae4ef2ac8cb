// Crash recovery: the open document's unsaved state (strokes, target size, method, backend,
// seed: a session) is written after every change to one file per photo under the user's state
// folder ($XDG_STATE_HOME/retarget-studio/recovery, else ~/.local/state/retarget-studio/recovery),
// atomically, and removed once the document is saved or its changes are discarded. After a crash
// or a `kill -9`, opening the photo again finds the file and offers to restore it.
#pragma once

#include <filesystem>
#include <optional>
#include <string>

#include "retarget/session.hpp"

namespace studio {

// The recovery folder from the two environment values (either may be null); nullopt when
// neither is set.
std::optional<std::filesystem::path> recovery_dir(const char* xdg_state_home, const char* home);

class RecoveryStore {
 public:
  explicit RecoveryStore(std::filesystem::path dir) : dir_(std::move(dir)) {}

  // The file of a photo: its absolute path's hash, so two photos of the same name differ.
  std::filesystem::path path_for(const std::filesystem::path& photo) const;
  // Writes the session (its photo path made absolute) through a temporary file and a rename,
  // making the folder first. Returns an error message, empty on success.
  std::string save(const std::filesystem::path& photo, retarget::Session session) const;
  // The photo's recovered session; nullopt when there is none, or it is unreadable or belongs to
  // another photo (a hash collision).
  std::optional<retarget::Session> load(const std::filesystem::path& photo) const;
  void remove(const std::filesystem::path& photo) const;

 private:
  std::filesystem::path dir_;
};

}  // namespace studio
