// Frame-time bookkeeping for the status bar and --stats: the UI must stay under 20 ms per frame
// while the engine works, so frames are counted separately for "engine busy" and "idle". Totals
// are a fixed-size histogram, so a session of hours costs no more memory than one of seconds.
#pragma once

#include <array>
#include <cstddef>
#include <deque>
#include <string>

namespace studio {

struct FrameSummary {
  std::size_t frames = 0;
  double mean_ms = 0, p95_ms = 0, max_ms = 0;
};

class FrameStats {
 public:
  static constexpr std::size_t kWindow = 120;  // frames in the rolling status-bar figure

  void record(double ms, bool engine_busy);
  FrameSummary recent() const;  // the last kWindow frames (exact)
  // Every frame since start (p95 to the histogram's 0.25 ms bins).
  FrameSummary busy() const { return busy_.summary(); }
  FrameSummary all() const { return all_.summary(); }
  std::string report() const;  // one line

 private:
  struct Totals {
    static constexpr double kBinMs = 0.25;
    static constexpr std::size_t kBins = 2000;  // 0..500 ms, the last bin holds everything above
    std::size_t count = 0;
    double sum = 0, max = 0;
    std::array<std::size_t, kBins> histogram{};
    void add(double ms);
    FrameSummary summary() const;
  };
  std::deque<float> recent_;
  Totals all_, busy_;
};

}  // namespace studio
