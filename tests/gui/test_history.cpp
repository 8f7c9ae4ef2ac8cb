// Strokes to history: one stroke = one undo step, unlimited undo/redo, redo dropped by a new
// stroke, the saved marker and state ids the engine's job key relies on.
#include <gtest/gtest.h>

#include "history.hpp"
#include "stroke_builder.hpp"

namespace {

retarget::Stroke dab(float x, retarget::StrokeTool tool = retarget::StrokeTool::tmask_add) {
  retarget::Stroke s;
  s.tool = tool;
  s.points = {{x, 1.0f}};
  return s;
}

TEST(StrokeHistory, OneStrokeIsOneUndoStep) {
  studio::StrokeHistory h;
  EXPECT_FALSE(h.can_undo());
  EXPECT_FALSE(h.undo());
  h.push(dab(1));
  h.push(dab(2));
  ASSERT_EQ(h.applied().size(), 2u);
  EXPECT_TRUE(h.undo());
  ASSERT_EQ(h.applied().size(), 1u);
  EXPECT_EQ(h.applied()[0].points[0].x, 1.0f);
  EXPECT_TRUE(h.can_redo());
  EXPECT_TRUE(h.redo());
  EXPECT_EQ(h.applied().size(), 2u);
  EXPECT_FALSE(h.redo());
}

TEST(StrokeHistory, UnlimitedUndoAndRedo) {
  studio::StrokeHistory h;
  for (int i = 0; i < 5000; ++i) h.push(dab(static_cast<float>(i)));
  int undone = 0;
  while (h.undo()) ++undone;
  EXPECT_EQ(undone, 5000);
  EXPECT_TRUE(h.applied().empty());
  int redone = 0;
  while (h.redo()) ++redone;
  EXPECT_EQ(redone, 5000);
  EXPECT_EQ(h.applied().back().points[0].x, 4999.0f);
}

TEST(StrokeHistory, NewStrokeAfterUndoDropsTheRedoBranch) {
  studio::StrokeHistory h;
  h.push(dab(1));
  h.push(dab(2));
  h.undo();
  h.push(dab(3, retarget::StrokeTool::protect));
  EXPECT_FALSE(h.can_redo());
  ASSERT_EQ(h.applied().size(), 2u);
  EXPECT_EQ(h.applied()[1].tool, retarget::StrokeTool::protect);
}

TEST(StrokeHistory, StateIdNamesTheStrokeList) {
  studio::StrokeHistory h;
  EXPECT_EQ(h.state_id(), 0u);
  h.push(dab(1));
  const auto one = h.state_id();
  h.push(dab(2));
  const auto two = h.state_id();
  EXPECT_NE(one, two);
  h.undo();
  EXPECT_EQ(h.state_id(), one);
  h.redo();
  EXPECT_EQ(h.state_id(), two);  // same strokes, same id (revision differs)
  EXPECT_EQ(h.state_id_at(1), one);
  h.undo();
  h.push(dab(2));  // equal data, but a new step: a different state
  EXPECT_NE(h.state_id(), two);
}

TEST(StrokeHistory, ModifiedSinceSave) {
  studio::StrokeHistory h;
  EXPECT_FALSE(h.modified());
  h.push(dab(1));
  EXPECT_TRUE(h.modified());
  h.mark_saved();
  EXPECT_FALSE(h.modified());
  h.push(dab(2));
  EXPECT_TRUE(h.modified());
  h.undo();
  EXPECT_FALSE(h.modified());  // back where it was saved
  h.undo();
  EXPECT_TRUE(h.modified());
}

TEST(StrokeHistory, ResetFromSessionIsUndoableAndSaved) {
  studio::StrokeHistory h;
  h.push(dab(9));
  h.reset({dab(1), dab(2)});
  EXPECT_FALSE(h.modified());
  EXPECT_FALSE(h.can_redo());
  EXPECT_EQ(h.undo_steps(), 2u);
  h.undo();
  EXPECT_TRUE(h.modified());
}

TEST(StrokeBuilder, DragBecomesOneStrokeWithThinnedPoints) {
  studio::StrokeBuilder b;
  b.begin(retarget::StrokeTool::discard, 8.0f, 0.5f, 10, 10);
  for (int i = 1; i <= 100; ++i) b.add(10.0f + i * 0.5f, 10.0f);  // 50 px in half-pixel steps
  const auto s = b.finish(60.0f, 10.0f);
  ASSERT_TRUE(s.has_value());
  EXPECT_EQ(s->tool, retarget::StrokeTool::discard);
  EXPECT_FLOAT_EQ(s->radius, 8.0f);
  EXPECT_FLOAT_EQ(s->hardness, 0.5f);
  // Spacing 2 px (a quarter of the radius): about 26 points, first and last exact.
  EXPECT_GE(s->points.size(), 20u);
  EXPECT_LE(s->points.size(), 30u);
  EXPECT_FLOAT_EQ(s->points.front().x, 10.0f);
  EXPECT_FLOAT_EQ(s->points.back().x, 60.0f);
  EXPECT_FALSE(b.active());
  EXPECT_FALSE(b.finish(0, 0).has_value());

  studio::StrokeHistory h;
  h.push(*s);
  EXPECT_EQ(h.undo_steps(), 1u);
}

TEST(StrokeBuilder, ClickIsADab) {
  studio::StrokeBuilder b;
  b.begin(retarget::StrokeTool::tmask_add, 5.0f, 2.0f, 3, 4);  // hardness clamped to 1
  const auto s = b.finish(3, 4);
  ASSERT_TRUE(s.has_value());
  EXPECT_EQ(s->points.size(), 1u);
  EXPECT_FLOAT_EQ(s->hardness, 1.0f);
}

}  // namespace
