// Pipeline::sketch, the live size slider's view: the plan's result at a reduced size from the
// cached analysis, leaving the pipeline's own results alone.
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <cstdint>
#include <thread>

#include "retarget/error.hpp"
#include "retarget/pipeline_worker.hpp"
#include "support/samples.hpp"

using retarget::Pipeline;
using retarget::ResizeMethod;
using retarget::Stage;

namespace {

double mean_abs_difference(const retarget::Image& a, const retarget::Image& b) {
  double sum = 0;
  for (int y = 0; y < a.height(); ++y)
    for (int x = 0; x < a.width() * a.channels(); ++x)
      sum += std::abs(int(a.row<std::uint8_t>(y)[x]) - int(b.row<std::uint8_t>(y)[x]));
  return sum / (static_cast<double>(a.width()) * a.height() * a.channels());
}

}  // namespace

TEST(PipelineSketch, AtThePhotosSizeItIsThePlansResult) {
  for (ResizeMethod m : {ResizeMethod::synthesis, ResizeMethod::seam, ResizeMethod::crop}) {
    Pipeline p(retarget::test::sample_at_width("dandelions.jpg", 240));
    p.set_method(m);
    p.set_target(150, 135);
    const retarget::Image sketch = p.sketch(1024, {});
    p.run_until(Stage::replay, {});
    const retarget::Image& initial = *p.results().initial;
    ASSERT_EQ(sketch.width(), initial.width()) << retarget::to_string(m);
    ASSERT_EQ(sketch.height(), initial.height());
    ASSERT_EQ(sketch.channels(), initial.channels());
    EXPECT_EQ(mean_abs_difference(sketch, initial), 0.0) << retarget::to_string(m);
  }
}

TEST(PipelineSketch, AReducedSketchLooksLikeThePlansResultAndRunsNoLaterStage) {
  Pipeline p(retarget::test::sample_at_width("dandelions.jpg", 480));
  p.set_method(ResizeMethod::synthesis);
  p.set_target(300, 270);
  p.run_until(Stage::replay, {});
  const retarget::Image initial = *p.results().initial;
  const int plans = p.stats(Stage::plan).runs;

  const retarget::Image sketch = p.sketch(160, {});
  EXPECT_EQ(sketch.width(), 100);  // 300 x 270 at a third
  EXPECT_EQ(sketch.height(), 90);
  EXPECT_EQ(p.stats(Stage::plan).runs, plans);
  EXPECT_EQ(p.stats(Stage::texture).runs, 1);
  ASSERT_TRUE(p.results().initial);
  EXPECT_EQ(p.results().initial->width(), 300);  // the run's results stay

  // The plan's result brought to the sketch's size, against the sketch: the same picture. A
  // uniform squeeze of the photo, which a plan that lost its way would resemble, differs more.
  Pipeline reduced(retarget::test::sample_at_width("dandelions.jpg", 160));
  reduced.set_method(ResizeMethod::scale);
  reduced.set_target(100, 90);
  reduced.run({});
  retarget::Photo plan_result;
  plan_result.pixels = initial;
  Pipeline shrunk(std::move(plan_result));
  shrunk.set_method(ResizeMethod::scale);
  shrunk.set_target(100, 90);
  shrunk.run({});
  const double to_plan = mean_abs_difference(sketch, *shrunk.results().result);
  const double to_squeeze = mean_abs_difference(sketch, *reduced.results().result);
  EXPECT_LT(to_plan, 0.6 * to_squeeze) << to_plan << " vs " << to_squeeze;
}

TEST(PipelineSketch, FollowsTheTargetWithoutRedoingTheAnalysis) {
  Pipeline p(retarget::test::sample_at_width("dandelions.jpg", 320));
  p.set_method(ResizeMethod::synthesis);
  for (int w : {300, 260, 200, 140, 400}) {
    p.set_target(w, 180);
    const retarget::Image s = p.sketch(160, {});
    EXPECT_EQ(s.width(), w / 2) << w;
    EXPECT_EQ(s.height(), 90) << w;
  }
  EXPECT_EQ(p.stats(Stage::texture).runs, 1);
  EXPECT_EQ(p.stats(Stage::significance).runs, 1);
  EXPECT_EQ(p.stats(Stage::plan).runs, 0);
}

TEST(PipelineSketch, BadSizesAreErrors) {
  Pipeline p(retarget::test::sample_at_width("dandelions.jpg", 160));
  p.set_target(1000, 90);  // over 4x the width
  EXPECT_THROW((void)p.sketch(80, {}), retarget::Error);
  p.set_target(100, 90);
  EXPECT_THROW((void)p.sketch(4, {}), retarget::Error);
}

TEST(PipelineWorker, ASketchJobSendsItsSketch) {
  retarget::PipelineWorker worker(retarget::test::sample_at_width("dandelions.jpg", 320));
  retarget::PipelineJob job;
  job.generation = 7;
  job.target_width = 200;
  job.target_height = 180;
  job.sketch_max_side = 160;
  worker.submit(job);
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(120);
  while (worker.busy() && std::chrono::steady_clock::now() < deadline)
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  bool sketched = false;
  for (const auto& e : worker.drain()) {
    EXPECT_NE(e.kind, retarget::PipelineEvent::Kind::finished);
    if (e.kind != retarget::PipelineEvent::Kind::sketch) continue;
    sketched = true;
    EXPECT_EQ(e.generation, 7u);
    ASSERT_TRUE(e.sketch);
    EXPECT_EQ(e.sketch->width(), 100);
    EXPECT_EQ(e.sketch->height(), 90);
  }
  EXPECT_TRUE(sketched);
}
