// Whole syntheses through core's synthesize() with the CPU reference and the CUDA backend: energies
// per level within 1%, outputs visually the same (mean absolute difference reported), and the
// out-of-memory fallback that hands the rest of the work to the CPU.
#include "cuda_test_support.hpp"
#include "retarget/error.hpp"

namespace {

using namespace cuda_test;
using retarget_cuda::SearchPath;

double mean_abs_diff(const Image& a, const Image& b) {
  double s = 0;
  for (int y = 0; y < a.height(); ++y)
    for (int i = 0; i < 3 * a.width(); ++i) s += std::abs(a.row<float>(y)[i] - b.row<float>(y)[i]);
  return s / (3.0 * a.width() * a.height());
}

void expect_same_synthesis(const retarget::SynthesisResult& ref, const retarget::SynthesisResult& got,
                           const std::string& what, double energy_tol) {
  ASSERT_EQ(ref.levels.size(), got.levels.size()) << what;
  for (std::size_t l = 0; l < ref.levels.size(); ++l) {
    const double e_ref = ref.levels[l].energy.back(), e_got = got.levels[l].energy.back();
    const double rel = std::abs(e_got - e_ref) / std::max(e_ref, 1e-30);
    std::printf(
        "[ %-28s ] level %zu: energy cpu %.6g cuda %.6g (rel %.2e), iterations %d / %d, %.1f / %.1f ms\n",
        what.c_str(), l, e_ref, e_got, rel, ref.levels[l].iterations, got.levels[l].iterations,
        ref.levels[l].ms, got.levels[l].ms);
    EXPECT_LE(rel, energy_tol) << what << " level " << l;
  }
  const double mad = mean_abs_diff(ref.output, got.output);
  std::printf("[ %-28s ] output mean |cpu - cuda| = %.2e\n", what.c_str(), mad);
  EXPECT_LT(mad, 0.02) << what;
}

void compare_syntheses(const retarget::SynthesisInput& in, const std::string& what) {
  CUDA_BACKEND_OR_SKIP(probe, {});
  auto cpu = retarget::make_cpu_backend();
  const retarget::SynthesisResult ref = retarget::synthesize(in, {}, *cpu);
  for (SearchPath path : {SearchPath::exact_simt, SearchPath::automatic}) {
    CUDA_BACKEND_OR_SKIP(gpu, path_options(path));
    const retarget::SynthesisResult got = retarget::synthesize(in, {}, *gpu);
    // The exact path repeats the CPU's arithmetic, so the whole run should agree to rounding.
    expect_same_synthesis(ref, got, what + " " + path_of(*gpu), path == SearchPath::exact_simt ? 1e-3 : 1e-2);
  }
}

TEST(CudaSynthesis, WholeImagePhotoLike) {
  compare_syntheses(cuda_inputs::scaled_input(cuda_inputs::photo_like(150, 100, 5), 99), "whole 150x100->99");
}

TEST(CudaSynthesis, WholeImageOddSizes) {
  compare_syntheses(cuda_inputs::scaled_input(cuda_inputs::photo_like(131, 87, 6), 77), "whole 131x87->77");
}

TEST(CudaSynthesis, TRegionHalf) {
  const Image photo = cuda_inputs::photo_like(160, 107, 7);
  compare_syntheses(cuda_inputs::scaled_input(photo, 101, cuda_inputs::lower_region(160, 107, 0.5)),
                    "T 50% 160x107");
}

TEST(CudaSynthesis, RealPhoto) {
  const Image photo = real_photo(180, 120);
  if (photo.empty()) GTEST_SKIP() << "no real photo (set RETARGET_CUDA_TEST_PPM in the standalone build)";
  compare_syntheses(cuda_inputs::scaled_input(photo, 111), "real photo 180x120->111");
  compare_syntheses(cuda_inputs::scaled_input(photo, 111, cuda_inputs::lower_region(180, 120, 0.55)),
                    "real photo T 55%");
}

// `auto` keeps a level on the device only where the tensor cores rank it: 9x9 patches exceed the
// tiles on every device, so there the automatic choice runs the CPU reference (saying so once)
// and gives its result, while an explicit `cuda` runs the exact kernel; 7x7 patches stay on the
// device wherever it has a tensor-core path for them (Hopper; not Ampere or Ada, CudaPathChoice.*).
TEST(CudaSynthesis, AutomaticLeavesExactOnlyLevelsToTheCpu) {
  CUDA_BACKEND_OR_SKIP(probe, {});
  const retarget::SynthesisInput in = cuda_inputs::scaled_input(cuda_inputs::photo_like(120, 80, 9), 77);
  retarget::SynthesisOptions p9;
  p9.patch_size = 9;
  auto cpu = retarget::make_cpu_backend();
  const retarget::SynthesisResult ref = retarget::synthesize(in, p9, *cpu);

  std::vector<std::string> messages;
  retarget_cuda::BackendOptions o;
  o.on_message = [&](const std::string& m) { messages.push_back(m); };
  std::string note;
  auto chosen = retarget_cuda::backend_factory(o)(retarget::BackendChoice::automatic, note);
  const retarget::SynthesisResult got = retarget::synthesize(in, p9, *chosen);
  ASSERT_EQ(messages.size(), 1u);
  std::printf("[ auto, 9x9 ] %s\n", messages[0].c_str());
  EXPECT_NE(messages[0].find("no tensor-core search for 9x9 patches"), std::string::npos) << messages[0];
  EXPECT_STREQ(chosen->name(), "cpu");
  const retarget_cuda::BackendStats* stats = retarget_cuda::backend_stats(*chosen);
  ASSERT_NE(stats, nullptr);
  ASSERT_EQ(stats->levels.size(), ref.levels.size());
  for (const retarget_cuda::LevelStats& l : stats->levels) EXPECT_EQ(l.path, "cpu");
  EXPECT_EQ(mean_abs_diff(ref.output, got.output), 0.0);  // the CPU reference did all of it

  auto forced = retarget_cuda::backend_factory(o)(retarget::BackendChoice::cuda, note);
  retarget::synthesize(in, p9, *forced);
  EXPECT_STREQ(forced->name(), "cuda");
  for (const retarget_cuda::LevelStats& l : retarget_cuda::backend_stats(*forced)->levels)
    EXPECT_EQ(l.path, "exact_simt");
  EXPECT_EQ(messages.size(), 1u);

  std::unique_ptr<retarget_cuda::Context> ctx;
  ASSERT_TRUE(retarget_cuda::Context::create({}, ctx).ok());
  std::string why;
  const bool tensor7 = ctx->tensor_path(7, &why);
  auto seven = retarget_cuda::backend_factory(o)(retarget::BackendChoice::automatic, note);
  retarget::synthesize(in, {}, *seven);
  std::printf("[ auto, 7x7 ] %s on %s%s\n", seven->name(),
              retarget_cuda::backend_stats(*seven)->device.c_str(),
              tensor7 ? "" : (" (" + why + ")").c_str());
  EXPECT_STREQ(seven->name(), tensor7 ? "cuda" : "cpu");
  EXPECT_EQ(messages.size(), tensor7 ? 1u : 2u);
}

// Out of device memory: the CPU takes over, with a message, and the job completes.
TEST(CudaSynthesis, OutOfMemoryFallsBackToCpu) {
  const retarget::SynthesisInput in = cuda_inputs::scaled_input(cuda_inputs::photo_like(160, 107, 8), 99);
  auto cpu = retarget::make_cpu_backend();
  const retarget::SynthesisResult ref = retarget::synthesize(in, {}, *cpu);
  // 1 KB fails at once; 300 KB holds the coarse levels but not the finest.
  for (std::size_t limit : {std::size_t{1024}, std::size_t{300} * 1024}) {
    std::vector<std::string> messages;
    retarget_cuda::BackendOptions o;
    o.memory_limit = limit;
    o.on_message = [&](const std::string& m) { messages.push_back(m); };
    CUDA_BACKEND_OR_SKIP(gpu, o);
    const retarget::SynthesisResult got = retarget::synthesize(in, {}, *gpu);
    ASSERT_FALSE(messages.empty()) << "no fallback at a limit of " << limit;
    std::printf("[ oom limit %zu ] %s\n", limit, messages.front().c_str());
    EXPECT_STREQ(gpu->name(), "cuda+cpu");
    const retarget_cuda::BackendStats* stats = retarget_cuda::backend_stats(*gpu);
    ASSERT_NE(stats, nullptr);
    EXPECT_FALSE(stats->fallback.empty());
    expect_same_synthesis(ref, got, "oom fallback " + std::to_string(limit), 1e-2);
  }
}

}  // namespace
