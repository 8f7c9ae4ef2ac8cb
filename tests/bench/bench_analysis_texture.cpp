// Benchmark of T-region detection (detect_texture) and SLIC at several photo sizes, with the time of
// each sub-stage as counters. The photo is RETARGET_BENCH_PHOTO when set (use a large original, e.g.
// from ../shared/data/get-originals.sh), else the bundled dandelions sample, resized to each long
// side (box averaging down, bilinear up). Example (two commands in one line of shell):
//   RETARGET_BENCH_PHOTO=~/.cache/retarget-photos/meadow_mountains_lomiri.jpg
//   build/tests/bench/bench_analysis_texture
#include <benchmark/benchmark.h>

#include <algorithm>
#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <string>

#include "retarget/io.hpp"
#include "retarget/slic.hpp"
#include "retarget/texture.hpp"

namespace {

// Resamples an 8-bit photo to the given long side: box average of the covered source pixels when
// shrinking, bilinear when enlarging. (Benchmarks link only the public engine, not OpenCV.)
retarget::Image resample(const retarget::Image& src8, int long_side) {
  const double s = static_cast<double>(long_side) / std::max(src8.width(), src8.height());
  const int w = std::max(1, static_cast<int>(src8.width() * s + 0.5));
  const int h = std::max(1, static_cast<int>(src8.height() * s + 0.5));
  const int c = src8.channels();
  retarget::Image out(w, h, c, retarget::SampleType::u8);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x)
      for (int k = 0; k < c; ++k) {
        double v = 0;
        if (s < 1) {
          const int x0 = static_cast<int>(x / s), x1 = std::max(x0 + 1, static_cast<int>((x + 1) / s));
          const int y0 = static_cast<int>(y / s), y1 = std::max(y0 + 1, static_cast<int>((y + 1) / s));
          for (int yy = y0; yy < std::min(y1, src8.height()); ++yy)
            for (int xx = x0; xx < std::min(x1, src8.width()); ++xx)
              v += src8.row<std::uint8_t>(yy)[xx * c + k];
          v /= std::max(1, (std::min(y1, src8.height()) - y0) * (std::min(x1, src8.width()) - x0));
        } else {
          const double u = std::clamp((x + 0.5) / s - 0.5, 0.0, src8.width() - 1.0);
          const double t = std::clamp((y + 0.5) / s - 0.5, 0.0, src8.height() - 1.0);
          const int u0 = static_cast<int>(u), t0 = static_cast<int>(t);
          const int u1 = std::min(u0 + 1, src8.width() - 1), t1 = std::min(t0 + 1, src8.height() - 1);
          auto at = [&](int xx, int yy) {
            return static_cast<double>(src8.row<std::uint8_t>(yy)[xx * c + k]);
          };
          v = (1 - (t - t0)) * ((1 - (u - u0)) * at(u0, t0) + (u - u0) * at(u1, t0)) +
              (t - t0) * ((1 - (u - u0)) * at(u0, t1) + (u - u0) * at(u1, t1));
        }
        out.row<std::uint8_t>(y)[x * c + k] = static_cast<std::uint8_t>(std::clamp(v + 0.5, 0.0, 255.0));
      }
  return out;
}

retarget::Image photo_at(int long_side) {
  const char* env = std::getenv("RETARGET_BENCH_PHOTO");
  const std::filesystem::path path =
      env ? std::filesystem::path(env) : std::filesystem::path(RETARGET_SAMPLES_DIR) / "dandelions.jpg";
  return resample(retarget::convert(retarget::load_photo(path).pixels, retarget::SampleType::u8), long_side);
}

void BM_detect_texture(benchmark::State& state) {
  const retarget::Image photo = photo_at(static_cast<int>(state.range(0)));
  retarget::TextureTimings sum;
  for (auto _ : state) {
    const retarget::TextureMaps t = retarget::detect_texture(photo);
    benchmark::DoNotOptimize(t.tmask.data());
    sum.prepare += t.ms.prepare;
    sum.reliability += t.ms.reliability;
    sum.threshold += t.ms.threshold;
    sum.slic += t.ms.slic;
    sum.vote += t.ms.vote;
    sum.graphcut += t.ms.graphcut;
    sum.upsample += t.ms.upsample;
  }
  const double n = static_cast<double>(state.iterations());
  state.counters["prepare_ms"] = sum.prepare / n;
  state.counters["reliability_ms"] = sum.reliability / n;
  state.counters["threshold_ms"] = sum.threshold / n;
  state.counters["slic_ms"] = sum.slic / n;
  state.counters["vote_ms"] = sum.vote / n;
  state.counters["graphcut_ms"] = sum.graphcut / n;
  state.counters["upsample_ms"] = sum.upsample / n;
  state.SetLabel(std::to_string(photo.width()) + "x" + std::to_string(photo.height()) + " CPU");
}
BENCHMARK(BM_detect_texture)
    ->Arg(500)
    ->Arg(1024)
    ->Arg(2048)
    ->Arg(6000)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

void BM_slic(benchmark::State& state) {
  const retarget::Image photo = photo_at(500);
  for (auto _ : state) {
    const retarget::Superpixels sp = retarget::slic(photo, {.superpixels = static_cast<int>(state.range(0))});
    benchmark::DoNotOptimize(sp.count);
  }
  state.SetLabel(std::to_string(photo.width()) + "x" + std::to_string(photo.height()) +
                 " M=" + std::to_string(state.range(0)));
}
BENCHMARK(BM_slic)->Arg(100)->Arg(500)->Arg(1000)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace

BENCHMARK_MAIN();
