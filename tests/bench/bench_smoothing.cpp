// Timings of RTV structure smoothing (paper 3.4) at the paper's 500 px, at 1024 and 2048 px, at
// full size and with max_side. Run on the 2-core machine for the CPU figures:
// `build/tests/bench/bench_smoothing`.
//
// Test pictures are the bundled chelsea_cat.png (500x333) and grass.png (500x500) mirror-tiled to
// the wanted size, so that every size has real photographic texture at its native scale (an
// upscaled photo would be smoother, hence faster, than a real one of that size). The shared
// Broadway tower photo (1000x678) is timed as it is when ../shared/data is present.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <cstddef>
#include <filesystem>
#include <string>
#include <thread>

#include "retarget/image.hpp"
#include "retarget/io.hpp"
#include "retarget/smoothing.hpp"

namespace {

using retarget::Image;

// Mirror-tiles an 8-bit image to width x height (reflecting at every tile border, so no seams).
Image mirror_tile(const Image& src, int width, int height) {
  Image out(width, height, src.channels(), src.type());
  const std::size_t px = static_cast<std::size_t>(src.channels()) * retarget::sample_size(src.type());
  auto fold = [](int v, int n) {
    const int period = 2 * n;
    v %= period;
    return v < n ? v : period - 1 - v;
  };
  for (int y = 0; y < height; ++y) {
    const std::byte* s = src.data() + fold(y, src.height()) * src.stride();
    std::byte* d = out.data() + y * out.stride();
    for (int x = 0; x < width; ++x) std::copy_n(s + fold(x, src.width()) * px, px, d + x * px);
  }
  return out;
}

Image sample(const char* name) {
  return retarget::load_photo(std::filesystem::path(RETARGET_SAMPLES_DIR) / name).pixels;
}

// Arguments: long side, max_side (0: full size).
void run(benchmark::State& state, const Image& base) {
  const int long_side = static_cast<int>(state.range(0));
  const double aspect = static_cast<double>(base.height()) / base.width();
  const Image photo =
      long_side == base.width()
          ? base
          : mirror_tile(base, long_side, std::max(1, static_cast<int>(long_side * aspect + 0.5)));
  retarget::SmoothingOptions options;
  options.max_side = static_cast<int>(state.range(1));
  for (auto _ : state) benchmark::DoNotOptimize(retarget::smooth_structure(photo, options));
  state.SetLabel(std::to_string(photo.width()) + "x" + std::to_string(photo.height()) + "x" +
                 std::to_string(photo.channels()) +
                 (options.max_side ? " max_side " + std::to_string(options.max_side) : "") +
                 ", CPU backend, " + std::to_string(std::thread::hardware_concurrency()) +
                 " hardware threads");
  state.counters["Mpx/s"] = benchmark::Counter(static_cast<double>(photo.width()) * photo.height() * 1e-6,
                                               benchmark::Counter::kIsIterationInvariantRate);
}

void BM_SmoothCat(benchmark::State& state) {
  run(state, sample("chelsea_cat.png"));
}
void BM_SmoothGrass(benchmark::State& state) {
  run(state, sample("grass.png"));
}

void BM_SmoothBroadwayTower(benchmark::State& state) {
  const std::filesystem::path path =
      std::filesystem::path(RETARGET_SHARED_DATA_DIR) / "broadway_tower" / "Broadway_tower_edit.jpg";
  if (!std::filesystem::exists(path)) {
    state.SkipWithError("../shared/data/broadway_tower is absent");
    return;
  }
  const Image photo = retarget::load_photo(path).pixels;
  for (auto _ : state) benchmark::DoNotOptimize(retarget::smooth_structure(photo));
  state.SetLabel(std::to_string(photo.width()) + "x" + std::to_string(photo.height()) + ", CPU backend");
}

// {long side, max_side}
BENCHMARK(BM_SmoothCat)
    ->Args({500, 0})
    ->Args({1024, 0})
    ->Args({2048, 0})
    ->Args({2048, 1024})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();
BENCHMARK(BM_SmoothGrass)->Args({500, 0})->Args({1024, 0})->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_SmoothBroadwayTower)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace

BENCHMARK_MAIN();
