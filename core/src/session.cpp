// Session sidecar (de)serialization with nlohmann/json; every field is validated on load because a
// session file is user-editable input.
#include "retarget/session.hpp"

#include <cmath>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <type_traits>

#include "json_numbers.hpp"
#include "retarget/atomic_file.hpp"
#include "retarget/error.hpp"

namespace retarget {
namespace {

constexpr int kSessionVersion = 1;

const char* tool_name(StrokeTool t) {
  switch (t) {
    case StrokeTool::tmask_add: return "tmask_add";
    case StrokeTool::tmask_remove: return "tmask_remove";
    case StrokeTool::protect: return "protect";
    case StrokeTool::discard: return "discard";
  }
  return "tmask_add";
}

[[noreturn]] void bad(const std::string& what) {
  throw Error(ErrorKind::bad_input, "session: " + what);
}

StrokeTool parse_tool(const std::string& s, std::size_t i) {
  for (StrokeTool t :
       {StrokeTool::tmask_add, StrokeTool::tmask_remove, StrokeTool::protect, StrokeTool::discard})
    if (s == tool_name(t)) return t;
  bad("stroke " + std::to_string(i) + " has unknown tool \"" + s + "\"");
}

// A field as T. Numbers are checked before they are converted: a JSON number outside T's range
// (or a fraction where T is an integer) is a bad field, not a silent wrap or undefined behaviour.
template <class T>
T get(const nlohmann::json& j, const char* key, const std::string& where) {
  if (!j.contains(key)) bad(where + " lacks \"" + key + "\"");
  const nlohmann::json& v = j.at(key);
  if constexpr (std::is_arithmetic_v<T> && !std::is_same_v<T, bool>) {
    if (const char* problem = detail::json_number_problem<T>(v))
      bad(where + " field \"" + key + "\" " + problem);
    return v.get<T>();
  } else {
    try {
      return v.get<T>();
    } catch (const nlohmann::json::exception&) {
      bad(where + " field \"" + key + "\" has the wrong type");
    }
  }
}

}  // namespace

std::filesystem::path session_path_for(const std::filesystem::path& photo) {
  return std::filesystem::path(photo.string() + ".retarget.json");
}

std::string session_to_json(const Session& s) {
  nlohmann::json strokes = nlohmann::json::array();
  for (const Stroke& st : s.strokes) {
    nlohmann::json pts = nlohmann::json::array();
    for (const StrokePoint& p : st.points) pts.push_back({p.x, p.y});
    strokes.push_back(
        {{"tool", tool_name(st.tool)}, {"radius", st.radius}, {"hardness", st.hardness}, {"points", pts}});
  }
  const nlohmann::json j = {{"version", kSessionVersion},
                            {"photo", s.photo.string()},
                            {"target", {{"width", s.target_width}, {"height", s.target_height}}},
                            {"method", s.method},
                            {"backend", s.backend},
                            {"seed", s.seed},
                            {"strokes", strokes}};
  return j.dump(1) + "\n";
}

Session session_from_json(std::string_view text) {
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(text);
  } catch (const nlohmann::json::parse_error& e) {
    bad(std::string("not valid JSON (byte ") + std::to_string(e.byte) + ")");
  } catch (const nlohmann::json::exception&) {  // e.g. a number too large for a double
    bad("not valid JSON (a number out of range)");
  }
  if (!j.is_object()) bad("not a JSON object");
  if (get<int>(j, "version", "the file") != kSessionVersion)
    bad("version " + j["version"].dump() + " is not supported (expected 1)");
  Session s;
  s.photo = get<std::string>(j, "photo", "the file");
  if (s.photo.empty()) bad("the photo path is empty");
  const auto target = get<nlohmann::json>(j, "target", "the file");
  s.target_width = get<int>(target, "width", "target");
  s.target_height = get<int>(target, "height", "target");
  for (int v : {s.target_width, s.target_height})
    if (v < 0 || v > 1'000'000) bad("target size " + std::to_string(v) + " is out of range 0..1000000");
  s.method = get<std::string>(j, "method", "the file");
  if (s.method != "scale" && s.method != "crop" && s.method != "seam" && s.method != "multiop" &&
      s.method != "synthesis")
    bad("unknown method \"" + s.method + "\"");
  s.backend = get<std::string>(j, "backend", "the file");
  if (s.backend != "auto" && s.backend != "cpu" && s.backend != "cuda")
    bad("unknown backend \"" + s.backend + "\"");
  s.seed = get<std::uint64_t>(j, "seed", "the file");
  const auto strokes = get<nlohmann::json>(j, "strokes", "the file");
  if (!strokes.is_array()) bad("\"strokes\" is not an array");
  for (std::size_t i = 0; i < strokes.size(); ++i) {
    const std::string where = "stroke " + std::to_string(i);
    const auto& js = strokes[i];
    if (!js.is_object()) bad(where + " is not an object");
    Stroke st;
    st.tool = parse_tool(get<std::string>(js, "tool", where), i);
    st.radius = get<float>(js, "radius", where);
    st.hardness = get<float>(js, "hardness", where);
    if (!(st.radius > 0 && st.radius < 1e5f)) bad(where + " radius is out of range (0, 100000)");
    if (!(st.hardness >= 0 && st.hardness <= 1)) bad(where + " hardness is out of range 0..1");
    const auto pts = get<nlohmann::json>(js, "points", where);
    if (!pts.is_array() || pts.empty()) bad(where + " has no points");
    for (const auto& p : pts) {
      if (!p.is_array() || p.size() != 2 || !p[0].is_number() || !p[1].is_number())
        bad(where + " has a point that is not [x, y]");
      const double x = p[0].get<double>(), y = p[1].get<double>();
      if (!std::isfinite(x) || !std::isfinite(y) || std::fabs(x) > 1e7 || std::fabs(y) > 1e7)
        bad(where + " has a point out of range");
      st.points.push_back({static_cast<float>(x), static_cast<float>(y)});
    }
    s.strokes.push_back(std::move(st));
  }
  return s;
}

void save_session(const std::filesystem::path& path, const Session& session, bool overwrite) {
  Session stored = session;
  // Keep the sidecar movable together with its photo: store the photo relative to the session.
  std::error_code ec;
  const auto base = std::filesystem::absolute(path, ec).parent_path();
  const auto photo = std::filesystem::absolute(session.photo, ec);
  if (!ec) {
    const auto rel = photo.lexically_relative(base);
    if (!rel.empty()) stored.photo = rel;
  }
  write_file_atomically(path, session_to_json(stored), overwrite);
}

Session load_session(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw Error(ErrorKind::bad_input, path.string() + ": cannot open session file");
  std::stringstream ss;
  ss << in.rdbuf();
  Session s;
  try {
    s = session_from_json(ss.str());
  } catch (const Error& e) {
    throw Error(ErrorKind::bad_input, path.string() + ": " + e.what());
  }
  if (s.photo.is_relative())
    s.photo = (std::filesystem::absolute(path).parent_path() / s.photo).lexically_normal();
  return s;
}

}  // namespace retarget
