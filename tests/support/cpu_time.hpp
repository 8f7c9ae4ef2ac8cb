// Processor time of the whole process, all threads together: the work the code under test does,
// which a loaded machine does not inflate as it does wall-clock time. Promptness tests measure
// the work done after a stop request with it.
#pragma once

#include <time.h>

namespace retarget::test {

inline double process_cpu_ms() {
  timespec t{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
  return static_cast<double>(t.tv_sec) * 1e3 + static_cast<double>(t.tv_nsec) / 1e6;
}

}  // namespace retarget::test
