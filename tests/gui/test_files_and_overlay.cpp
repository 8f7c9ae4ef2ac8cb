// Recent files, the config folder rule, resource lookup, frame statistics and the stroke overlay.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "frame_stats.hpp"
#include "recent_files.hpp"
#include "resources.hpp"
#include "stroke_overlay.hpp"
#include "support/temp_dir.hpp"

namespace {

namespace fs = std::filesystem;

TEST(RecentFiles, ConfigDirFollowsXdg) {
  EXPECT_EQ(studio::config_dir("/x/cfg", "/home/u"), fs::path("/x/cfg/retarget-studio"));
  EXPECT_EQ(studio::config_dir("", "/home/u"), fs::path("/home/u/.config/retarget-studio"));
  EXPECT_EQ(studio::config_dir("relative", "/home/u"), fs::path("/home/u/.config/retarget-studio"));
  EXPECT_EQ(studio::config_dir(nullptr, nullptr), std::nullopt);
}

TEST(RecentFiles, MostRecentFirstNoDuplicatesBounded) {
  studio::RecentFiles r;
  for (int i = 0; i < 15; ++i) r.add("/p/" + std::to_string(i) + ".jpg");
  r.add("/p/12.jpg");
  ASSERT_EQ(r.paths().size(), studio::RecentFiles::kMax);
  EXPECT_EQ(r.paths()[0], fs::path("/p/12.jpg"));
  EXPECT_EQ(r.paths()[1], fs::path("/p/14.jpg"));
  EXPECT_EQ(std::count(r.paths().begin(), r.paths().end(), fs::path("/p/12.jpg")), 1);
}

TEST(RecentFiles, SaveLoadAndBadFiles) {
  const retarget::test::TempDir temp("retarget-gui-recent");
  const fs::path& d = temp.path();
  const fs::path file = d / "sub" / "recent.json";
  studio::RecentFiles r;
  r.add("/a/one.jpg");
  r.add("/a/two.png");
  EXPECT_EQ(r.save(file), "");
  studio::RecentFiles back;
  EXPECT_TRUE(back.load(file));
  EXPECT_EQ(back.paths(), r.paths());
  std::ofstream(d / "bad.json") << "[1, 2";
  EXPECT_FALSE(back.load(d / "bad.json"));
  EXPECT_TRUE(back.paths().empty());
  EXPECT_FALSE(back.load(d / "missing.json"));
}

TEST(Resources, InstalledPrefixFirstThenSourceTree) {
  const retarget::test::TempDir temp("retarget-gui-res");
  const fs::path& d = temp.path();
  fs::create_directories(d / "prefix" / "bin");
  fs::create_directories(d / "prefix" / "share" / "retarget-studio" / "samples");
  fs::create_directories(d / "src" / "samples");
  std::ofstream(d / "src" / "samples" / "x.jpg") << "x";
  const auto dirs = studio::resource_dirs(d / "prefix" / "bin" / "retarget-studio", d / "src");
  EXPECT_EQ(studio::find_resource(dirs, "samples/x.jpg"), d / "src" / "samples" / "x.jpg");
  std::ofstream(d / "prefix" / "share" / "retarget-studio" / "samples" / "x.jpg") << "y";
  EXPECT_EQ(studio::find_resource(dirs, "samples/x.jpg"),
            d / "prefix" / "share" / "retarget-studio" / "samples" / "x.jpg");
  EXPECT_FALSE(studio::find_resource(dirs, "samples/none.jpg"));
}

TEST(FrameStats, SummariesAndBusyFrames) {
  studio::FrameStats f;
  for (int i = 1; i <= 100; ++i) f.record(i * 0.1, i > 50);
  EXPECT_EQ(f.all().frames, 100u);
  EXPECT_EQ(f.busy().frames, 50u);
  EXPECT_NEAR(f.all().mean_ms, 5.05, 1e-9);
  EXPECT_NEAR(f.all().max_ms, 10.0, 1e-9);
  EXPECT_NEAR(f.all().p95_ms, 9.5, 0.26);  // histogram bins of 0.25 ms
  EXPECT_NEAR(f.recent().p95_ms, 9.6, 1e-6);
  EXPECT_NE(f.report().find("while the engine ran 50"), std::string::npos);
}

TEST(StrokeOverlay, ChannelsPerToolLaterStrokesWin) {
  retarget::Stroke add;
  add.tool = retarget::StrokeTool::tmask_add;
  add.radius = 5;
  add.hardness = 1;
  add.points = {{20, 20}};
  retarget::Stroke erase = add;
  erase.tool = retarget::StrokeTool::tmask_remove;
  erase.points = {{24, 20}};
  retarget::Stroke protect = add;
  protect.tool = retarget::StrokeTool::protect;
  protect.points = {{60, 40}};
  const retarget::Image o = studio::stroke_overlay({add, erase, protect}, 100, 50);
  ASSERT_EQ(o.width(), 100);
  ASSERT_EQ(o.channels(), 4);
  auto px = [&](int x, int y, int c) { return o.row<std::uint8_t>(y)[4 * x + c]; };
  EXPECT_EQ(px(16, 20, 0), 255);  // only the add brush
  EXPECT_EQ(px(24, 20, 1), 255);  // the eraser, later, wins where they overlap
  EXPECT_EQ(px(22, 20, 0), 0);
  EXPECT_EQ(px(60, 40, 2), 255);
  EXPECT_EQ(px(90, 5, 0) + px(90, 5, 1) + px(90, 5, 2) + px(90, 5, 3), 0);
  // Large photos get a reduced overlay with the photo's proportions.
  const retarget::Image big = studio::stroke_overlay({}, 4000, 3000, 1024);
  EXPECT_EQ(big.width(), 1024);
  EXPECT_EQ(big.height(), 768);
}

}  // namespace
