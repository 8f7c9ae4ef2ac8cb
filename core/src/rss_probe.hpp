#pragma once
#include <cstdio>
#include <unistd.h>
inline void rss_probe(const char* what) {
  long pages = 0, rss = 0;
  FILE* f = std::fopen("/proc/self/statm", "r");
  if (f) { if (std::fscanf(f, "%ld %ld", &pages, &rss) != 2) rss = 0; std::fclose(f); }
  std::fprintf(stderr, "RSS %6ld MiB  %s\n", rss * sysconf(_SC_PAGESIZE) / (1 << 20), what);
}
