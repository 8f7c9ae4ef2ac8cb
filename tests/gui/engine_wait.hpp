// Waiting for an EngineSession the way the UI does: polling until its latest job is over.
#pragma once

#include <gtest/gtest.h>

#include <chrono>
#include <thread>

#include "engine_session.hpp"

namespace studio::test {

inline void wait_idle(EngineSession& s, std::chrono::seconds timeout = std::chrono::seconds(120)) {
  const auto end = std::chrono::steady_clock::now() + timeout;
  do {
    s.poll();
    if (!s.busy()) return;
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  } while (std::chrono::steady_clock::now() < end);
  FAIL() << "the engine did not finish in time";
}

}  // namespace studio::test
