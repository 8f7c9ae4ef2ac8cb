// Session round trips through the editor's state: Document -> Session -> sidecar file -> Session
// -> a fresh Document gives back the same strokes, target and parameters; a malformed session
// is refused before anything changes.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "document.hpp"
#include "retarget/error.hpp"
#include "support/images.hpp"
#include "support/temp_dir.hpp"

namespace {

namespace fs = std::filesystem;

retarget::Stroke stroke(retarget::StrokeTool tool, float x, float y, float r) {
  retarget::Stroke s;
  s.tool = tool;
  s.radius = r;
  s.hardness = 0.6f;
  s.points = {{x, y}, {x + 10, y + 5}, {x + 20, y}};
  return s;
}

class SessionState : public ::testing::Test {
 protected:
  retarget::test::TempDir temp_{"retarget-gui-session"};
  const fs::path& dir_ = temp_.path();
};

TEST_F(SessionState, RoundTripThroughDocument) {
  studio::Document doc = studio::make_document(dir_ / "field.jpg", retarget::test::blank_photo(500, 281));
  doc.history.push(stroke(retarget::StrokeTool::tmask_add, 40, 50, 12));
  doc.history.push(stroke(retarget::StrokeTool::protect, 200, 120, 30));
  doc.history.push(stroke(retarget::StrokeTool::discard, 10, 10, 5));
  doc.history.undo();  // undone strokes are not part of the session
  doc.target.set_width_percent(80);
  doc.method = retarget::ResizeMethod::multiop;
  doc.backend = retarget::BackendChoice::cpu;
  doc.seed = 42;
  EXPECT_TRUE(doc.modified());

  const fs::path file = doc.default_session_path();
  EXPECT_EQ(file, dir_ / "field.jpg.retarget.json");
  retarget::save_session(file, studio::to_session(doc));
  doc.mark_saved();
  EXPECT_FALSE(doc.modified());

  const retarget::Session loaded = retarget::load_session(file);
  EXPECT_EQ(loaded.photo, dir_ / "field.jpg");  // stored relative, resolved on load
  studio::Document back = studio::make_document(loaded.photo, retarget::test::blank_photo(500, 281));
  studio::apply_session(back, loaded);
  EXPECT_FALSE(back.modified());
  ASSERT_EQ(back.history.undo_steps(), 2u);
  EXPECT_EQ(back.history.applied()[0].tool, retarget::StrokeTool::tmask_add);
  EXPECT_EQ(back.history.applied()[1].tool, retarget::StrokeTool::protect);
  EXPECT_FLOAT_EQ(back.history.applied()[1].radius, 30.0f);
  EXPECT_FLOAT_EQ(back.history.applied()[1].hardness, 0.6f);
  EXPECT_EQ(back.history.applied()[1].points.size(), 3u);
  EXPECT_FLOAT_EQ(back.history.applied()[1].points[2].x, 220.0f);
  EXPECT_EQ(back.target.width_px(), 400);
  EXPECT_EQ(back.target.height_px(), 281);
  EXPECT_FALSE(back.target.aspect_locked());  // the lock is the editor's, not the session's
  EXPECT_EQ(back.method, retarget::ResizeMethod::multiop);
  EXPECT_EQ(back.backend, retarget::BackendChoice::cpu);
  EXPECT_EQ(back.seed, 42u);
  // Same strokes and parameters: the engine would be asked for the same work.
  EXPECT_EQ(back.job_key().target_width, doc.job_key().target_width);
  EXPECT_EQ(back.history.applied_copy().size(), doc.history.applied_copy().size());
  // The loaded strokes are undoable steps.
  EXPECT_TRUE(back.history.undo());
  EXPECT_TRUE(back.modified());
}

TEST_F(SessionState, UnchangedSizeIsStoredAsZero) {
  studio::Document doc = studio::make_document(dir_ / "a.png", retarget::test::blank_photo(64, 32));
  const retarget::Session s = studio::to_session(doc);
  EXPECT_EQ(s.target_width, 0);
  EXPECT_EQ(s.target_height, 0);
  studio::Document back = studio::make_document(dir_ / "a.png", retarget::test::blank_photo(64, 32));
  studio::apply_session(back, s);
  EXPECT_EQ(back.target.width_px(), 64);
  EXPECT_EQ(back.target.height_px(), 32);
}

TEST_F(SessionState, OneAxisChangedStoresBoth) {
  studio::Document doc = studio::make_document(dir_ / "a.png", retarget::test::blank_photo(64, 32));
  doc.target.set_aspect_locked(false);
  doc.target.set_width_px(48);
  const retarget::Session s = studio::to_session(doc);
  EXPECT_EQ(s.target_width, 48);
  EXPECT_EQ(s.target_height, 32);
}

TEST_F(SessionState, MalformedSessionChangesNothing) {
  studio::Document doc = studio::make_document(dir_ / "a.png", retarget::test::blank_photo(64, 32));
  doc.history.push(stroke(retarget::StrokeTool::tmask_add, 1, 1, 3));
  const fs::path bad = dir_ / "bad.json";
  for (const char* text : {"{ not json", R"({"version": 1})",
                           R"({"version":1,"photo":"a.png","target":{"width":0,"height":0},"method":"warp",
                               "backend":"auto","seed":1,"strokes":[]})",
                           R"({"version":1,"photo":"a.png","target":{"width":0,"height":0},"method":"seam",
                               "backend":"auto","seed":1,"strokes":[{"tool":"tmask_add","radius":-1,
                               "hardness":0.5,"points":[[1,2]]}]})"}) {
    std::ofstream(bad) << text;
    EXPECT_THROW(
        {
          const retarget::Session s = retarget::load_session(bad);
          studio::apply_session(doc, s);
        },
        retarget::Error)
        << text;
    EXPECT_EQ(doc.history.undo_steps(), 1u);
    EXPECT_EQ(doc.target.width_px(), 64);
  }
  EXPECT_THROW(retarget::load_session(dir_ / "missing.json"), retarget::Error);
}

TEST_F(SessionState, DefaultExportPathSitsNextToThePhoto) {
  studio::Document doc = studio::make_document(dir_ / "field.jpg", retarget::test::blank_photo(8, 8));
  EXPECT_EQ(doc.default_export_path(), dir_ / "field-retargeted.jpg");
}

}  // namespace
