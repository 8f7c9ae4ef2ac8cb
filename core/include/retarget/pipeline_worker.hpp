// Running a Pipeline on a worker thread: the editor submits jobs (plain data), the worker cancels
// the running one, and the UI thread drains progress, previews and results as events once per
// frame.
#pragma once

#include <array>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <functional>
#include <memory>
#include <mutex>
#include <optional>
#include <stop_token>
#include <string>
#include <thread>
#include <vector>

#include "retarget/io.hpp"
#include "retarget/pipeline.hpp"

namespace retarget {

// A job is plain data copied when it starts.
struct PipelineJob {
  std::uint64_t generation = 0;  // chosen by the caller; events carry it so stale ones can be dropped
  int target_width = 0, target_height = 0;
  ResizeMethod method = ResizeMethod::synthesis;
  BackendChoice backend = BackendChoice::automatic;
  std::uint64_t seed = 1;  // the synthesis seed (SynthesisOptions::seed)
  std::vector<Stroke> strokes;
  // The job stops after this stage (run_until): Stage::significance is the editor's analysis-only
  // job after a brush stroke, so the T-mask and heat map update without starting a synthesis.
  Stage last = Stage::merge;
  // Above 0: a sketch instead of a run (Pipeline::sketch at this size, for a size slider being
  // dragged); its event is Kind::sketch and `last` plays no part.
  int sketch_max_side = 0;
};

struct PipelineEvent {
  enum class Kind { progress, preview, sketch, finished, failed, cancelled };
  Kind kind = Kind::progress;
  std::uint64_t generation = 0;
  Progress progress;
  Preview preview;
  PipelineResults results;              // finished: a snapshot
  std::shared_ptr<const Image> sketch;  // sketch: the job's sketch
  std::array<StageStats, kStageCount> stats{};
  std::string error;  // failed: the one-line message
};

// Owns a Pipeline and one worker thread. submit() cancels the running job (it stops within
// ~100 ms) and queues the new one; the UI thread calls drain() once per frame. `wake` is called on
// the worker after an event is queued (the editor passes glfwPostEmptyEvent).
class PipelineWorker {
 public:
  PipelineWorker(Photo photo, std::function<void()> wake = {}, BackendFactory backends = cpu_only_backends());
  ~PipelineWorker();  // cancels and joins
  PipelineWorker(const PipelineWorker&) = delete;
  PipelineWorker& operator=(const PipelineWorker&) = delete;

  void submit(PipelineJob job);
  void cancel();  // stops the running job, if any
  std::vector<PipelineEvent> drain();
  bool busy() const;

 private:
  void loop(std::stop_token stop);
  void push(PipelineEvent e);

  std::unique_ptr<Pipeline> pipeline_;
  std::function<void()> wake_;
  mutable std::mutex mutex_;
  std::condition_variable_any cv_;
  std::optional<PipelineJob> pending_;
  std::stop_source job_stop_;
  bool running_ = false;
  std::deque<PipelineEvent> events_;
  std::jthread thread_;  // last: joins before the members above are destroyed
};

}  // namespace retarget
