// Benchmark of the content-aware synthesis (paper 3.5) and the merge (3.6) on the CPU backend: a
// 500-px sample photo halved in width (500x333 -> 250x333 for coffee.jpg), the initial result and
// BackwardMap made by a homogeneous-scaling OpPlan, at 1 and 2 threads, once as a whole image and
// once with the detected T-region. Counters give each level's milliseconds and the finest level's
// iterations; the label names the photo and sizes. Wall time and process CPU time are both reported
// (on a shared machine the CPU time is the steadier figure).
#include <benchmark/benchmark.h>

#include <string>

#include "retarget/io.hpp"
#include "retarget/merge.hpp"
#include "retarget/op_plan.hpp"
#include "retarget/synthesis.hpp"
#include "retarget/texture.hpp"

namespace {

struct Case {
  retarget::SynthesisInput input;
  std::string label;
};

// The photo halved in width by scaling, with its T-mask (or none: whole image).
Case make_case(const char* file, bool with_mask) {
  const retarget::Photo photo = retarget::load_photo(std::string(RETARGET_SAMPLES_DIR) + "/" + file);
  const retarget::Image pixels = retarget::convert(photo.pixels, retarget::SampleType::f32);
  retarget::OpPlan plan;
  plan.source_width = pixels.width();
  plan.source_height = pixels.height();
  plan.target_width = pixels.width() / 2;
  plan.target_height = pixels.height();
  plan.method = "scale";
  plan.ops = {retarget::ScaleOp{plan.target_width, plan.target_height}};
  Case c;
  c.input.exemplar = pixels;
  c.input.initial = retarget::apply_plan(plan, pixels);
  c.input.backward_map = retarget::backward_map(plan);
  if (with_mask) {
    c.input.exemplar_mask = retarget::detect_texture(photo.pixels).tmask;
    c.input.initial_mask = retarget::apply_plan(plan, c.input.exemplar_mask, retarget::Resample::nearest);
  }
  c.label = std::string(file) + " " + std::to_string(plan.source_width) + "x" +
            std::to_string(plan.source_height) + " -> " + std::to_string(plan.target_width) + "x" +
            std::to_string(plan.target_height) + (with_mask ? " T-mask" : " whole");
  return c;
}

void BM_Synthesis(benchmark::State& state, const char* file, bool with_mask) {
  const Case c = make_case(file, with_mask);
  auto backend = retarget::make_cpu_backend(static_cast<int>(state.range(0)));
  retarget::SynthesisResult r;
  for (auto _ : state) {
    r = retarget::synthesize(c.input, {}, *backend);
    benchmark::DoNotOptimize(r.output.data());
  }
  for (const retarget::LevelReport& lv : r.levels) {
    std::string name = "L";  // built step by step: GCC 12 warns falsely (-Wrestrict) on "L" + string
    name += std::to_string(lv.level);
    name += "_ms";
    state.counters[name] = lv.ms;
  }
  if (!r.levels.empty()) state.counters["fine_iterations"] = r.levels.back().iterations;
  state.counters["T"] = r.t_fraction;
  state.SetLabel(c.label + ", " + std::to_string(state.range(0)) + " threads");
}

void BM_Merge(benchmark::State& state, const char* file) {
  const Case c = make_case(file, true);
  auto backend = retarget::make_cpu_backend(static_cast<int>(state.range(0)));
  const retarget::MergeInput in{c.input.exemplar, c.input.initial, c.input.initial_mask,
                                c.input.backward_map};
  retarget::MergeResult m;
  for (auto _ : state) {
    m = retarget::merge(in, {}, *backend);
    benchmark::DoNotOptimize(m.output.data());
  }
  if (!m.synthesis.levels.empty()) state.counters["band_sites"] = m.synthesis.levels[0].sites;
  state.SetLabel(c.label + ", " + std::to_string(state.range(0)) + " threads");
}

BENCHMARK_CAPTURE(BM_Synthesis, coffee_whole, "coffee.jpg", false)
    ->Arg(1)
    ->Arg(2)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime()
    ->MeasureProcessCPUTime()
    ->Iterations(1);
BENCHMARK_CAPTURE(BM_Synthesis, dandelions_tmask, "dandelions.jpg", true)
    ->Arg(1)
    ->Arg(2)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime()
    ->MeasureProcessCPUTime()
    ->Iterations(1);
BENCHMARK_CAPTURE(BM_Merge, dandelions, "dandelions.jpg")
    ->Arg(2)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime()
    ->MeasureProcessCPUTime()
    ->Iterations(1);

}  // namespace

BENCHMARK_MAIN();
