// Progress bar drawing. Redraws at most every 50 ms so a fast stage does not flood the terminal.
#include "progress_bar.hpp"

#include <unistd.h>

#include <algorithm>
#include <cstdio>

namespace retarget::cli {

ProgressBar::ProgressBar(bool quiet) : quiet_(quiet), tty_(isatty(STDERR_FILENO) == 1) {}

ProgressBar::~ProgressBar() {
  finish();
}

void ProgressBar::update(const Progress& p) {
  if (quiet_) return;
  const bool new_stage = p.stage != stage_;
  if (!tty_) return;  // piped or redirected stderr: only the summary and errors, one line each
  const auto now = std::chrono::steady_clock::now();
  const int permille = static_cast<int>(std::clamp(p.fraction, 0.0, 1.0) * 1000.0);
  if (!new_stage && permille == last_permille_) return;
  if (!new_stage && permille < 1000 && now - last_draw_ < std::chrono::milliseconds(50)) return;
  if (new_stage && !stage_.empty()) std::fputc('\n', stderr);
  stage_ = p.stage;
  last_permille_ = permille;
  last_draw_ = now;
  constexpr int kWidth = 30;
  const int filled = permille * kWidth / 1000;
  std::fprintf(stderr, "\r%-14s [%.*s%*s] %5.1f%%", p.stage.c_str(), filled, "##############################",
               kWidth - filled, "", permille / 10.0);
  std::fflush(stderr);
}

void ProgressBar::finish() {
  if (!quiet_ && tty_ && !stage_.empty()) std::fputc('\n', stderr);
  stage_.clear();
  last_permille_ = -1;
}

}  // namespace retarget::cli
