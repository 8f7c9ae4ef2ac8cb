// The editor's live size slider: one Pipeline::sketch per frame of a drag, on the editor's proxy of
// a large photo (1280 px on its longer side), with the analysis cached as it is during a drag.
// The argument is the sketch's longer side; each iteration moves the target width one step along
// a drag from 95% to 40% and back, so no two consecutive sketches share a target.
//
// Photo: an original from RETARGET_PHOTOS or ~/.cache/retarget-photos (extract them with
// ../shared/data/get-originals.sh), else the bundled dandelions.jpg upscaled. The label says which.
#include <benchmark/benchmark.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "retarget/io.hpp"
#include "retarget/op_plan.hpp"
#include "retarget/pipeline.hpp"

namespace {

namespace fs = std::filesystem;

constexpr int kProxySide = 1280;  // the editor's kProxyMaxSide

retarget::Photo proxy_of(retarget::Photo photo) {
  const double f = static_cast<double>(kProxySide) / std::max(photo.pixels.width(), photo.pixels.height());
  retarget::OpPlan plan;
  plan.source_width = photo.pixels.width();
  plan.source_height = photo.pixels.height();
  plan.target_width = static_cast<int>(std::lround(plan.source_width * f));
  plan.target_height = static_cast<int>(std::lround(plan.source_height * f));
  plan.ops.push_back(retarget::ScaleOp{plan.target_width, plan.target_height});
  photo.pixels = retarget::apply_plan(plan, photo.pixels);
  return photo;
}

struct Proxy {
  std::unique_ptr<retarget::Pipeline> pipeline;
  std::string label;
};

Proxy& proxy() {
  static Proxy p = [] {
    std::vector<fs::path> dirs;
    if (const char* env = std::getenv("RETARGET_PHOTOS")) dirs.emplace_back(env);
    if (const char* home = std::getenv("HOME")) dirs.push_back(fs::path(home) / ".cache/retarget-photos");
    for (const fs::path& dir : dirs)
      for (const char* name : {"sunset_hill_lomiri.jpg", "dragonfly_foliage_lomiri.jpg"}) {
        try {
          Proxy out{std::make_unique<retarget::Pipeline>(proxy_of(retarget::load_photo(dir / name))),
                    std::string(name) + " (original)"};
          return out;
        } catch (const std::exception&) {
        }
      }
    return Proxy{std::make_unique<retarget::Pipeline>(
                     proxy_of(retarget::load_photo(fs::path(RETARGET_SAMPLES_DIR) / "dandelions.jpg"))),
                 "dandelions.jpg (500 px, upscaled)"};
  }();
  return p;
}

void BM_SketchPerDragFrame(benchmark::State& state) {
  Proxy& p = proxy();
  retarget::Pipeline& pipeline = *p.pipeline;
  const int w = pipeline.photo().pixels.width(), h = pipeline.photo().pixels.height();
  const int max_side = static_cast<int>(state.range(0));
  pipeline.set_method(retarget::ResizeMethod::synthesis);
  pipeline.set_target(w * 95 / 100, h);
  (void)pipeline.sketch(max_side, {});  // the analysis, once, as at the start of a drag
  int step = 0;
  int sketch_w = 0, sketch_h = 0;
  for (auto _ : state) {
    const int phase = step++ % 22;  // 95% -> 40% -> 95% in steps of 5%
    const int percent = phase <= 11 ? 95 - 5 * phase : 40 + 5 * (phase - 11);
    pipeline.set_target(w * percent / 100, h);
    const retarget::Image sketch = pipeline.sketch(max_side, {});
    sketch_w = sketch.width();
    sketch_h = sketch.height();
    benchmark::DoNotOptimize(sketch.data());
  }
  state.SetLabel(p.label + " proxy " + std::to_string(w) + "x" + std::to_string(h) + ", last sketch " +
                 std::to_string(sketch_w) + "x" + std::to_string(sketch_h));
}

}  // namespace

BENCHMARK(BM_SketchPerDragFrame)->Arg(320)->Arg(480)->Arg(640)->Arg(1280)->Unit(benchmark::kMillisecond);

BENCHMARK_MAIN();
