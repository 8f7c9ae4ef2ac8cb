// PipelineWorker: one worker thread running a Pipeline, with events for the UI thread.
#include "retarget/pipeline_worker.hpp"

#include <exception>
#include <iterator>
#include <utility>

#include "retarget/error.hpp"

namespace retarget {

PipelineWorker::PipelineWorker(Photo photo, std::function<void()> wake, BackendFactory backends)
    : pipeline_(std::make_unique<Pipeline>(std::move(photo), std::move(backends))), wake_(std::move(wake)) {
  thread_ = std::jthread([this](std::stop_token stop) { loop(stop); });
}

PipelineWorker::~PipelineWorker() {
  {
    std::lock_guard lock(mutex_);
    job_stop_.request_stop();
  }
  thread_.request_stop();
  cv_.notify_all();
  // jthread joins here (declared last); the pipeline outlives it.
  if (thread_.joinable()) thread_.join();
}

void PipelineWorker::submit(PipelineJob job) {
  {
    std::lock_guard lock(mutex_);
    job_stop_.request_stop();  // the running job, if any, stops at its next check
    pending_ = std::move(job);
  }
  cv_.notify_all();
}

void PipelineWorker::cancel() {
  std::lock_guard lock(mutex_);
  job_stop_.request_stop();
  pending_.reset();
}

bool PipelineWorker::busy() const {
  std::lock_guard lock(mutex_);
  return running_ || pending_.has_value();
}

std::vector<PipelineEvent> PipelineWorker::drain() {
  std::lock_guard lock(mutex_);
  std::vector<PipelineEvent> out(std::make_move_iterator(events_.begin()),
                                 std::make_move_iterator(events_.end()));
  events_.clear();
  return out;
}

void PipelineWorker::push(PipelineEvent e) {
  {
    std::lock_guard lock(mutex_);
    // Progress and previews only matter as "the latest": coalesce them so a slow UI never falls behind.
    if (!events_.empty() && events_.back().kind == e.kind && events_.back().generation == e.generation &&
        (e.kind == PipelineEvent::Kind::progress || e.kind == PipelineEvent::Kind::preview))
      events_.back() = std::move(e);
    else
      events_.push_back(std::move(e));
  }
  if (wake_) wake_();
}

void PipelineWorker::loop(std::stop_token stop) {
  while (!stop.stop_requested()) {
    PipelineJob job;
    std::stop_token job_token;
    {
      std::unique_lock lock(mutex_);
      cv_.wait(lock, stop, [this] { return pending_.has_value(); });
      if (stop.stop_requested()) return;
      job = std::move(*pending_);
      pending_.reset();
      job_stop_ = std::stop_source();
      job_token = job_stop_.get_token();
      running_ = true;
    }
    const std::uint64_t gen = job.generation;
    JobControl control;
    control.stop = job_token;
    control.on_progress = [this, gen](const Progress& p) {
      PipelineEvent e;
      e.kind = PipelineEvent::Kind::progress;
      e.generation = gen;
      e.progress = p;
      push(std::move(e));
    };
    PreviewSink preview = [this, gen](const Preview& p) {
      PipelineEvent e;
      e.kind = PipelineEvent::Kind::preview;
      e.generation = gen;
      e.preview = p;
      push(std::move(e));
    };
    PipelineEvent done;
    done.generation = gen;
    try {
      pipeline_->set_target(job.target_width, job.target_height);
      pipeline_->set_method(job.method);
      pipeline_->set_backend(job.backend);
      pipeline_->set_seed(job.seed);
      pipeline_->set_strokes(std::move(job.strokes));
      if (job.sketch_max_side > 0) {
        done.sketch = std::make_shared<const Image>(pipeline_->sketch(job.sketch_max_side, control));
        done.kind = PipelineEvent::Kind::sketch;
      } else {
        pipeline_->run_until(job.last, control, preview);
        done.kind = PipelineEvent::Kind::finished;
        done.results = pipeline_->results();
      }
    } catch (const Error& e) {
      done.kind =
          e.kind() == ErrorKind::cancelled ? PipelineEvent::Kind::cancelled : PipelineEvent::Kind::failed;
      done.error = e.what();
    } catch (const std::exception& e) {
      done.kind = PipelineEvent::Kind::failed;
      done.error = std::string("internal error: ") + e.what();
    }
    for (int i = 0; i < kStageCount; ++i) done.stats[i] = pipeline_->stats(static_cast<Stage>(i));
    {
      std::lock_guard lock(mutex_);
      running_ = false;
    }
    push(std::move(done));
  }
}

}  // namespace retarget
