// View transform (zoom at the cursor, fit), the shortcut table, the command line and the
// view names: the editor's input handling without a window.
#include <gtest/gtest.h>

#define GLFW_INCLUDE_NONE
#include <GLFW/glfw3.h>

#include <algorithm>

#include "cli_args.hpp"
#include "editor_state.hpp"
#include "shortcuts.hpp"
#include "view_transform.hpp"

namespace {

using studio::Action;
using studio::Command;

TEST(ViewTransform, ZoomKeepsThePointUnderTheCursor) {
  studio::ViewTransform v;
  v.fit({0, 0, 500, 281}, {800, 600});
  const studio::Vec2 cursor{123, 321};
  const studio::Vec2 before = v.to_world(cursor);
  v.zoom_at(cursor, 3.0f);
  const studio::Vec2 after = v.to_world(cursor);
  EXPECT_NEAR(before.x, after.x, 1e-3);
  EXPECT_NEAR(before.y, after.y, 1e-3);
  v.zoom_at(cursor, 1e9f);
  EXPECT_FLOAT_EQ(v.zoom(), studio::ViewTransform::kMaxZoom);
}

TEST(ViewTransform, FitCentresWithAMargin) {
  studio::ViewTransform v;
  v.fit({0, 0, 400, 200}, {832, 632}, 16);
  EXPECT_FLOAT_EQ(v.zoom(), 2.0f);
  const studio::Vec2 c = v.to_canvas({200, 100});
  EXPECT_FLOAT_EQ(c.x, 416);
  EXPECT_FLOAT_EQ(c.y, 316);
  v.pan({10, -5});
  EXPECT_FLOAT_EQ(v.to_canvas({200, 100}).x, 426);
  const studio::ViewTransform s = v.scaled(2);
  EXPECT_FLOAT_EQ(s.to_canvas({200, 100}).x, 852);
}

TEST(ViewTransform, United) {
  const studio::Rect u = studio::united({0, 0, 10, 10}, {-5, 2, 30, 3});
  EXPECT_FLOAT_EQ(u.x, -5);
  EXPECT_FLOAT_EQ(u.w, 30);
  EXPECT_FLOAT_EQ(u.h, 10);
}

TEST(Shortcuts, EditorBindings) {
  auto is = [](const std::optional<Command>& c, Action a) {
    return c && std::holds_alternative<Action>(*c) && std::get<Action>(*c) == a;
  };
  using studio::shortcut_for;
  EXPECT_TRUE(is(shortcut_for({GLFW_KEY_O, true}), Action::open_photo_dialog));
  EXPECT_TRUE(is(shortcut_for({GLFW_KEY_S, true}), Action::save_session));
  EXPECT_TRUE(is(shortcut_for({GLFW_KEY_S, true, true}), Action::save_session_as_dialog));
  EXPECT_TRUE(is(shortcut_for({GLFW_KEY_E, true}), Action::export_dialog));
  EXPECT_TRUE(is(shortcut_for({GLFW_KEY_Z, true}), Action::undo));
  EXPECT_TRUE(is(shortcut_for({GLFW_KEY_Z, true, true}), Action::redo));
  EXPECT_TRUE(is(shortcut_for({GLFW_KEY_B}), Action::tool_tmask_add));
  EXPECT_TRUE(is(shortcut_for({GLFW_KEY_E}), Action::tool_tmask_remove));
  EXPECT_TRUE(is(shortcut_for({GLFW_KEY_P}), Action::tool_protect));
  EXPECT_TRUE(is(shortcut_for({GLFW_KEY_D}), Action::tool_discard));
  EXPECT_TRUE(is(shortcut_for({GLFW_KEY_LEFT_BRACKET}), Action::brush_smaller));
  EXPECT_TRUE(is(shortcut_for({GLFW_KEY_RIGHT_BRACKET}), Action::brush_larger));
  EXPECT_TRUE(is(shortcut_for({GLFW_KEY_TAB}), Action::cycle_overlay));
  EXPECT_TRUE(is(shortcut_for({GLFW_KEY_F}), Action::fit));
  EXPECT_TRUE(is(shortcut_for({GLFW_KEY_R}), Action::run));
  EXPECT_TRUE(is(shortcut_for({GLFW_KEY_ENTER, true}), Action::run));
  EXPECT_TRUE(is(shortcut_for({GLFW_KEY_ESCAPE}), Action::cancel));
  EXPECT_FALSE(shortcut_for({GLFW_KEY_B, false, false, true}));  // Alt is left to the system
  EXPECT_FALSE(shortcut_for({GLFW_KEY_R, false, true}));
  const auto view = shortcut_for({GLFW_KEY_7});
  ASSERT_TRUE(view && std::holds_alternative<studio::ShowView>(*view));
  EXPECT_EQ(std::get<studio::ShowView>(*view).view, studio::View::split);
  // Every key the table answers is in the list the App scans.
  for (int key = GLFW_KEY_SPACE; key <= GLFW_KEY_LAST; ++key)
    for (int mods = 0; mods < 4; ++mods)
      if (shortcut_for({key, (mods & 1) != 0, (mods & 2) != 0})) {
        const auto keys = studio::shortcut_keys();
        EXPECT_NE(std::find(keys.begin(), keys.end(), key), keys.end()) << key;
      }
}

TEST(Views, NamesAndOverlayCycle) {
  for (int i = 0; i < studio::kViewCount; ++i) {
    const auto v = static_cast<studio::View>(i);
    EXPECT_EQ(studio::parse_view(studio::view_name(v)), v);
  }
  EXPECT_FALSE(studio::parse_view("nope"));
  EXPECT_EQ(studio::next_overlay(studio::View::original), studio::View::tmask);
  EXPECT_EQ(studio::next_overlay(studio::View::tmask), studio::View::saliency);
  EXPECT_EQ(studio::next_overlay(studio::View::saliency), studio::View::original);
  EXPECT_EQ(studio::next_overlay(studio::View::original, true), studio::View::saliency);
  EXPECT_EQ(studio::next_overlay(studio::View::result), studio::View::original);
}

TEST(CommandLine, PhotoSessionSizesAndHooks) {
  const auto r = studio::parse_cli({"in.jpg", "--width", "80%", "--height", "300", "--export", "out.png",
                                    "--quit-after-export", "--view", "split", "--screenshot", "s.png",
                                    "--method", "multiop", "--window", "1600x1000", "--stats"});
  ASSERT_EQ(r.error, "");
  const studio::CliArgs& a = r.args;
  EXPECT_EQ(a.photo, std::filesystem::path("in.jpg"));
  ASSERT_TRUE(a.width && a.height);
  EXPECT_TRUE(a.width->percent);
  EXPECT_EQ(a.width->value, 80);
  EXPECT_FALSE(a.height->percent);
  EXPECT_EQ(a.export_path, std::filesystem::path("out.png"));
  EXPECT_TRUE(a.quit_after_export);
  EXPECT_TRUE(a.run);  // --export implies a full run
  EXPECT_EQ(a.view, studio::View::split);
  EXPECT_EQ(a.method, "multiop");
  EXPECT_EQ(a.window_width, 1600);
  EXPECT_TRUE(a.stats);
}

TEST(CommandLine, ErrorsNameTheBadValue) {
  EXPECT_NE(studio::parse_cli({"--width", "wide"}).error.find("wide"), std::string::npos);
  EXPECT_NE(studio::parse_cli({"--width"}).error.find("needs a value"), std::string::npos);
  EXPECT_NE(studio::parse_cli({"--frobnicate"}).error.find("unknown option"), std::string::npos);
  EXPECT_NE(studio::parse_cli({"a.jpg", "b.jpg"}).error.find("more than one"), std::string::npos);
  EXPECT_NE(studio::parse_cli({"--view", "x"}).error.find("--view"), std::string::npos);
  EXPECT_NE(studio::parse_cli({"--quit-after-export"}).error.find("--export"), std::string::npos);
  EXPECT_NE(studio::parse_cli({"--quality", "0"}).error.find("1..100"), std::string::npos);
  EXPECT_NE(studio::parse_cli({"--window", "10x10"}).error.find("WIDTHxHEIGHT"), std::string::npos);
  EXPECT_EQ(studio::parse_cli({}).error, "");
  EXPECT_FALSE(studio::parse_cli({}).args.photo.has_value());
}

}  // namespace
