// CPU-vs-CUDA parity of the two synthesis primitives: the M-step's exact nearest neighbours (on
// seeded random and photo-like inputs, several sizes, odd widths and strides, candidate masks,
// windows, previous matches and reuse counts) and the E-step's average; plus a prompt stop.
#include <atomic>
#include <chrono>
#include <thread>

#include "cuda_test_support.hpp"
#include "retarget/error.hpp"

namespace {

using namespace cuda_test;
using retarget_cuda::SearchPath;

struct Size {
  int ew, eh, w, h, patch;
};

// The exact path must reproduce the CPU reference's costs (relative 1e-6 per site); the
// tensor-core path must find a cost within relative 1e-5 of the exact minimum for 99.9% of the
// sites. Both: summed costs within relative 1e-4.
void expect_parity(const Agreement& a, SearchPath path, const std::string& what) {
  SCOPED_TRACE(what + ": " + describe(a));
  EXPECT_LE(a.sum_rel(), 1e-4);
  if (path == SearchPath::exact_simt) {
    EXPECT_LE(a.max_rel, 1e-6);
  } else {
    EXPECT_GE(a.fraction_1e5(), 0.999);
  }
  std::printf("[ %-36s ] %s\n", what.c_str(), describe(a).c_str());
}

void run_sizes(const std::vector<Size>& sizes, const CaseOptions& opt, const char* label,
               std::uint32_t seed) {
  CUDA_BACKEND_OR_SKIP(probe, {});
  auto cpu = retarget::make_cpu_backend();
  for (SearchPath path : {SearchPath::exact_simt, SearchPath::tensor_tf32, SearchPath::automatic}) {
    CUDA_BACKEND_OR_SKIP(gpu, path_options(path));
    for (const Size& s : sizes) {
      const NnCase c = make_case(s.ew, s.eh, s.w, s.h, s.patch, seed++, opt);
      const std::vector<Match> ref = search(*cpu, c);
      const std::vector<Match> got = search(*gpu, c);
      expect_parity(agree(ref, got), path,
                    std::string(label) + " " + std::to_string(s.ew) + "x" + std::to_string(s.eh) + " p" +
                        std::to_string(s.patch) + " " + path_of(*gpu));
    }
  }
}

const std::vector<Size> kSizes = {{37, 29, 23, 29, 5},
                                  {64, 48, 41, 48, 7},
                                  {101, 77, 61, 77, 7},
                                  {83, 61, 50, 61, 3},
                                  {120, 90, 71, 90, 9}};

TEST(CudaSearch, RandomInputsFullWindows) {
  CaseOptions o;
  o.photo = false;
  run_sizes(kSizes, o, "random full", 11);
}

TEST(CudaSearch, RandomInputsWindowsMasksCounts) {
  CaseOptions o;
  o.photo = false;
  o.valid = 0.5;
  o.windows = true;
  o.prev = 0.8;
  o.counts = true;
  run_sizes(kSizes, o, "random window+mask+counts", 23);
}

TEST(CudaSearch, PhotoLikeInputs) {
  CaseOptions o;
  o.windows = true;
  o.prev = 0.9;
  o.counts = true;
  run_sizes({{160, 107, 99, 107, 7}, {127, 95, 64, 95, 5}}, o, "photo-like window+counts", 37);
  CaseOptions m = o;
  m.valid = 0.45;
  m.windows = false;
  run_sizes({{160, 107, 99, 107, 7}}, m, "photo-like mask", 41);
}

TEST(CudaSearch, RealPhoto) {
  const Image photo = real_photo(200, 133);
  if (photo.empty()) GTEST_SKIP() << "no real photo (set RETARGET_CUDA_TEST_PPM in the standalone build)";
  CaseOptions o;
  o.photo_source = &photo;
  o.counts = true;
  o.prev = 0.5;
  run_sizes({{200, 133, 121, 133, 7}}, o, "real photo full", 51);
  o.windows = true;
  o.valid = 0.6;
  run_sizes({{200, 133, 121, 133, 7}}, o, "real photo window+mask", 53);
}

TEST(CudaSearch, OddStrides) {
  CaseOptions o;
  o.pad = 3;
  o.windows = true;
  o.prev = 0.5;
  o.counts = true;
  run_sizes({{75, 53, 47, 53, 7}}, o, "padded rows", 61);
}

// Windows without a single valid candidate (and no previous match): every candidate counts, as in
// the CPU reference's second pass.
TEST(CudaSearch, WindowsWithoutValidCandidates) {
  CaseOptions o;
  o.windows = true;
  NnCase c = make_case(90, 60, 60, 60, 7, 71, o);
  for (int y = 0; y < c.eh; ++y)
    for (int x = 0; x < c.ew; ++x) c.cand[static_cast<std::size_t>(y) * c.ew + x] = x < c.ew / 4;
  CUDA_BACKEND_OR_SKIP(gpu, {});
  auto cpu = retarget::make_cpu_backend();
  const std::vector<Match> ref = search(*cpu, c);
  const std::vector<Match> got = search(*gpu, c);
  expect_parity(agree(ref, got), SearchPath::exact_simt, "no valid candidate in some windows");
}

// The tensor-core ranking against the exact kernel on a photo-sized level (too slow for the CPU
// reference to be worth it here): the chosen match's energy equals the true minimum within 1e-5
// for at least 99.9% of the sites.
TEST(CudaSearch, TensorPathIsExactOnPhotoSizedLevel) {
  CUDA_BACKEND_OR_SKIP(exact, path_options(SearchPath::exact_simt));
  const Image photo = real_photo(400, 267);
  CaseOptions o;
  o.photo_source = photo.empty() ? nullptr : &photo;
  o.counts = true;
  o.prev = 1.0;
  for (SearchPath path : {SearchPath::tensor_tf32, SearchPath::tensor_f16}) {
    CUDA_BACKEND_OR_SKIP(tc, path_options(path));
    for (bool windows : {false, true}) {
      o.windows = windows;
      const NnCase c = make_case(400, 267, 200, 267, 7, 81, o);
      const std::vector<Match> ref = search(*exact, c);
      const std::vector<Match> got = search(*tc, c);
      const Agreement a = agree(ref, got);
      const std::string name = path_of(*tc);
      if (name == "exact_simt") GTEST_SKIP() << "the tensor-core path does not run here";
      std::printf("[ %s vs exact %s ] %s\n", name.c_str(), windows ? "windows" : "full   ",
                  describe(a).c_str());
      EXPECT_GE(a.fraction_1e5(), 0.999);
      EXPECT_LE(a.sum_rel(), 1e-4);
    }
  }
}

TEST(CudaVote, MatchesCpu) {
  CUDA_BACKEND_OR_SKIP(gpu, {});
  auto cpu = retarget::make_cpu_backend();
  for (int pad : {0, 5}) {
    CaseOptions o;
    o.pad = pad;
    o.counts = true;
    const NnCase c = make_case(96, 64, 61, 64, 7, 91 + pad, o);
    const std::vector<Match> m = search(*cpu, c);
    gpu->begin_level(c.level(), {});
    // The grid of the sites (spacing 2) and a mask that leaves a border untouched.
    const int gw = (c.w - 1) / 2 + 1, gh = (c.h - 1) / 2 + 1;
    std::vector<std::int32_t> grid(static_cast<std::size_t>(gw) * gh, -1);
    for (std::size_t i = 0; i < c.sites.size(); ++i)
      grid[(c.sites[i].y / 2) * gw + c.sites[i].x / 2] = static_cast<std::int32_t>(i);
    std::vector<std::uint8_t> mask(static_cast<std::size_t>(c.w) * c.h, 0);
    for (int y = 3; y < c.h - 3; ++y)
      for (int x = 2; x < c.w - 5; ++x) mask[static_cast<std::size_t>(y) * c.w + x] = 1;
    std::vector<float> weights(c.sites.size());
    for (std::size_t i = 0; i < weights.size(); ++i) weights[i] = 1.0f + static_cast<float>(i % 5);
    Image a_store, b_store;
    Image src = Image(c.output.width, c.output.height, 3, SampleType::f32);
    for (int y = 0; y < src.height(); ++y)
      std::copy_n(
          reinterpret_cast<const float*>(static_cast<const std::byte*>(c.output.data) + y * c.output.stride),
          3 * src.width(), src.row<float>(y));
    ImageView a = padded_copy(src, pad, a_store), b = padded_copy(src, pad, b_store);
    auto request = [&](ImageView out) {
      retarget::VoteRequest v;
      v.output = out;
      v.mask = {mask.data(), c.w, c.h, 1, SampleType::u8, static_cast<std::size_t>(c.w)};
      v.sites = c.sites;
      v.matches = m;
      v.weights = weights;
      v.site_grid = grid;
      v.grid_width = gw;
      v.grid_height = gh;
      v.spacing = 2;
      return v;
    };
    cpu->vote(request(a), {});
    gpu->vote(request(b), {});
    double max_diff = 0;
    for (int y = 0; y < c.h; ++y)
      for (int i = 0; i < 3 * c.w; ++i)
        max_diff = std::max<double>(max_diff, std::abs(a_store.row<float>(y)[i] - b_store.row<float>(y)[i]));
    std::printf("[ vote pad %d ] max |cpu - cuda| = %g\n", pad, max_diff);
    EXPECT_LE(max_diff, 1e-6);
  }
}

// A stop request ends a long search within 100 ms (the kernels poll a flag).
TEST(CudaSearch, StopsPromptly) {
  CUDA_BACKEND_OR_SKIP(gpu, path_options(SearchPath::exact_simt));
  CaseOptions o;
  const NnCase c = make_case(600, 400, 300, 400, 7, 101, o);
  gpu->begin_level(c.level(), {});
  std::vector<Match> m(c.sites.size());
  std::stop_source source;
  retarget::JobControl job;
  job.stop = source.get_token();
  std::atomic<long long> requested_ns{0};
  std::thread stopper([&] {
    std::this_thread::sleep_for(std::chrono::milliseconds(30));
    requested_ns = std::chrono::steady_clock::now().time_since_epoch().count();
    source.request_stop();
  });
  bool cancelled = false;
  try {
    gpu->nearest_neighbours(c.request(), m, job);
  } catch (const retarget::Error& e) {
    cancelled = e.kind() == retarget::ErrorKind::cancelled;
  }
  const long long done = std::chrono::steady_clock::now().time_since_epoch().count();
  stopper.join();
  if (!cancelled) GTEST_SKIP() << "the search finished before the stop request";
  const double ms = (done - requested_ns.load()) / 1e6;
  std::printf("[ stop ] returned %.1f ms after the request\n", ms);
  // The device's work is not the process's processor time, so this stays wall-clock, with room
  // for a loaded host's scheduling on top of the backend's 100 ms.
  EXPECT_LT(ms, 500.0);
  // The backend stays usable.
  retarget::JobControl none;
  CaseOptions small;
  const NnCase d = make_case(40, 30, 30, 30, 7, 103, small);
  auto cpu = retarget::make_cpu_backend();
  const Agreement a = agree(search(*cpu, d), search(*gpu, d));
  EXPECT_LE(a.max_rel, 1e-6);
}

}  // namespace
