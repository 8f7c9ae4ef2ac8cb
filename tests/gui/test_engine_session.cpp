// The editor's engine link without a window: jobs through a real PipelineWorker, stale
// generations dropped, analysis-only jobs after a stroke, keys telling what is on display.
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <fstream>
#include <random>
#include <thread>
#include <vector>

#include "engine_session.hpp"
#include "gui/engine_wait.hpp"
#include "retarget/io.hpp"
#include "support/cpu_time.hpp"
#include "support/samples.hpp"

namespace {

using studio::EngineSession;
using studio::EngineStatus;
using studio::JobKey;
using studio::test::wait_idle;

retarget::Photo small_sample() {
  // The bundled sample, box-shrunk to 125x70 so a full run takes well under a second.
  retarget::Photo p = retarget::load_photo(retarget::test::sample_path("dandelions.jpg"));
  const int f = 4, w = p.pixels.width() / f, h = p.pixels.height() / f, c = p.pixels.channels();
  retarget::Image out(w, h, c, retarget::SampleType::u8);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x)
      for (int k = 0; k < c; ++k) {
        int sum = 0;
        for (int dy = 0; dy < f; ++dy)
          for (int dx = 0; dx < f; ++dx) sum += p.pixels.row<std::uint8_t>(y * f + dy)[(x * f + dx) * c + k];
        out.row<std::uint8_t>(y)[x * c + k] = static_cast<std::uint8_t>(sum / (f * f));
      }
  p.pixels = std::move(out);
  return p;
}

retarget::Stroke protect_stroke() {
  retarget::Stroke s;
  s.tool = retarget::StrokeTool::protect;
  s.radius = 6;
  s.points = {{20, 20}, {40, 30}};
  return s;
}

TEST(EngineSession, AnalysisThenResultWithCurrentKeys) {
  std::atomic<int> wakes{0};
  const retarget::Photo photo = small_sample();
  EngineSession s(std::make_unique<retarget::PipelineWorker>(photo, [&] { ++wakes; }));
  JobKey key{100, photo.pixels.height(), retarget::ResizeMethod::multiop, retarget::BackendChoice::cpu, 0};

  s.submit(key, {}, retarget::Stage::significance);
  EXPECT_TRUE(s.busy());
  wait_idle(s);
  ASSERT_EQ(s.state().status, EngineStatus::finished) << s.state().error;
  EXPECT_GT(wakes.load(), 0);  // the wake callback (glfwPostEmptyEvent in the editor) was called
  ASSERT_TRUE(s.analysis_key());
  EXPECT_TRUE(s.analysis_key()->same_analysis(key));
  EXPECT_FALSE(s.result_key());  // analysis only
  ASSERT_TRUE(s.state().results.tmask);
  ASSERT_TRUE(s.state().results.significance);
  EXPECT_EQ(s.state().results.significance->width(), photo.pixels.width());
  EXPECT_TRUE(s.state().stats[static_cast<int>(retarget::Stage::significance)].valid);

  s.submit(key, {}, retarget::Stage::merge);
  wait_idle(s);
  ASSERT_EQ(s.state().status, EngineStatus::finished) << s.state().error;
  ASSERT_TRUE(s.result_key());
  EXPECT_EQ(*s.result_key(), key);
  ASSERT_TRUE(s.state().results.result);
  EXPECT_EQ(s.state().results.result->width(), 100);
  // The analysis was cached: the second job did not recompute the texture stage.
  EXPECT_EQ(s.state().stats[static_cast<int>(retarget::Stage::texture)].runs, 1);

  // A stroke: a new key; until its job finishes, what is displayed is out of date.
  JobKey stroked = key;
  stroked.strokes_id = 7;
  s.submit(stroked, {protect_stroke()}, retarget::Stage::significance);
  EXPECT_FALSE(s.analysis_key()->same_analysis(stroked));
  wait_idle(s);
  EXPECT_TRUE(s.analysis_key()->same_analysis(stroked));
  EXPECT_FALSE(*s.result_key() == stroked);  // the result still is the unstroked one
  // Protect and discard strokes leave the T-mask alone: only significance and after recompute.
  EXPECT_EQ(s.state().stats[static_cast<int>(retarget::Stage::tmask)].runs, 1);
  EXPECT_EQ(s.state().stats[static_cast<int>(retarget::Stage::significance)].runs, 2);
}

TEST(EngineSession, StaleGenerationsAreDropped) {
  const retarget::Photo photo = small_sample();
  EngineSession s(std::make_unique<retarget::PipelineWorker>(photo));
  JobKey a{90, photo.pixels.height(), retarget::ResizeMethod::synthesis, retarget::BackendChoice::cpu, 0};
  JobKey b = a;
  b.method = retarget::ResizeMethod::seam;
  const auto g1 = s.submit(a, {}, retarget::Stage::merge);
  std::this_thread::sleep_for(std::chrono::milliseconds(50));  // let the first job start
  const auto g2 = s.submit(b, {}, retarget::Stage::merge);
  EXPECT_GT(g2, g1);
  wait_idle(s);
  ASSERT_EQ(s.state().status, EngineStatus::finished) << s.state().error;
  EXPECT_EQ(s.state().generation, g2);
  ASSERT_TRUE(s.result_key());
  EXPECT_EQ(s.result_key()->method, retarget::ResizeMethod::seam);
  EXPECT_GT(s.state().dropped_events, 0u);  // at least the first job's "cancelled"
  EXPECT_TRUE(s.state().energies.empty());  // seam carving has no synthesis energies
}

TEST(EngineSession, CancelStopsAndReportsCancelled) {
  const retarget::Photo photo = small_sample();
  EngineSession s(std::make_unique<retarget::PipelineWorker>(photo));
  JobKey a{80, photo.pixels.height(), retarget::ResizeMethod::synthesis, retarget::BackendChoice::cpu, 0};
  s.submit(a, {}, retarget::Stage::merge);
  std::this_thread::sleep_for(std::chrono::milliseconds(30));
  s.cancel();
  EXPECT_FALSE(s.busy());
  const double cpu0 = retarget::test::process_cpu_ms();
  wait_idle(s);
  // The worker's events of this generation settle as cancelled (or finished, if it was quicker).
  std::this_thread::sleep_for(std::chrono::milliseconds(200));
  s.poll();
  EXPECT_TRUE(s.state().status == EngineStatus::cancelled || s.state().status == EngineStatus::finished);
  // The work done after the cancel, as processor time (wall-clock time grows with the load).
  EXPECT_LT(retarget::test::process_cpu_ms() - cpu0, 2000.0);
}

TEST(EngineSession, FailedJobCarriesTheEngineMessage) {
  const retarget::Photo photo = small_sample();
  EngineSession s(std::make_unique<retarget::PipelineWorker>(photo));
  JobKey bad{photo.pixels.width() * 10, photo.pixels.height(), retarget::ResizeMethod::scale,
             retarget::BackendChoice::cpu, 0};
  s.submit(bad, {}, retarget::Stage::merge);
  wait_idle(s);
  EXPECT_EQ(s.state().status, EngineStatus::failed);
  EXPECT_FALSE(s.state().error.empty());
  EXPECT_FALSE(s.result_key());
}

}  // namespace

namespace {

// Resident memory of this process, from /proc/self/statm (MiB).
double resident_mib() {
  std::ifstream statm("/proc/self/statm");
  long long size = 0, resident = 0;
  statm >> size >> resident;
  return static_cast<double>(resident) * static_cast<double>(sysconf(_SC_PAGESIZE)) / (1024.0 * 1024.0);
}

}  // namespace

// One engine session, as a long editing session drives it: 200 jobs in a row with sizes, strokes
// and methods changing and a quarter of them cancelled at random moments. None fails, and the
// resident memory after the warm-up stays flat (a leak of a result per job would add ~10 MiB per
// 20 jobs here). Prints the curve.
TEST(EngineSession, TwoHundredJobsHoldMemoryFlat) {
  const retarget::Photo photo = small_sample();
  const int w = photo.pixels.width(), h = photo.pixels.height();
  EngineSession s(std::make_unique<retarget::PipelineWorker>(photo));
  std::mt19937 rng(20);
  const retarget::ResizeMethod methods[] = {retarget::ResizeMethod::scale, retarget::ResizeMethod::crop,
                                            retarget::ResizeMethod::seam, retarget::ResizeMethod::multiop,
                                            retarget::ResizeMethod::synthesis};
  std::vector<retarget::Stroke> strokes;
  std::uint64_t strokes_id = 0;
  double after_warmup = 0, peak = 0;
  int cancelled = 0, finished = 0;
  for (int job = 1; job <= 200; ++job) {
    const retarget::ResizeMethod method = methods[rng() % 5];
    const bool shrink_only = method == retarget::ResizeMethod::crop;
    JobKey key{static_cast<int>(w * (0.4 + 0.8 * (rng() % 1000) / 1000.0)), h, method,
               retarget::BackendChoice::cpu, strokes_id};
    if (rng() % 4 == 0) key.target_height = static_cast<int>(h * (0.6 + 0.6 * (rng() % 1000) / 1000.0));
    if (shrink_only)
      key.target_width = std::min(key.target_width, w), key.target_height = std::min(key.target_height, h);
    if (rng() % 3 == 0) {  // a stroke painted or undone
      if (strokes.size() < 4 || rng() % 2 == 0) {
        retarget::Stroke st = protect_stroke();
        // (Protected strokes are left out: one too wide for a crop is a user error.)
        const retarget::StrokeTool tools[] = {retarget::StrokeTool::tmask_add,
                                              retarget::StrokeTool::tmask_remove,
                                              retarget::StrokeTool::discard};
        st.tool = tools[rng() % 3];
        st.points = {{static_cast<float>(rng() % w), static_cast<float>(rng() % h)},
                     {static_cast<float>(rng() % w), static_cast<float>(rng() % h)}};
        strokes.push_back(st);
      } else {
        strokes.pop_back();
      }
      key.strokes_id = ++strokes_id;
    }
    s.submit(key, strokes);
    if (rng() % 4 == 0) {
      std::this_thread::sleep_for(std::chrono::milliseconds(rng() % 30));
      s.cancel();
    }
    wait_idle(s);
    ASSERT_NE(s.state().status, EngineStatus::failed) << "job " << job << ": " << s.state().error;
    cancelled += s.state().status == EngineStatus::cancelled;
    finished += s.state().status == EngineStatus::finished;
    const double rss = resident_mib();
    peak = std::max(peak, rss);
    if (job == 20) after_warmup = rss;
    if (job % 20 == 0) std::printf("[ memory ] after %3d jobs: resident %.1f MiB\n", job, rss);
  }
  std::printf("[ memory ] %d finished, %d cancelled; peak %.1f MiB\n", finished, cancelled, peak);
  EXPECT_GT(finished, 100);
  EXPECT_GT(cancelled, 10);
  EXPECT_LT(resident_mib() - after_warmup, 24.0) << "resident memory grew over 180 jobs";
}

TEST(EngineSession, ASketchStandsInForTheRunItReplacesUntilAResultComes) {
  const retarget::Photo photo = small_sample();  // 125 x 70
  EngineSession s(std::make_unique<retarget::PipelineWorker>(photo));
  const int h = photo.pixels.height();
  const JobKey first{100, h, retarget::ResizeMethod::synthesis, retarget::BackendChoice::cpu, 0};
  const JobKey dragged{80, h, retarget::ResizeMethod::synthesis, retarget::BackendChoice::cpu, 0};

  s.submit(first, {});
  s.submit_sketch(dragged, {}, 40);
  // The run it replaced is gone: nothing runs, nothing counts as asked for.
  EXPECT_FALSE(s.busy());
  EXPECT_FALSE(s.submitted_key());
  EXPECT_TRUE(s.sketch().running);
  const auto end = std::chrono::steady_clock::now() + std::chrono::seconds(120);
  while (s.sketch().running && std::chrono::steady_clock::now() < end) {
    s.poll();
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  ASSERT_FALSE(s.sketch().running);
  ASSERT_TRUE(s.sketch().image) << s.sketch().error;
  ASSERT_TRUE(s.sketch().key);
  EXPECT_EQ(*s.sketch().key, dragged);
  EXPECT_EQ(s.sketch().image->width(), 26);  // 80 of 125 at 40 px on the longer side
  EXPECT_EQ(s.sketch().image->height(), 22);
  EXPECT_GT(s.sketch().ms, 0.0);
  EXPECT_FALSE(s.result_key());  // the first run never finished

  // The run of the dragged size: its result supersedes the sketch.
  s.submit(dragged, {});
  wait_idle(s);
  ASSERT_TRUE(s.result_key());
  EXPECT_EQ(*s.result_key(), dragged);
  EXPECT_FALSE(s.sketch().image);
  ASSERT_TRUE(s.state().results.result);
  EXPECT_EQ(s.state().results.result->width(), 80);
}
