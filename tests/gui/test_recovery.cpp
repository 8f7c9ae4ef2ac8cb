// Crash recovery: the recovery store keeps one session per photo, atomically, and gives it back
// only for that photo; a recovered session restored onto the document as loaded keeps the loaded
// state as the saved one, so the editor still asks before the recovered strokes are lost.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "document.hpp"
#include "recovery.hpp"
#include "support/images.hpp"
#include "support/temp_dir.hpp"

namespace {

namespace fs = std::filesystem;

retarget::Stroke stroke(float x, float y) {
  retarget::Stroke s;
  s.tool = retarget::StrokeTool::protect;
  s.radius = 15;
  s.points = {{x, y}, {x + 10, y + 5}};
  return s;
}

class Recovery : public ::testing::Test {
 protected:
  retarget::test::TempDir temp_{"retarget-gui-recovery"};
  const fs::path& dir_ = temp_.path();
};

}  // namespace

TEST_F(Recovery, TheFolderFollowsXdgStateHome) {
  EXPECT_EQ(studio::recovery_dir("/state", "/home/u"), fs::path("/state/retarget-studio/recovery"));
  EXPECT_EQ(studio::recovery_dir("relative", "/home/u"),
            fs::path("/home/u/.local/state/retarget-studio/recovery"));
  EXPECT_EQ(studio::recovery_dir(nullptr, "/home/u"),
            fs::path("/home/u/.local/state/retarget-studio/recovery"));
  EXPECT_FALSE(studio::recovery_dir(nullptr, nullptr));
}

TEST_F(Recovery, KeepsOneSessionPerPhotoAndGivesItBackForThatPhotoOnly) {
  const studio::RecoveryStore store(dir_ / "state" / "recovery");
  const fs::path a = dir_ / "a" / "photo.jpg", b = dir_ / "b" / "photo.jpg";
  EXPECT_NE(store.path_for(a), store.path_for(b));
  EXPECT_FALSE(store.load(a));
  retarget::Session s;
  s.photo = a;
  s.strokes = {stroke(10, 20), stroke(30, 40)};
  s.target_width = 300;
  s.target_height = 200;
  s.method = "seam";
  ASSERT_EQ(store.save(a, s), "");  // makes the folder
  const auto back = store.load(a);
  ASSERT_TRUE(back);
  EXPECT_EQ(back->strokes.size(), 2u);
  EXPECT_EQ(back->target_width, 300);
  EXPECT_EQ(back->method, "seam");
  EXPECT_EQ(fs::absolute(back->photo).lexically_normal(), fs::absolute(a).lexically_normal());
  EXPECT_FALSE(store.load(b));
  // Only the file itself is in the folder: the write went through a renamed temporary.
  int files = 0;
  for (const auto& e : fs::directory_iterator(dir_ / "state" / "recovery")) files += e.is_regular_file();
  EXPECT_EQ(files, 1);
  // A file that names another photo (a hash collision) or is malformed is no recovery.
  fs::copy_file(store.path_for(a), store.path_for(b));
  EXPECT_FALSE(store.load(b));
  std::ofstream(store.path_for(b)) << "{ not json";
  EXPECT_FALSE(store.load(b));
  store.remove(a);
  EXPECT_FALSE(store.load(a));
  EXPECT_FALSE(fs::exists(store.path_for(a)));
}

TEST_F(Recovery, AnUnwritableFolderIsAMessageNotAnException) {
  std::ofstream(dir_ / "file") << "x";
  const studio::RecoveryStore store(dir_ / "file" / "recovery");
  retarget::Session s;
  EXPECT_NE(store.save(dir_ / "photo.jpg", s), "");
}

TEST_F(Recovery, RestoredStrokesOnTopOfTheLoadedOnesAreUnsavedAndUndoable) {
  studio::Document doc = studio::make_document(dir_ / "p.jpg", retarget::test::blank_photo(400, 300));
  retarget::Session loaded;
  loaded.strokes = {stroke(1, 1)};
  studio::apply_session(doc, loaded);
  ASSERT_FALSE(doc.modified());
  retarget::Session recovered = loaded;
  recovered.strokes.push_back(stroke(50, 60));
  recovered.strokes.push_back(stroke(70, 80));
  recovered.target_width = 200;
  recovered.target_height = 300;
  studio::restore_session(doc, recovered);
  EXPECT_EQ(doc.history.undo_steps(), 3u);
  EXPECT_EQ(doc.target.width_px(), 200);
  EXPECT_TRUE(doc.modified());
  doc.history.undo();
  doc.history.undo();
  doc.target.set_pixels(400, 300);
  EXPECT_FALSE(doc.modified()) << "undoing the restored steps goes back to what was loaded";
}

TEST_F(Recovery, RestoredStrokesThatReplaceTheLoadedOnesStayUnsaved) {
  studio::Document doc = studio::make_document(dir_ / "p.jpg", retarget::test::blank_photo(400, 300));
  retarget::Session loaded;
  loaded.strokes = {stroke(1, 1), stroke(2, 2)};
  studio::apply_session(doc, loaded);
  retarget::Session recovered;  // the user had undone both and painted another
  recovered.strokes = {stroke(9, 9)};
  studio::restore_session(doc, recovered);
  EXPECT_EQ(doc.history.undo_steps(), 1u);
  EXPECT_TRUE(doc.modified());
  doc.history.undo();
  EXPECT_TRUE(doc.modified()) << "no state of this history is the one on disk";
  doc.mark_saved();
  EXPECT_FALSE(doc.modified());
}
