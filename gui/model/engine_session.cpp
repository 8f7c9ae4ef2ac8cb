// EngineSession: generations, stale-event dropping and the folding of events into EngineState.
#include "engine_session.hpp"

#include <utility>

#include "proxy.hpp"

namespace studio {

using retarget::PipelineEvent;
using retarget::Stage;

const char* to_string(EngineStatus s) {
  switch (s) {
    case EngineStatus::idle: return "idle";
    case EngineStatus::running: return "running";
    case EngineStatus::finished: return "finished";
    case EngineStatus::failed: return "failed";
    case EngineStatus::cancelled: return "cancelled";
  }
  return "";
}

EngineSession::EngineSession(std::unique_ptr<retarget::PipelineWorker> worker, double scale)
    : worker_(std::move(worker)), scale_(scale) {}

EngineSession::~EngineSession() {
  if (worker_) worker_->cancel();
}

retarget::PipelineJob EngineSession::job_for(const JobKey& key, std::vector<retarget::Stroke> strokes) {
  retarget::PipelineJob job;
  job.generation = ++state_.generation;
  job.target_width = to_proxy(key.target_width, scale_);
  job.target_height = to_proxy(key.target_height, scale_);
  job.method = key.method;
  job.backend = key.backend;
  job.seed = key.seed;
  job.strokes = to_proxy(std::move(strokes), scale_);
  return job;
}

std::uint64_t EngineSession::submit(const JobKey& key, std::vector<retarget::Stroke> strokes, Stage last) {
  retarget::PipelineJob job = job_for(key, std::move(strokes));
  job.last = last;
  sketch_.running = false;  // a sketch it replaces is cancelled
  state_.status = EngineStatus::running;
  state_.last = last;
  state_.progress = {};
  state_.preview = {};
  state_.energies.clear();
  state_.error.clear();
  state_.elapsed_ms = 0;
  submitted_key_ = key;
  started_ = std::chrono::steady_clock::now();
  worker_->submit(std::move(job));  // cancels the running job; its late events carry an old generation
  return state_.generation;
}

void EngineSession::submit_sketch(const JobKey& key, std::vector<retarget::Stroke> strokes, int max_side) {
  retarget::PipelineJob job = job_for(key, std::move(strokes));
  job.sketch_max_side = max_side;
  if (state_.status == EngineStatus::running) {
    state_.status = EngineStatus::idle;
    submitted_key_.reset();
  }
  sketch_.running = true;
  sketch_submitted_ = key;
  sketch_started_ = std::chrono::steady_clock::now();
  worker_->submit(std::move(job));
}

void EngineSession::cancel() {
  worker_->cancel();
  if (state_.status == EngineStatus::running) state_.status = EngineStatus::cancelled;
  sketch_.running = false;
}

bool EngineSession::poll() {
  std::vector<PipelineEvent> events = worker_->drain();
  bool changed = false;
  for (PipelineEvent& e : events) {
    if (e.generation != state_.generation) {
      ++state_.dropped_events;  // a job we replaced or cancelled: its news is no longer true
      continue;
    }
    if (sketch_.running)
      take_sketch(e);
    else
      take(e);
    changed = true;
  }
  if (state_.status == EngineStatus::running) {
    state_.elapsed_ms =
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - started_).count();
  }
  return changed;
}

void EngineSession::take_sketch(PipelineEvent& e) {
  if (e.kind == PipelineEvent::Kind::progress || e.kind == PipelineEvent::Kind::preview) return;
  sketch_.running = false;
  state_.stats = e.stats;  // a sketch may have run the analysis
  sketch_.ms =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - sketch_started_).count();
  if (e.kind == PipelineEvent::Kind::sketch) {
    sketch_.image = std::move(e.sketch);
    sketch_.key = sketch_submitted_;
    sketch_.error.clear();
  } else if (e.kind == PipelineEvent::Kind::failed) {
    sketch_.error = std::move(e.error);
  }
}

void EngineSession::take(PipelineEvent& e) {
  switch (e.kind) {
    case PipelineEvent::Kind::progress: state_.progress = std::move(e.progress); break;
    case PipelineEvent::Kind::preview: {
      const retarget::Preview& p = e.preview;
      if (state_.energies.empty() || state_.energies.back().level != p.level ||
          state_.energies.back().iteration != p.iteration)
        state_.energies.push_back({p.level, p.iteration, p.energy});
      state_.preview = std::move(e.preview);
      break;
    }
    case PipelineEvent::Kind::finished: {
      state_.status = EngineStatus::finished;
      state_.results = std::move(e.results);
      state_.stats = e.stats;
      state_.note = state_.results.note;
      const auto valid = [&](Stage s) { return state_.stats[static_cast<int>(s)].valid; };
      // Previews are coalesced when the UI is slow, so take the complete series from the report.
      if (state_.results.synthesis && valid(Stage::synthesis)) {
        state_.energies.clear();
        for (const retarget::LevelReport& level : state_.results.synthesis->levels)
          for (std::size_t k = 0; k < level.energy.size(); ++k)
            state_.energies.push_back({level.level, static_cast<int>(k), level.energy[k]});
      }
      if (valid(Stage::significance) || submitted_key_->method == retarget::ResizeMethod::scale)
        analysis_key_ = submitted_key_;
      const bool needs_synthesis = submitted_key_->method == retarget::ResizeMethod::synthesis;
      if (valid(Stage::replay) && (!needs_synthesis || valid(Stage::merge))) {
        result_key_ = submitted_key_;
        sketch_.image.reset();  // a result supersedes the size slider's sketch
      }
      break;
    }
    case PipelineEvent::Kind::failed:
      state_.status = EngineStatus::failed;
      state_.error = std::move(e.error);
      state_.stats = e.stats;
      break;
    case PipelineEvent::Kind::cancelled:
      state_.status = EngineStatus::cancelled;
      state_.stats = e.stats;
      break;
    case PipelineEvent::Kind::sketch: break;  // only a sketch job sends one (take_sketch)
  }
  if (e.kind != PipelineEvent::Kind::progress && e.kind != PipelineEvent::Kind::preview)
    state_.elapsed_ms =
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - started_).count();
}

}  // namespace studio
