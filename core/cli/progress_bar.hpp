// Progress on stderr for the CLI: a redrawn bar on a terminal, nothing when stderr is redirected.
#pragma once

#include <chrono>
#include <string>

#include "retarget/progress.hpp"

namespace retarget::cli {

class ProgressBar {
 public:
  // quiet: print nothing. The bar is drawn only when stderr is a terminal.
  explicit ProgressBar(bool quiet);
  ~ProgressBar();
  ProgressBar(const ProgressBar&) = delete;
  ProgressBar& operator=(const ProgressBar&) = delete;

  void update(const Progress& p);
  // Ends the current bar line (before an error message or the final summary).
  void finish();

 private:
  bool quiet_;
  bool tty_;
  std::string stage_;
  int last_permille_ = -1;
  std::chrono::steady_clock::time_point last_draw_{};
};

}  // namespace retarget::cli
