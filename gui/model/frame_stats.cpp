// FrameStats: rolling and total frame-time summaries (see frame_stats.hpp).
#include "frame_stats.hpp"

#include <algorithm>
#include <cstdio>
#include <numeric>
#include <vector>

namespace studio {

void FrameStats::Totals::add(double ms) {
  ++count;
  sum += ms;
  max = std::max(max, ms);
  histogram[std::min(kBins - 1, static_cast<std::size_t>(std::max(0.0, ms) / kBinMs))] += 1;
}

FrameSummary FrameStats::Totals::summary() const {
  FrameSummary s;
  s.frames = count;
  if (count == 0) return s;
  s.mean_ms = sum / count;
  s.max_ms = max;
  const std::size_t rank = (count * 95 + 99) / 100;  // the smallest value with 95% at or below it
  std::size_t seen = 0;
  for (std::size_t i = 0; i < kBins; ++i) {
    seen += histogram[i];
    if (seen >= rank) {
      s.p95_ms = std::min(max, (i + 1) * kBinMs);
      break;
    }
  }
  return s;
}

void FrameStats::record(double ms, bool engine_busy) {
  recent_.push_back(static_cast<float>(ms));
  if (recent_.size() > kWindow) recent_.pop_front();
  all_.add(ms);
  if (engine_busy) busy_.add(ms);
}

FrameSummary FrameStats::recent() const {
  FrameSummary s;
  s.frames = recent_.size();
  if (recent_.empty()) return s;
  std::vector<float> sorted(recent_.begin(), recent_.end());
  std::sort(sorted.begin(), sorted.end());
  s.mean_ms = std::accumulate(sorted.begin(), sorted.end(), 0.0) / sorted.size();
  s.p95_ms = sorted[std::min(sorted.size() - 1, sorted.size() * 95 / 100)];
  s.max_ms = sorted.back();
  return s;
}

std::string FrameStats::report() const {
  const FrameSummary a = all(), b = busy();
  char buf[256];
  std::snprintf(buf, sizeof buf,
                "frames %zu (mean %.2f ms, p95 %.2f ms, max %.2f ms); while the engine ran %zu "
                "(mean %.2f ms, p95 %.2f ms, max %.2f ms)",
                a.frames, a.mean_ms, a.p95_ms, a.max_ms, b.frames, b.mean_ms, b.p95_ms, b.max_ms);
  return buf;
}

}  // namespace studio
