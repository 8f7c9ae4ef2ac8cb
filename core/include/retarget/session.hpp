// A touch-up session as a JSON sidecar: the photo, the user's strokes and the resize parameters,
// so an editing session can be closed and resumed exactly where it was.
//
//   retarget::Session s = retarget::load_session("photo.jpg.retarget.json");
//   s.strokes.push_back(stroke);
//   retarget::save_session("photo.jpg.retarget.json", s);
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

#include "retarget/strokes.hpp"

namespace retarget {

struct Session {
  std::filesystem::path photo;  // as given by the user; resolved relative to the session file on load
  std::vector<Stroke> strokes;  // in order; one stroke = one undo step
  int target_width = 0;         // pixels; 0 = unchanged
  int target_height = 0;
  std::string method = "synthesis";  // scale, crop, seam, multiop, synthesis
  std::string backend = "auto";      // auto, cpu, cuda
  std::uint64_t seed = 1;
};

// The conventional sidecar path: "<photo>.retarget.json".
std::filesystem::path session_path_for(const std::filesystem::path& photo);

std::string session_to_json(const Session& session);
// Parses and validates (version, types, ranges: radius > 0, hardness 0..1, finite coordinates,
// known method/backend, sizes 0..1,000,000). Throws Error(bad_input) naming the first bad field.
Session session_from_json(std::string_view json);

// Writes atomically; relative photo paths are stored relative to the session file's folder.
// Throws Error(io) on failure (and if the file exists and !overwrite).
void save_session(const std::filesystem::path& path, const Session& session, bool overwrite = true);
// Throws Error(bad_input) for a missing, unreadable or malformed file.
Session load_session(const std::filesystem::path& path);

}  // namespace retarget
