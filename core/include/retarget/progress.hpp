// How long work reports progress and notices cancellation. A JobControl is per job (never global):
// the stage functions call report() at natural checkpoints, and check_cancel() there too.
#pragma once

#include <functional>
#include <stop_token>
#include <string>

#include "retarget/error.hpp"

namespace retarget {

struct Progress {
  std::string stage;      // "load", "significance", "plan", "replay", "save", ...
  int level = 0;          // pyramid level (synthesis), 0 when not applicable
  int iteration = 0;      // iteration within the stage
  double energy = 0.0;    // the stage's objective when it has one
  double fraction = 0.0;  // 0..1 within the stage
};

struct JobControl {
  std::stop_token stop;                              // default: never stops
  std::function<void(const Progress&)> on_progress;  // may be empty; called on the worker thread

  bool stop_requested() const { return stop.stop_requested(); }
  // Throws Error(cancelled) when a stop was requested. Cheap: call it in inner loops' outer level.
  void check_cancel() const {
    if (stop.stop_requested()) throw Error(ErrorKind::cancelled, "cancelled");
  }
  void report(const Progress& p) const {
    if (on_progress) on_progress(p);
  }
};

}  // namespace retarget
