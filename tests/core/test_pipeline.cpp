// The Pipeline recomputes exactly the stages an edit invalidates, reports errors as values, and
// the worker delivers results and stops promptly.
#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <string>
#include <thread>

#include "retarget/error.hpp"
#include "retarget/io.hpp"
#include "retarget/pipeline_worker.hpp"
#include "retarget/visualize.hpp"
#include "support/cpu_time.hpp"
#include "support/samples.hpp"

using retarget::Pipeline;
using retarget::ResizeMethod;
using retarget::Stage;

namespace {

// The dandelions sample at 160x90: small enough for synthesis in a unit test.
retarget::Photo small_sample() {
  return retarget::test::sample_at_width("dandelions.jpg", 160);
}

int runs(const Pipeline& p, Stage s) {
  return p.stats(s).runs;
}

}  // namespace

TEST(Pipeline, RecomputesOnlyInvalidatedStages) {
  Pipeline p(small_sample());
  p.set_method(ResizeMethod::synthesis);
  p.set_target(110, 90);
  p.run({});
  for (Stage s : {Stage::texture, Stage::tmask, Stage::significance, Stage::smoothing, Stage::plan,
                  Stage::replay, Stage::synthesis, Stage::merge})
    EXPECT_EQ(runs(p, s), 1) << retarget::to_string(s);
  ASSERT_TRUE(p.results().result);
  EXPECT_EQ(p.results().result->width(), 110);
  EXPECT_EQ(p.results().result->height(), 90);

  // Nothing changed: nothing runs.
  p.run({});
  EXPECT_EQ(runs(p, Stage::merge), 1);

  // A new target size: the plan and after, not the analysis or the smoothing.
  p.set_target(120, 90);
  p.run({});
  EXPECT_EQ(runs(p, Stage::texture), 1);
  EXPECT_EQ(runs(p, Stage::significance), 1);
  EXPECT_EQ(runs(p, Stage::smoothing), 1);
  EXPECT_EQ(runs(p, Stage::plan), 2);
  EXPECT_EQ(runs(p, Stage::merge), 2);
  EXPECT_EQ(p.results().result->width(), 120);

  // A protect stroke: significance and after, not the texture detection or the T-mask.
  retarget::Stroke protect;
  protect.tool = retarget::StrokeTool::protect;
  protect.radius = 8;
  protect.points = {{40, 40}};
  p.set_strokes({protect});
  p.run({});
  EXPECT_EQ(runs(p, Stage::texture), 1);
  EXPECT_EQ(runs(p, Stage::tmask), 1);
  EXPECT_EQ(runs(p, Stage::significance), 2);
  EXPECT_EQ(runs(p, Stage::smoothing), 1);
  EXPECT_EQ(p.results().significance->row<float>(40)[40], 1.0f);

  // A T-mask stroke: the T-mask and after, not the detection.
  retarget::Stroke add;
  add.tool = retarget::StrokeTool::tmask_add;
  add.radius = 6;
  add.points = {{10, 10}};
  p.set_strokes({protect, add});
  p.run({});
  EXPECT_EQ(runs(p, Stage::texture), 1);
  EXPECT_EQ(runs(p, Stage::tmask), 2);
  EXPECT_EQ(runs(p, Stage::significance), 3);
  EXPECT_EQ(p.results().tmask->row<std::uint8_t>(10)[10], 255);
}

TEST(Pipeline, MethodsWithoutSynthesisSkipIt) {
  Pipeline p(small_sample());
  p.set_method(ResizeMethod::seam);
  p.set_target(100, 90);
  p.run({});
  EXPECT_EQ(runs(p, Stage::synthesis), 0);
  EXPECT_EQ(runs(p, Stage::smoothing), 0);
  EXPECT_EQ(p.results().result, p.results().initial);
  p.set_method(ResizeMethod::scale);
  p.run({});
  EXPECT_EQ(runs(p, Stage::texture), 1);  // scaling needs no analysis; the earlier one stays cached
  EXPECT_EQ(p.results().result->width(), 100);
}

TEST(Pipeline, ImpossibleSizeIsAnErrorValue) {
  Pipeline p(small_sample());
  p.set_method(ResizeMethod::seam);
  p.set_target(1000, 90);  // more than 4x the 160-px source
  try {
    p.run({});
    FAIL() << "no error";
  } catch (const retarget::Error& e) {
    EXPECT_EQ(e.kind(), retarget::ErrorKind::usage);
    EXPECT_NE(std::string(e.what()).find("out of range"), std::string::npos) << e.what();
  }
}

TEST(PipelineWorker, DeliversResultsAndCancelsPromptly) {
  retarget::Photo photo = retarget::load_photo(retarget::test::sample_path("dandelions.jpg"));
  retarget::PipelineWorker worker(std::move(photo));
  retarget::PipelineJob job;
  job.generation = 1;
  job.target_width = 250;
  job.target_height = 281;
  job.method = ResizeMethod::synthesis;
  worker.submit(job);
  // Wait until the synthesis reports progress (the longest stage), then cancel and time how long
  // the worker takes to go idle. (SLIC takes no stop token, so waiting for the synthesis keeps a
  // running SLIC out of the measured time.)
  bool in_synthesis = false;
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(120);
  while (!in_synthesis && std::chrono::steady_clock::now() < deadline) {
    for (const auto& e : worker.drain())
      in_synthesis |= e.kind == retarget::PipelineEvent::Kind::progress && e.progress.stage == "synthesis";
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  }
  ASSERT_TRUE(in_synthesis);
  // Promptly: the work done after the request, as processor time, stays under 100 ms per thread
  // the synthesis may use (wall-clock time would grow with the machine's load).
  const double cpu0 = retarget::test::process_cpu_ms();
  worker.cancel();
  while (worker.busy()) std::this_thread::sleep_for(std::chrono::milliseconds(1));
  const double cpu_ms = retarget::test::process_cpu_ms() - cpu0;
  EXPECT_LT(cpu_ms, 100.0 * std::max(1u, std::thread::hardware_concurrency()));
  bool cancelled = false;
  for (const auto& e : worker.drain()) cancelled |= e.kind == retarget::PipelineEvent::Kind::cancelled;
  EXPECT_TRUE(cancelled);

  // A fast job runs to the end and reports its results with the generation it was given.
  job.generation = 2;
  job.method = ResizeMethod::seam;
  worker.submit(job);
  while (worker.busy()) std::this_thread::sleep_for(std::chrono::milliseconds(5));
  bool finished = false;
  for (const auto& e : worker.drain())
    if (e.kind == retarget::PipelineEvent::Kind::finished) {
      finished = true;
      EXPECT_EQ(e.generation, 2u);
      ASSERT_TRUE(e.results.result);
      EXPECT_EQ(e.results.result->width(), 250);
    }
  EXPECT_TRUE(finished);
}

TEST(Pipeline, WholeImageSynthesisNeedsNoMerge) {
  // 80% texture: the whole-image rule applies (> 70%), every pixel is synthesized, and the result is
  // the synthesis itself although the T-mask has a boundary; with half the photo textured the merge
  // re-synthesizes the band along it.
  for (const bool whole : {true, false}) {
    Pipeline p(small_sample());
    retarget::PipelineEdits edits;
    edits.tmask = retarget::Image(160, 90, 1, retarget::SampleType::u8);
    for (int y = 0; y < 90; ++y)
      for (int x = 0; x < 160; ++x) edits.tmask.row<std::uint8_t>(y)[x] = y >= (whole ? 18 : 45) ? 255 : 0;
    p.set_edits(std::move(edits));
    p.set_method(ResizeMethod::synthesis);
    p.set_target(110, 90);
    p.run({});
    const auto& r = p.results();
    ASSERT_TRUE(r.synthesis && r.result && r.before_merge);
    EXPECT_EQ(r.synthesis->whole_image, whole);
    // The result is in the photo's sample type (u8 here): compare with the synthesis rounded alike.
    ASSERT_EQ(r.result->type(), retarget::SampleType::u8);
    const retarget::Image synthesized = retarget::convert(*r.before_merge, retarget::SampleType::u8);
    int changed = 0;
    for (int y = 0; y < 90; ++y)
      for (int x = 0; x < 110 * 3; ++x)
        changed += r.result->row<std::uint8_t>(y)[x] != synthesized.row<std::uint8_t>(y)[x];
    if (whole)
      EXPECT_EQ(changed, 0) << "the result is not the synthesis itself";
    else
      EXPECT_GT(changed, 100) << "the merge changed (almost) nothing";
  }
}

// The backend is made on another thread while the analysis runs, once per choice, and a factory
// error still surfaces as the synthesis stage's error with the analysis kept.
TEST(Pipeline, MakesTheBackendBesideTheAnalysis) {
  std::atomic<int> made{0};
  std::atomic<bool> other_thread{false};
  const std::thread::id caller = std::this_thread::get_id();
  retarget::BackendFactory factory = [&](retarget::BackendChoice choice, std::string& note) {
    if (choice == retarget::BackendChoice::cuda)
      throw retarget::Error(retarget::ErrorKind::usage, "no GPU here");
    ++made;
    other_thread = std::this_thread::get_id() != caller;
    note = "made by the test";
    return retarget::make_cpu_backend();
  };
  Pipeline p(small_sample(), factory);
  p.set_target(110, 90);
  p.run({});
  EXPECT_EQ(made.load(), 1);
  EXPECT_TRUE(other_thread.load());
  EXPECT_EQ(p.results().note.rfind("made by the test", 0), 0u) << p.results().note;
  p.set_target(120, 90);
  p.run({});
  EXPECT_EQ(made.load(), 1);  // kept while the choice stands

  p.set_backend(retarget::BackendChoice::cuda);
  try {
    p.run({});
    FAIL() << "the factory's error was lost";
  } catch (const retarget::Error& e) {
    EXPECT_EQ(std::string(e.what()), "no GPU here");
  }
  EXPECT_EQ(runs(p, Stage::plan), 2);  // the analysis and the plan stay cached
  p.set_backend(retarget::BackendChoice::cpu);
  p.run({});
  EXPECT_EQ(made.load(), 2);
  EXPECT_EQ(p.results().result->width(), 120);

  // An analysis-only run makes no backend.
  Pipeline q(small_sample(), factory);
  q.run_until(Stage::significance, {});
  EXPECT_EQ(made.load(), 2);
}

// An earlier stage's error stops the smoothing that runs beside it; nothing half-done is kept, and
// the next run after the correction computes every stage once.
TEST(Pipeline, ErrorBesideTheSmoothingKeepsNothingHalfDone) {
  Pipeline p(small_sample());
  p.set_target(110, 90);
  retarget::PipelineEdits bad;
  bad.tmask = retarget::Image(7, 5, 1, retarget::SampleType::u8);  // not the photo's size
  p.set_edits(bad);
  EXPECT_THROW(p.run({}), retarget::Error);
  EXPECT_FALSE(p.stats(Stage::smoothing).valid);
  EXPECT_FALSE(p.results().smoothed);
  p.set_edits({});
  p.run({});
  EXPECT_EQ(runs(p, Stage::smoothing), 1);
  EXPECT_EQ(runs(p, Stage::tmask), 1);
  ASSERT_TRUE(p.results().smoothed);
  EXPECT_EQ(p.results().result->width(), 110);
}

// A T-region entirely protected leaves nothing to synthesize: the result is the operator plan's,
// with a note, rather than an error.
TEST(Pipeline, NothingLeftToSynthesizeGivesThePlansResult) {
  Pipeline p(small_sample());
  retarget::PipelineEdits edits;
  edits.tmask = retarget::Image(160, 90, 1, retarget::SampleType::u8);
  edits.protect = retarget::Image(160, 90, 1, retarget::SampleType::u8);
  for (int y = 30; y < 60; ++y)
    for (int x = 60; x < 90; ++x)
      edits.tmask.row<std::uint8_t>(y)[x] = edits.protect.row<std::uint8_t>(y)[x] = 255;
  p.set_edits(std::move(edits));
  p.set_method(ResizeMethod::synthesis);
  p.set_target(110, 90);
  p.run({});
  const auto& r = p.results();
  ASSERT_TRUE(r.result && r.initial);
  EXPECT_FALSE(r.synthesis);
  EXPECT_EQ(r.result, r.initial);
  EXPECT_EQ(r.result->width(), 110);
  EXPECT_NE(r.note.find("no texture left"), std::string::npos) << r.note;
}

// Where the plan crops or carves a pure texture its result is already whole, and a synthesis that
// is less coherent with the photo (similarity.hpp) gives way to it, with a note. With the
// comparison off, the synthesis is the result.
TEST(Pipeline, ASynthesisLessCoherentThanItsStartGivesWayToIt) {
  for (const double tolerance : {1.1, 0.0}) {
    Pipeline p(retarget::load_photo(retarget::test::sample_path("grass.png")));
    retarget::PipelineOptions options;
    options.synthesis_coherence_tolerance = tolerance;
    p.set_options(options);
    p.set_method(ResizeMethod::synthesis);
    p.set_target(250, 500);
    p.run({});
    const auto& r = p.results();
    ASSERT_TRUE(r.synthesis && r.result && r.initial && r.before_merge);
    if (tolerance > 0) {
      EXPECT_GT(r.plan_coherence.mean, 0.0);
      EXPECT_GT(r.synthesis_coherence.mean, r.plan_coherence.mean * tolerance);
      EXPECT_GT(r.synthesis_coherence.worst * tolerance, r.plan_coherence.worst);
      EXPECT_TRUE(r.synthesis_discarded);
      EXPECT_EQ(r.result, r.initial);
      EXPECT_NE(r.note.find("less coherent than the operator plan's result"), std::string::npos) << r.note;
    } else {
      EXPECT_EQ(r.plan_coherence.mean, 0.0);
      EXPECT_FALSE(r.synthesis_discarded);
      EXPECT_EQ(r.note.find("less coherent"), std::string::npos) << r.note;
      ASSERT_EQ(r.result->size_bytes(), r.initial->size_bytes());
      EXPECT_NE(std::memcmp(r.result->data(), r.initial->data(), r.result->size_bytes()), 0)
          << "the result is the plan's, not the synthesis";
    }
  }
}

// The synthesis and the merge borrow the pipeline's photo instead of copying it: after a merge
// stopped halfway and after finished ones, a rerun gives what a fresh pipeline gives.
TEST(Pipeline, ThePhotoSurvivesTheStagesThatBorrowIt) {
  // cameraman at 160 px keeps its subject out of the T-region: the merge has a band.
  const retarget::Photo photo = retarget::test::sample_at_width("cameraman.png", 160);
  Pipeline fresh(photo);
  fresh.set_target(110, 160);
  fresh.run({});
  ASSERT_TRUE(fresh.results().result);

  ASSERT_FALSE(fresh.results().merge_levels.empty());
  // The finest synthesis level's view is the synthesized image itself, not a copy of it.
  ASSERT_FALSE(fresh.results().levels.empty());
  EXPECT_EQ(fresh.results().levels.back(), fresh.results().before_merge);

  Pipeline p(photo);
  p.set_target(110, 160);
  std::stop_source stop;
  retarget::JobControl job{stop.get_token(), [&](const retarget::Progress& pr) {
                             if (pr.stage == "merge") stop.request_stop();
                           }};
  try {
    p.run(job);
    FAIL() << "the merge was not stopped";
  } catch (const retarget::Error& e) {
    EXPECT_EQ(e.kind(), retarget::ErrorKind::cancelled) << e.what();
  }
  p.run({});
  ASSERT_TRUE(p.results().result);
  const retarget::Image& a = *fresh.results().result;
  const retarget::Image& b = *p.results().result;
  ASSERT_EQ(a.size_bytes(), b.size_bytes());
  EXPECT_EQ(std::memcmp(a.data(), b.data(), a.size_bytes()), 0);
  p.set_seed(2);  // synthesis and merge again, on the photo given back
  p.run({});
  p.set_seed(1);
  p.run({});
  EXPECT_EQ(std::memcmp(a.data(), p.results().result->data(), a.size_bytes()), 0);
}

// keep_levels off: no level images are kept (no copies made for them), the result is the same.
TEST(Pipeline, WithoutLevelImagesTheResultIsTheSame) {
  Pipeline kept(small_sample()), dropped(small_sample());
  retarget::PipelineOptions o;
  o.keep_levels = false;
  dropped.set_options(o);
  for (Pipeline* p : {&kept, &dropped}) {
    p->set_target(110, 90);
    p->run({});
  }
  EXPECT_FALSE(kept.results().levels.empty());
  EXPECT_TRUE(dropped.results().levels.empty());
  const retarget::Image &a = *kept.results().result, &b = *dropped.results().result;
  ASSERT_EQ(a.size_bytes(), b.size_bytes());
  EXPECT_EQ(std::memcmp(a.data(), b.data(), a.size_bytes()), 0);
  ASSERT_TRUE(dropped.results().synthesis);
  EXPECT_FALSE(dropped.results().synthesis->levels.empty());  // the level reports stay
}
