// The editor's side of the engine: one PipelineWorker per open photo, jobs tagged with a
// generation, and the events of the latest generation folded into an EngineState that panels read.
// No display: the wake callback (glfwPostEmptyEvent in the App) is the worker's only link to the UI.
//
// Threads: the worker calls `wake` on its own thread after queueing an event; everything here,
// including poll(), runs on the UI thread. Jobs are plain data copied into the worker, so no closure
// ever sees UI-owned state.
#pragma once

#include <array>
#include <chrono>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "retarget/pipeline_worker.hpp"

namespace studio {

// What a job computes from, minus the stroke data itself (strokes_id names the stroke list, see
// StrokeHistory::state_id). Equal keys give equal results.
struct JobKey {
  int target_width = 0, target_height = 0;
  retarget::ResizeMethod method = retarget::ResizeMethod::synthesis;
  retarget::BackendChoice backend = retarget::BackendChoice::automatic;
  std::uint64_t strokes_id = 0;
  std::uint64_t seed = 1;
  bool operator==(const JobKey&) const = default;
  // The analysis (T-mask, significance) depends on the strokes only.
  bool same_analysis(const JobKey& o) const { return strokes_id == o.strokes_id; }
};

enum class EngineStatus { idle, running, finished, failed, cancelled };
const char* to_string(EngineStatus s);

struct EnergySample {
  int level = 0, iteration = 0;
  double energy = 0;
};

struct EngineState {
  EngineStatus status = EngineStatus::idle;
  std::uint64_t generation = 0;                   // of the latest submitted job
  retarget::Stage last = retarget::Stage::merge;  // where that job stops
  retarget::Progress progress;                    // latest progress of that job
  retarget::Preview preview;                      // latest synthesis preview of that job (image null before)
  std::vector<EnergySample> energies;             // that job's synthesis energies, in arrival order
  retarget::PipelineResults results;              // of the last finished job
  std::array<retarget::StageStats, retarget::kStageCount> stats{};  // as of the last event
  std::string error;                                                // failed: the engine's one-line message
  std::string note;                                                 // e.g. a backend fallback
  double elapsed_ms = 0;                                            // of the latest job, so far
  std::uint64_t dropped_events = 0;                                 // events of stale generations, dropped
};

// The multi-operator sketch shown while a size slider is dragged (Pipeline::sketch): one job in
// flight at a time, so each arrives in the time of one sketch however fast the slider moves.
struct SketchState {
  std::shared_ptr<const retarget::Image> image;  // the latest (null before the first)
  std::optional<JobKey> key;                     // what it shows
  bool running = false;                          // a sketch job is in flight
  double ms = 0;                                 // the latest one's time from submission to arrival
  std::string error;                             // the latest one failed: why (the image stays)
};

class EngineSession {
 public:
  // `scale`: the worker's photo is a proxy of the document's at this scale (proxy.hpp); jobs are
  // keyed in the document's pixels and their target and strokes scaled on submission.
  explicit EngineSession(std::unique_ptr<retarget::PipelineWorker> worker, double scale = 1.0);
  ~EngineSession();  // cancels; the worker joins within ~100 ms (retire it off the UI thread)
  EngineSession(const EngineSession&) = delete;
  EngineSession& operator=(const EngineSession&) = delete;

  // Cancels whatever runs and starts this job; from now on only its events are taken.
  std::uint64_t submit(const JobKey& key, std::vector<retarget::Stroke> strokes,
                       retarget::Stage last = retarget::Stage::merge);
  // A sketch job (Pipeline::sketch at max_side) in place of whatever runs: a run it replaces is
  // cancelled and counts as never asked for.
  void submit_sketch(const JobKey& key, std::vector<retarget::Stroke> strokes, int max_side);
  void cancel();
  // Drains the worker's queue (call once per frame). Returns true when the state changed.
  bool poll();
  bool busy() const { return state_.status == EngineStatus::running; }
  double scale() const { return scale_; }  // proxy pixels per photo pixel; 1 without a proxy

  const EngineState& state() const { return state_; }
  const SketchState& sketch() const { return sketch_; }
  // The key of the last sketch asked for (nullopt before the first), arrived, failed or not.
  const std::optional<JobKey>& sketch_submitted() const { return sketch_submitted_; }
  // The key and last stage of the latest submitted job (nullopt before the first).
  const std::optional<JobKey>& submitted_key() const { return submitted_key_; }
  retarget::Stage submitted_last() const { return state_.last; }
  // What the displayed results were computed from: analysis (T-mask, significance) and result
  // (initial + final). nullopt while there is none. A view is out of date when its key differs
  // from the document's current one.
  const std::optional<JobKey>& analysis_key() const { return analysis_key_; }
  const std::optional<JobKey>& result_key() const { return result_key_; }

 private:
  void take(retarget::PipelineEvent& e);
  void take_sketch(retarget::PipelineEvent& e);
  // A job of the next generation for the key, its target and strokes at the worker's scale.
  retarget::PipelineJob job_for(const JobKey& key, std::vector<retarget::Stroke> strokes);

  std::unique_ptr<retarget::PipelineWorker> worker_;
  double scale_ = 1.0;
  EngineState state_;
  SketchState sketch_;
  std::optional<JobKey> sketch_submitted_;
  std::chrono::steady_clock::time_point sketch_started_{};
  std::optional<JobKey> submitted_key_, analysis_key_, result_key_;
  std::chrono::steady_clock::time_point started_{};
};

}  // namespace studio
