// Benchmark of the CUDA synthesis backend on the GPU machine: whole syntheses through core's
// synthesize() (per-level times, M-step device time and effective TFLOP/s = 2·Σ|window|·patch
// dimension / time, preview overhead) and a single full-search M-step per kernel path.
//
//   bench_cuda_synthesis [--photo500 P.ppm] [--photo2048 Q.ppm] [--cpu] [--runs N]
//
// Without photos it uses synthetic ones (smooth colour field + texture + noise). --cpu adds the CPU
// reference for the 500-px cases (energy agreement and speed-up).
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <string>
#include <vector>

#include "retarget/synthesis.hpp"
#include "retarget_cuda/backend.hpp"
#include "support/synthesis_inputs.hpp"

namespace {

using retarget::Image;
using Clock = std::chrono::steady_clock;

struct Run {
  retarget::SynthesisResult result;
  double ms = 0;
  retarget_cuda::BackendStats stats;
  int previews = 0;
};

Run synthesize(const retarget::SynthesisInput& in, retarget::SynthesisBackend& b, bool previews) {
  Run run;
  std::vector<std::shared_ptr<const Image>> kept;  // as the editor keeps the latest per level
  retarget::PreviewSink sink;
  if (previews)
    sink = [&](const retarget::Preview& p) {
      if (static_cast<int>(kept.size()) <= p.level) kept.resize(p.level + 1);
      kept[p.level] = p.image;
      ++run.previews;
    };
  const auto t0 = Clock::now();
  run.result = retarget::synthesize(in, {}, b, {}, sink);
  run.ms = std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
  if (const retarget_cuda::BackendStats* s = retarget_cuda::backend_stats(b)) run.stats = *s;
  return run;
}

Run median_run(const retarget::SynthesisInput& in, retarget::SynthesisBackend& b, bool previews, int runs) {
  std::vector<Run> all;
  for (int i = 0; i < runs; ++i) all.push_back(synthesize(in, b, previews));
  std::sort(all.begin(), all.end(), [](const Run& a, const Run& c) { return a.ms < c.ms; });
  return all[all.size() / 2];
}

void print_levels(const char* label, const Run& r) {
  std::printf("%s: total %.1f ms\n", label, r.ms);
  std::printf("  %-5s %-11s %-11s %7s %4s %9s %10s %10s %9s %8s %-12s %6s %12s\n", "level", "output",
              "exemplar", "sites", "its", "level ms", "M gpu ms", "M wall ms", "vote ms", "TFLOP/s", "path",
              "tc %", "energy");
  for (std::size_t l = 0; l < r.result.levels.size(); ++l) {
    const retarget::LevelReport& lv = r.result.levels[l];
    const retarget_cuda::LevelStats* s = l < r.stats.levels.size() ? &r.stats.levels[l] : nullptr;
    const double gpu = s ? s->counters.search_gpu_ms : 0, flops = s ? s->counters.search_flops : 0;
    // The share of searched sites the tensor cores took (the rest, on the exact kernel: partial
    // patches and windows without a valid candidate).
    const double searched = s ? static_cast<double>(s->counters.sites_tensor + s->counters.sites_simt) : 0.0;
    std::printf("  %-5d %4dx%-6d %4dx%-6d %7d %4d %9.2f %10.2f %10.2f %9.2f %8.1f %-12s %6.1f %12.6g\n",
                lv.level, lv.width, lv.height, lv.exemplar_width, lv.exemplar_height, lv.sites, lv.iterations,
                lv.ms, gpu, s ? s->counters.search_wall_ms : 0, s ? s->counters.vote_wall_ms : 0,
                gpu > 0 ? flops / (gpu * 1e9) : 0.0, s ? s->path.c_str() : "cpu",
                searched > 0 ? 100.0 * s->counters.sites_tensor / searched : 0.0, lv.energy.back());
  }
}

double rel(double a, double b) {
  return std::abs(a - b) / std::max(std::abs(b), 1e-30);
}

void bench_case(const char* name, const retarget::SynthesisInput& in, bool with_cpu, int runs,
                bool exact_too) {
  std::printf("\n=== %s: exemplar %dx%d -> %dx%d%s ===\n", name, in.exemplar.width(), in.exemplar.height(),
              in.initial.width(), in.initial.height(),
              in.exemplar_mask.empty() ? " (whole image)" : " (T-region)");
  using retarget_cuda::SearchPath;
  for (SearchPath path : {SearchPath::automatic, SearchPath::tensor_tf32, SearchPath::exact_simt}) {
    if (path != SearchPath::automatic && !exact_too) continue;
    // The exact path is the slow reference: one run each way.
    const int n = path == retarget_cuda::SearchPath::exact_simt ? 1 : runs;
    retarget_cuda::BackendOptions o;
    o.path = path;
    std::string why;
    auto gpu = retarget_cuda::make_cuda_backend(&why, o);
    if (!gpu) {
      std::printf("no CUDA device: %s\n", why.c_str());
      return;
    }
    // Warm-up: the pools grow on first use, which would be charged to whichever run came first
    // (at 2048 px that made previews look 10% expensive). The slow exact path skips it.
    if (path != SearchPath::exact_simt) synthesize(in, *gpu, true);
    const Run with = median_run(in, *gpu, true, n);
    const Run without = median_run(in, *gpu, false, n);
    const char* kind = path == SearchPath::automatic     ? "automatic"
                       : path == SearchPath::tensor_tf32 ? "tensor_tf32"
                                                         : "exact_simt";
    const std::string label =
        std::string("cuda ") + kind + " on " + with.stats.device + " (median of " + std::to_string(n) + ")";
    print_levels(label.c_str(), with);
    std::printf("  previews: %d, with %.1f ms, without %.1f ms: overhead %.1f%%\n", with.previews, with.ms,
                without.ms, 100.0 * (with.ms - without.ms) / with.ms);
    if (path != retarget_cuda::SearchPath::automatic || !with_cpu) continue;
    auto cpu = retarget::make_cpu_backend();
    const Run c = synthesize(in, *cpu, true);
    print_levels("cpu reference", c);
    for (std::size_t l = 0; l < c.result.levels.size() && l < with.result.levels.size(); ++l)
      std::printf("  level %zu energy cuda/cpu rel diff %.2e\n", l,
                  rel(with.result.levels[l].energy.back(), c.result.levels[l].energy.back()));
    std::printf("  speed-up over cpu: %.1fx\n", c.ms / with.ms);
  }
}

// One M-step over every site of the finest level with full windows, per kernel path.
void bench_mstep(const char* name, const Image& photo, int target_width, int runs, bool exact_too) {
  const int W = photo.width(), H = photo.height(), w = target_width, h = H, P = 7, r = P / 2;
  const Image out = cuda_inputs::area_resize(photo, w, h);
  std::vector<std::uint8_t> cand(static_cast<std::size_t>(W) * H, 1);
  std::vector<retarget::PatchSite> sites;
  std::vector<retarget::SearchWindow> windows;
  const float norm = 1.0f / static_cast<float>(std::max(W, H));
  for (int y = r; y + r < h; y += 2)
    for (int x = r; x + r < w; x += 2) {
      retarget::PatchSite s;
      s.x = x, s.y = y, s.x0 = -r, s.x1 = r, s.y0 = -r, s.y1 = r;
      s.cx = static_cast<float>(((x + 0.5) * W / w - 0.5) * norm), s.cy = static_cast<float>(y * norm);
      sites.push_back(s);
      windows.push_back({r, r, W - 1 - r, H - 1 - r});
    }
  std::vector<std::int32_t> prev(sites.size(), -1), counts(cand.size(), 0);
  retarget::ExemplarLevel lv;
  lv.colour = photo.view();
  lv.candidates = {cand.data(), W, H, 1, retarget::SampleType::u8, static_cast<std::size_t>(W)};
  lv.step_x = lv.step_y = norm;
  lv.patch_size = P;
  retarget::SearchRequest rq;
  rq.output = out.view();
  rq.sites = sites;
  rq.windows = windows;
  rq.previous = prev;
  rq.counts = counts;
  rq.omega = 0.1f;
  std::vector<retarget::Match> m(sites.size());
  std::printf("\n=== M-step %s: %zu sites x %d candidates x %d dims ===\n", name, sites.size(),
              (W - 2 * r) * (H - 2 * r), 3 * P * P);
  for (retarget_cuda::SearchPath path :
       {retarget_cuda::SearchPath::tensor_f16, retarget_cuda::SearchPath::tensor_tf32,
        retarget_cuda::SearchPath::exact_simt}) {
    if (path == retarget_cuda::SearchPath::exact_simt && !exact_too) continue;
    retarget_cuda::BackendOptions o;
    o.path = path;
    auto gpu = retarget_cuda::make_cuda_backend(nullptr, o);
    if (!gpu) return;
    gpu->begin_level(lv, {});
    if (runs > 1) gpu->nearest_neighbours(rq, m, {});  // warm-up
    std::vector<double> gpu_ms, wall_ms;
    double flops = 0;
    std::string p;
    for (int i = 0; i < (path == retarget_cuda::SearchPath::exact_simt ? 1 : runs); ++i) {
      gpu->begin_level(lv, {});
      const auto t0 = Clock::now();
      gpu->nearest_neighbours(rq, m, {});
      wall_ms.push_back(std::chrono::duration<double, std::milli>(Clock::now() - t0).count());
      const retarget_cuda::LevelStats& s = retarget_cuda::backend_stats(*gpu)->levels.back();
      gpu_ms.push_back(s.counters.search_gpu_ms);
      flops = s.counters.search_flops;
      p = s.path;
    }
    std::sort(gpu_ms.begin(), gpu_ms.end());
    std::sort(wall_ms.begin(), wall_ms.end());
    const double g = gpu_ms[gpu_ms.size() / 2];
    double energy = 0;
    for (const auto& x : m) energy += x.cost;
    std::printf("  %-12s on %s: device %.2f ms, wall %.2f ms, %.1f effective TFLOP/s, energy %.8g\n",
                p.c_str(), retarget_cuda::backend_stats(*gpu)->device.c_str(), g, wall_ms[wall_ms.size() / 2],
                flops / (g * 1e9), energy);
  }
}

}  // namespace

int main(int argc, char** argv) {
  std::setvbuf(stdout, nullptr, _IOLBF, 0);  // whatever finished is in the log, even after a timeout
  std::string p500, p2048;
  bool with_cpu = false;
  int runs = 5;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--photo500" && i + 1 < argc)
      p500 = argv[++i];
    else if (a == "--photo2048" && i + 1 < argc)
      p2048 = argv[++i];
    else if (a == "--cpu")
      with_cpu = true;
    else if (a == "--runs" && i + 1 < argc)
      runs = std::max(1, std::atoi(argv[++i]));
    else {
      std::fprintf(stderr, "usage: %s [--photo500 P.ppm] [--photo2048 Q.ppm] [--cpu] [--runs N]\n", argv[0]);
      return 2;
    }
  }
  Image photo = p500.empty() ? Image() : cuda_inputs::load_ppm(p500);
  if (photo.empty()) photo = cuda_inputs::photo_like(500, 333, 1);
  Image big = p2048.empty() ? Image() : cuda_inputs::load_ppm(p2048);
  if (big.empty()) big = cuda_inputs::photo_like(2048, 1365, 2);
  std::printf("inputs: %s %dx%d, %s %dx%d\n", p500.empty() ? "synthetic" : p500.c_str(), photo.width(),
              photo.height(), p2048.empty() ? "synthetic" : p2048.c_str(), big.width(), big.height());
  try {
    bench_mstep("500x333 -> 250x333", photo, photo.width() / 2, runs, true);
    bench_case("whole image", cuda_inputs::scaled_input(photo, photo.width() / 2), with_cpu, runs, true);
    bench_case("T-region ~50%",
               cuda_inputs::scaled_input(photo, photo.width() / 2,
                                         cuda_inputs::lower_region(photo.width(), photo.height(), 0.5)),
               with_cpu, runs, false);
    bench_mstep("2048 -> 50% width", big, big.width() / 2, 1, false);
    bench_case("2048 px to 50% width", cuda_inputs::scaled_input(big, big.width() / 2), false, 1, false);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "bench failed: %s\n", e.what());
    return 1;
  }
  return 0;
}
