// The stage dependency table (retarget/pipeline_stages.hpp): what each input invalidates, and that
// the Pipeline recomputes exactly that, as far as the method needs it.
#include <gtest/gtest.h>

#include <array>
#include <functional>
#include <string>

#include "retarget/io.hpp"
#include "retarget/pipeline.hpp"
#include "support/samples.hpp"

namespace retarget {
namespace {

unsigned stages(std::initializer_list<Stage> s) {
  return bit_set_of(s);
}

TEST(PipelineStages, EachInputInvalidatesTheStagesThatReadItAndTheirReaders) {
  using enum Stage;
  EXPECT_EQ(invalidated_by(StageInput::significance_edits),
            stages({significance, plan, replay, synthesis, merge}));  // not texture, tmask, smoothing
  EXPECT_EQ(invalidated_by(StageInput::t_edits),
            stages({tmask, significance, plan, replay, synthesis, merge}));
  EXPECT_EQ(invalidated_by(StageInput::analysis), stages({significance, plan, replay, synthesis, merge}));
  EXPECT_EQ(invalidated_by(StageInput::target_size), stages({plan, replay, synthesis, merge}));
  EXPECT_EQ(invalidated_by(StageInput::method), stages({plan, replay, synthesis, merge}));
  EXPECT_EQ(invalidated_by(StageInput::backend), stages({synthesis, merge}));
  EXPECT_EQ(invalidated_by(StageInput::seed), stages({synthesis, merge}));
  const unsigned all = (1u << kStageCount) - 1;
  EXPECT_EQ(invalidated_by(StageInput::options), all);
  EXPECT_EQ(invalidated_by(StageInput::photo), all);
}

TEST(PipelineStages, TheSmoothingReadsOnlyThePhotoAndRunsBesideTheAnalysis) {
  const StageRule& s = rule(Stage::smoothing);
  EXPECT_EQ(s.reads_stages, 0u);
  EXPECT_EQ(s.reads_inputs, bit_set_of({StageInput::photo, StageInput::options}));
  EXPECT_TRUE(s.beside);
  EXPECT_TRUE(in_bit_set(rule(Stage::plan).reads_stages, Stage::smoothing));
  for (Stage other : {Stage::texture, Stage::tmask, Stage::significance})
    EXPECT_FALSE(in_bit_set(rule(other).reads_stages, Stage::smoothing)) << to_string(other);
  // Only the multi-operator plans are guided by it.
  EXPECT_TRUE(in_bit_set(s.methods, ResizeMethod::multiop));
  EXPECT_TRUE(in_bit_set(s.methods, ResizeMethod::synthesis));
  EXPECT_FALSE(in_bit_set(s.methods, ResizeMethod::seam));
}

// After each change the Pipeline runs exactly the stages the table invalidates that the method
// needs, each once.
TEST(PipelineStages, ThePipelineRecomputesWhatTheTableSays) {
  Pipeline p(test::sample_at_width("dandelions.jpg", 160));  // 160x90
  p.set_target(110, 90);
  p.run({});
  Stroke protect;
  protect.tool = StrokeTool::protect;
  protect.radius = 8;
  protect.points = {{40, 40}};
  Stroke add;
  add.tool = StrokeTool::tmask_add;
  add.radius = 6;
  add.points = {{10, 10}};
  const auto check = [&](StageInput input, ResizeMethod method, const std::function<void()>& change) {
    std::array<int, kStageCount> before{};
    for (int i = 0; i < kStageCount; ++i) before[i] = p.stats(static_cast<Stage>(i)).runs;
    change();
    p.run({});
    for (int i = 0; i < kStageCount; ++i) {
      const Stage s = static_cast<Stage>(i);
      const bool expected = in_bit_set(invalidated_by(input), s) && in_bit_set(rule(s).methods, method);
      EXPECT_EQ(p.stats(s).runs - before[i], expected ? 1 : 0)
          << to_string(s) << " after a change of input " << static_cast<int>(input);
    }
  };
  const ResizeMethod synthesis = ResizeMethod::synthesis;
  check(StageInput::target_size, synthesis, [&] { p.set_target(120, 90); });
  check(StageInput::seed, synthesis, [&] { p.set_seed(7); });
  check(StageInput::backend, synthesis, [&] { p.set_backend(BackendChoice::cpu); });
  check(StageInput::significance_edits, synthesis, [&] { p.set_strokes({protect}); });
  check(StageInput::t_edits, synthesis, [&] { p.set_strokes({protect, add}); });
  check(StageInput::method, ResizeMethod::multiop, [&] { p.set_method(ResizeMethod::multiop); });
  check(StageInput::options, ResizeMethod::multiop, [&] { p.set_options(PipelineOptions{}); });
  EXPECT_EQ(p.results().result->width(), 120);
}

}  // namespace
}  // namespace retarget
