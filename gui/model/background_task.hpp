// One piece of blocking work (load a photo, encode an export, retire an engine) on its own thread,
// polled by the UI thread once per frame so that the UI never waits. The callable must own what it
// uses (move it in): it runs while the UI goes on changing its own state.
#pragma once

#include <chrono>
#include <future>
#include <utility>

namespace studio {

template <class T>
class BackgroundTask {
 public:
  template <class Fn>
  explicit BackgroundTask(Fn fn) : future_(std::async(std::launch::async, std::move(fn))) {}

  bool ready() const { return future_.wait_for(std::chrono::seconds(0)) == std::future_status::ready; }
  // Only once ready(); rethrows what the work threw.
  T take() { return future_.get(); }

 private:
  // std::async's future joins the thread in its destructor: a task dropped while running (at exit)
  // is waited for, never detached with references into freed state.
  std::future<T> future_;
};

}  // namespace studio
