// Session sidecars: exact round trips, relative photo paths, and clear errors for malformed files.
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>

#include "retarget/error.hpp"
#include "retarget/session.hpp"
#include "support/temp_dir.hpp"

namespace fs = std::filesystem;

namespace {

retarget::Session sample_session() {
  retarget::Session s;
  s.photo = "/photos/field.jpg";
  s.target_width = 640;
  s.target_height = 0;
  s.method = "multiop";
  s.backend = "cpu";
  s.seed = 42;
  retarget::Stroke a;
  a.tool = retarget::StrokeTool::protect;
  a.radius = 12.5f;
  a.hardness = 0.25f;
  a.points = {{1.5f, 2.0f}, {30.25f, 40.0f}, {31.0f, 44.5f}};
  retarget::Stroke b;
  b.tool = retarget::StrokeTool::tmask_remove;
  b.points = {{100.0f, 7.0f}};
  s.strokes = {a, b};
  return s;
}

}  // namespace

TEST(Session, JsonRoundTripIsExact) {
  const retarget::Session s = sample_session();
  const retarget::Session r = retarget::session_from_json(retarget::session_to_json(s));
  EXPECT_EQ(r.photo, s.photo);
  EXPECT_EQ(r.target_width, 640);
  EXPECT_EQ(r.method, "multiop");
  EXPECT_EQ(r.backend, "cpu");
  EXPECT_EQ(r.seed, 42u);
  ASSERT_EQ(r.strokes.size(), 2u);
  EXPECT_EQ(r.strokes[0].tool, retarget::StrokeTool::protect);
  EXPECT_EQ(r.strokes[0].radius, 12.5f);
  EXPECT_EQ(r.strokes[0].hardness, 0.25f);
  ASSERT_EQ(r.strokes[0].points.size(), 3u);
  EXPECT_EQ(r.strokes[0].points[1].x, 30.25f);
  EXPECT_EQ(r.strokes[1].tool, retarget::StrokeTool::tmask_remove);
}

TEST(Session, FileRoundTripKeepsThePhotoNextToTheSidecar) {
  const retarget::test::TempDir temp("retarget-session");
  const fs::path& dir = temp.path();
  fs::create_directories(dir / "shoot");
  retarget::Session s = sample_session();
  s.photo = dir / "shoot" / "field.jpg";
  const fs::path sidecar = retarget::session_path_for(s.photo);
  EXPECT_EQ(sidecar.filename(), "field.jpg.retarget.json");
  retarget::save_session(sidecar, s);
  EXPECT_NE(std::ifstream(sidecar).peek(), EOF);
  // Stored relative, so the folder can move.
  const fs::path moved = dir / "moved";
  fs::rename(dir / "shoot", moved);
  const retarget::Session r = retarget::load_session(moved / "field.jpg.retarget.json");
  EXPECT_EQ(r.photo, moved / "field.jpg");
  EXPECT_EQ(r.strokes.size(), 2u);
}

TEST(Session, MalformedFilesAreRejectedWithAReason) {
  const std::string good = retarget::session_to_json(sample_session());
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"", "not valid JSON"},
      {"[1,2]", "not a JSON object"},
      {"{\"version\": 2}", "version"},
      {good.substr(0, good.size() / 2), "not valid JSON"},
      {"{\"version\": 888e8881}", "not valid JSON"},  // a number beyond a double (found by fuzzing)
  };
  for (const auto& [text, why] : cases) {
    try {
      retarget::session_from_json(text);
      ADD_FAILURE() << "accepted: " << text;
    } catch (const retarget::Error& e) {
      EXPECT_EQ(e.kind(), retarget::ErrorKind::bad_input);
      EXPECT_NE(std::string(e.what()).find(why), std::string::npos) << e.what();
    }
  }
  auto mutate = [&](const std::string& from, const std::string& to) {
    std::string t = good;
    const auto at = t.find(from);
    EXPECT_NE(at, std::string::npos) << from;
    t.replace(at, from.size(), to);
    return t;
  };
  EXPECT_THROW(retarget::session_from_json(mutate("\"protect\"", "\"smudge\"")), retarget::Error);
  EXPECT_THROW(retarget::session_from_json(mutate("12.5", "-3")), retarget::Error);
  EXPECT_THROW(retarget::session_from_json(mutate("0.25", "7")), retarget::Error);
  EXPECT_THROW(retarget::session_from_json(mutate("\"multiop\"", "\"magic\"")), retarget::Error);
  EXPECT_THROW(retarget::session_from_json(mutate("640", "-1")), retarget::Error);
  EXPECT_THROW(retarget::load_session("/nonexistent/x.retarget.json"), retarget::Error);
  // Numbers outside their field's range, or fractions where an integer belongs, are bad fields:
  // converting them would wrap or be undefined (found by fuzzing: a seed above 2^64).
  for (const auto& [from, to] :
       std::vector<std::pair<std::string, std::string>>{{"\"seed\": 42", "\"seed\": 18447404673709551615"},
                                                        {"\"seed\": 42", "\"seed\": -1"},
                                                        {"640", "1e300"},
                                                        {"640", "640.5"},
                                                        {"12.5", "1e300"},
                                                        {"0.25", "1e40"}}) {
    const std::string bad = mutate(from, to);
    try {
      retarget::session_from_json(bad);
      ADD_FAILURE() << "accepted " << to << " for " << from;
    } catch (const retarget::Error& e) {
      EXPECT_EQ(e.kind(), retarget::ErrorKind::bad_input) << e.what();
    }
  }
}
