// Tests of the content-aware synthesis (paper 3.5): EM energy behaviour, what ω and β do, fixed
// pixels, determinism, cancellation, the large-photo path (the paper's pyramid on a working
// resolution, then refinement levels with local searches), and the CPU backend's search against a
// naive brute force.
// Inputs are built in memory: a texture, its scaled copy as the "initial result" and the scaling's
// BackwardMap, so the tests do not depend on F-MultiOp.
#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <functional>
#include <limits>
#include <opencv2/imgproc.hpp>
#include <random>
#include <stop_token>
#include <thread>
#include <utility>
#include <vector>

#include "cv_bridge.hpp"
#include "retarget/error.hpp"
#include "retarget/synthesis.hpp"
#include "support/cpu_time.hpp"

namespace retarget {
namespace {

// Random coloured discs (texels) on a mildly varying, noisy background; seeded.
Image blob_texture(int w, int h, unsigned seed, float amplitude = 1.0f) {
  Image img(w, h, 3, SampleType::f32);
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> u(0.0f, 1.0f);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      float* p = img.row<float>(y) + 3 * x;
      p[0] = 0.35f + 0.1f * std::sin(0.11f * x) + 0.05f * u(rng);
      p[1] = 0.45f + 0.1f * std::cos(0.07f * y) + 0.05f * u(rng);
      p[2] = 0.3f + 0.05f * u(rng);
    }
  const int discs = w * h / 45;
  for (int i = 0; i < discs; ++i) {
    const float cx = u(rng) * w, cy = u(rng) * h, rad = 1.5f + 2.0f * u(rng);
    const float col[3] = {u(rng), u(rng), u(rng)};
    for (int y = std::max(0, static_cast<int>(cy - rad)); y <= std::min(h - 1, static_cast<int>(cy + rad));
         ++y)
      for (int x = std::max(0, static_cast<int>(cx - rad)); x <= std::min(w - 1, static_cast<int>(cx + rad));
           ++x)
        if ((x - cx) * (x - cx) + (y - cy) * (y - cy) <= rad * rad)
          for (int k = 0; k < 3; ++k) img.row<float>(y)[3 * x + k] = col[k];
  }
  if (amplitude != 1.0f)
    for (int y = 0; y < h; ++y)
      for (int i = 0; i < 3 * w; ++i) {
        float& v = img.row<float>(y)[i];
        v = 0.5f + amplitude * (v - 0.5f);
      }
  return img;
}

// Smooth colour field (low frequencies only).
Image smooth_image(int w, int h) {
  Image img(w, h, 3, SampleType::f32);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      float* p = img.row<float>(y) + 3 * x;
      p[0] = 0.5f + 0.3f * std::sin(2.0f * 3.14159f * x / 40.0f);
      p[1] = 0.5f + 0.3f * std::cos(2.0f * 3.14159f * y / 30.0f);
      p[2] = 0.2f + 0.6f * x / w;
    }
  return img;
}

// T where y >= fraction·h (the lower part of the photo, like a lawn).
Image lower_mask(int w, int h, double fraction) {
  Image m(w, h, 1, SampleType::u8);
  for (int y = static_cast<int>(fraction * h); y < h; ++y) std::fill_n(m.row<std::uint8_t>(y), w, 255);
  return m;
}

// The "initial result" of a homogeneous scaling and its BackwardMap (OpenCV's pixel-centre
// convention: output x comes from (x + 0.5)·W/w − 0.5).
SynthesisInput scaled_input(const Image& ex, const Image& ex_mask, int tw, int th) {
  SynthesisInput in;
  in.exemplar = ex;
  in.exemplar_mask = ex_mask;
  Image initial(tw, th, 3, SampleType::f32);
  cv::Mat init = detail::as_mat(initial);
  cv::resize(detail::as_mat(ex), init, cv::Size(tw, th), 0, 0, cv::INTER_LINEAR);
  in.initial = std::move(initial);
  if (!ex_mask.empty()) {
    Image mask(tw, th, 1, SampleType::u8);
    cv::Mat m = detail::as_mat(mask);
    cv::resize(detail::as_mat(ex_mask), m, cv::Size(tw, th), 0, 0, cv::INTER_NEAREST);
    in.initial_mask = std::move(mask);
  }
  Image map(tw, th, 2, SampleType::f32);
  const float sx = static_cast<float>(ex.width()) / tw, sy = static_cast<float>(ex.height()) / th;
  for (int y = 0; y < th; ++y)
    for (int x = 0; x < tw; ++x) {
      map.row<float>(y)[2 * x] = (x + 0.5f) * sx - 0.5f;
      map.row<float>(y)[2 * x + 1] = (y + 0.5f) * sy - 0.5f;
    }
  in.backward_map = std::move(map);
  return in;
}

double mean_abs_diff(const Image& a, const Image& b) {
  double s = 0;
  for (int y = 0; y < a.height(); ++y)
    for (int i = 0; i < 3 * a.width(); ++i) s += std::abs(a.row<float>(y)[i] - b.row<float>(y)[i]);
  return s / (3.0 * a.width() * a.height());
}

double max_abs_diff(const Image& a, const Image& b) {
  double m = 0;
  for (int y = 0; y < a.height(); ++y)
    for (int i = 0; i < 3 * a.width(); ++i)
      m = std::max<double>(m, std::abs(a.row<float>(y)[i] - b.row<float>(y)[i]));
  return m;
}

bool same_bytes(const Image& a, const Image& b) {
  return a.width() == b.width() && a.height() == b.height() && a.size_bytes() == b.size_bytes() &&
         std::memcmp(a.data(), b.data(), a.size_bytes()) == 0;
}

SynthesisOptions fixed_iterations(int n) {
  SynthesisOptions o;
  o.max_iterations = {n, n, n};
  o.tolerance = 0.0;  // run them all (still stops when no match changes)
  return o;
}

TEST(Synthesis, EnergyNeverRisesAcrossIterationsWithoutPenalty) {
  // β = 0: the counts play no part, the M-step (window always holds the previous match) and the
  // μ-free E-step are exact minimizers, so the energy (Eq. 4) is non-increasing within each level.
  const Image ex = blob_texture(96, 64, 3);
  const SynthesisInput in = scaled_input(ex, {}, 64, 64);
  SynthesisOptions o = fixed_iterations(6);
  o.beta = 0.0f;
  auto cpu = make_cpu_backend(2);
  const SynthesisResult r = synthesize(in, o, *cpu);
  ASSERT_EQ(r.levels.size(), 3u);
  for (const LevelReport& lv : r.levels) {
    ASSERT_GE(lv.energy.size(), 2u) << "level " << lv.level;
    for (std::size_t k = 1; k < lv.energy.size(); ++k)
      EXPECT_LE(lv.energy[k], lv.energy[k - 1] * (1 + 1e-5)) << "level " << lv.level << " iteration " << k;
    EXPECT_LT(lv.energy.back(), lv.energy.front()) << "level " << lv.level;
  }
}

TEST(Synthesis, EnergyNeverRisesWithinAnIterationUnderHeldPenalties) {
  // β = 10: every site keeps the penalty μ_p it searched under. Scored with those penalties, the
  // previous state (O^{k-1}, q^{k-1}) gives start_energy[k]; the M-step can only lower it (to
  // search_energy[k]) and the μ-weighted E-step only lower that (to energy[k]).
  const Image ex = blob_texture(96, 64, 4);
  const SynthesisInput in = scaled_input(ex, {}, 128, 64);  // enlarging forces reuse
  const SynthesisOptions o = fixed_iterations(6);
  auto cpu = make_cpu_backend(2);
  const SynthesisResult r = synthesize(in, o, *cpu);
  int compared = 0;
  for (const LevelReport& lv : r.levels) {
    EXPECT_TRUE(std::isnan(lv.start_energy.at(0)));
    ASSERT_EQ(lv.search_energy.size(), lv.energy.size());
    for (std::size_t k = 0; k < lv.energy.size(); ++k, ++compared) {
      EXPECT_LE(lv.energy[k], lv.search_energy[k] * (1 + 1e-6))
          << "E-step, level " << lv.level << " iteration " << k;
      if (k > 0) {
        EXPECT_LE(lv.search_energy[k], lv.start_energy[k] * (1 + 1e-5))
            << "M-step, level " << lv.level << " iteration " << k;
      }
    }
  }
  EXPECT_GT(compared, 6);
}

TEST(Synthesis, HugeOmegaReproducesTheInitialResult) {
  // With ω = 1e6 the spatial term dominates: every patch is matched at its BackwardMap
  // coordinate, so the E-step re-assembles (a resampling of) the initial result.
  const Image ex = smooth_image(96, 64);
  const SynthesisInput in = scaled_input(ex, {}, 72, 64);
  SynthesisOptions o;
  o.omega = {1e6f, 1e6f, 1e6f};
  auto cpu = make_cpu_backend(2);
  const SynthesisResult r = synthesize(in, o, *cpu);
  EXPECT_LT(mean_abs_diff(r.output, in.initial), 0.005);
  EXPECT_LT(max_abs_diff(r.output, in.initial), 0.05);
  // Within a pixel of the map on the level's own exemplar grid (matches are whole pixels, the map
  // is not; normalized units: one pixel of a level is 1 / its exemplar width).
  for (const LevelReport& lv : r.levels)
    EXPECT_LT(lv.mean_displacement.back(), 1.0 / lv.exemplar_width) << "level " << lv.level;
}

TEST(Synthesis, IdentityTargetReturnsTheSource) {
  const Image ex = blob_texture(64, 48, 5);
  const SynthesisInput in = scaled_input(ex, {}, 64, 48);  // identity map, initial == exemplar
  ASSERT_EQ(max_abs_diff(in.initial, ex), 0.0);
  auto cpu = make_cpu_backend(2);
  const SynthesisResult r = synthesize(in, {}, *cpu);
  EXPECT_TRUE(r.whole_image);
  EXPECT_LE(max_abs_diff(r.output, ex), 1e-6);
}

TEST(Synthesis, PenaltyLowersTheMaximumReuse) {
  // Halving a texture's width: without the penalty the sites of similar-looking places copy the
  // same few exemplar patches; μ = 1 + β·t spreads the matches.
  const Image ex = blob_texture(128, 128, 6);
  const SynthesisInput in = scaled_input(ex, {}, 64, 128);
  SynthesisOptions o;
  auto cpu = make_cpu_backend(2);
  o.beta = 0.0f;
  const SynthesisResult free = synthesize(in, o, *cpu);
  o.beta = 10.0f;
  const SynthesisResult penalized = synthesize(in, o, *cpu);
  const int reuse_free = free.levels.back().max_reuse, reuse_pen = penalized.levels.back().max_reuse;
  EXPECT_LT(reuse_pen, reuse_free);
  EXPECT_GT(reuse_free, 2);
  std::printf("max reuse at the finest level: beta=0: %d, beta=10: %d\n", reuse_free, reuse_pen);
}

TEST(Synthesis, PixelsOutsideTheTRegionAreUnchanged) {
  const Image ex = blob_texture(96, 64, 7);
  const Image mask = lower_mask(96, 64, 0.5);
  const SynthesisInput in = scaled_input(ex, mask, 72, 64);
  auto cpu = make_cpu_backend(2);
  const SynthesisResult r = synthesize(in, {}, *cpu);
  EXPECT_FALSE(r.whole_image);
  EXPECT_NEAR(r.t_fraction, 0.5, 1e-9);
  int changed_t = 0;
  for (int y = 0; y < 64; ++y)
    for (int x = 0; x < 72; ++x) {
      const float* a = r.output.row<float>(y) + 3 * x;
      const float* b = in.initial.row<float>(y) + 3 * x;
      if (in.initial_mask.row<std::uint8_t>(y)[x] == 0)
        ASSERT_EQ(std::memcmp(a, b, 3 * sizeof(float)), 0) << "NT pixel (" << x << ", " << y << ") changed";
      else
        changed_t += std::memcmp(a, b, 3 * sizeof(float)) != 0;
    }
  EXPECT_GT(changed_t, 72 * 32 / 2);  // and the T' pixels were in fact re-synthesized
}

TEST(Synthesis, WholeImageWhenTCoversMoreThan70Percent) {
  const Image ex = blob_texture(96, 64, 8);
  const Image mask = lower_mask(96, 64, 0.2);  // 80 % texture
  const SynthesisInput in = scaled_input(ex, mask, 72, 64);
  auto cpu = make_cpu_backend(2);
  const SynthesisResult r = synthesize(in, {}, *cpu);
  EXPECT_TRUE(r.whole_image);
  int changed_nt = 0;
  for (int y = 0; y < 64; ++y)
    for (int x = 0; x < 72; ++x)
      if (in.initial_mask.row<std::uint8_t>(y)[x] == 0)
        changed_nt += std::memcmp(r.output.row<float>(y) + 3 * x, in.initial.row<float>(y) + 3 * x, 12) != 0;
  EXPECT_GT(changed_nt, 100);
  SynthesisOptions never;
  never.whole_image_threshold = 1.5f;
  EXPECT_FALSE(synthesize(in, never, *cpu).whole_image);
}

TEST(Synthesis, DeterministicAcrossRunsAndThreadCounts) {
  const Image ex = blob_texture(120, 80, 9);
  const SynthesisInput in = scaled_input(ex, lower_mask(120, 80, 0.4), 80, 80);
  auto one = make_cpu_backend(1);
  auto two = make_cpu_backend(2);
  const SynthesisResult a = synthesize(in, {}, *two);
  const SynthesisResult b = synthesize(in, {}, *two);
  const SynthesisResult c = synthesize(in, {}, *one);
  EXPECT_TRUE(same_bytes(a.output, b.output));
  EXPECT_TRUE(same_bytes(a.output, c.output));
  ASSERT_EQ(a.levels.size(), c.levels.size());
  for (std::size_t l = 0; l < a.levels.size(); ++l) EXPECT_EQ(a.levels[l].energy, c.levels[l].energy);
}

TEST(Synthesis, SeedChoosesTheSynthesis) {
  // The seed decides the order in which the reuse penalty sees the sites: the same seed gives the
  // same bytes, another seed another (equally low-energy) result.
  const Image ex = blob_texture(120, 80, 11);
  const SynthesisInput in = scaled_input(ex, lower_mask(120, 80, 0.4), 80, 80);
  auto cpu = make_cpu_backend(2);
  SynthesisOptions s7, s8;
  s7.seed = 7;
  s8.seed = 8;
  const SynthesisResult a = synthesize(in, s7, *cpu);
  const SynthesisResult b = synthesize(in, s7, *cpu);
  const SynthesisResult c = synthesize(in, s8, *cpu);
  EXPECT_TRUE(same_bytes(a.output, b.output));
  EXPECT_FALSE(same_bytes(a.output, c.output));
  const double ea = a.levels.back().energy.back(), ec = c.levels.back().energy.back();
  EXPECT_LT(std::abs(ea - ec), 0.25 * std::max(ea, ec));
}

struct StopOutcome {
  bool cancelled = false;
  double latency_ms = 0;  // from the stop request to synthesize() returning, wall-clock
  double cpu_ms = 0;      // the same as processor time of the process: the work done meanwhile
};

// Runs a synthesis and requests a stop from another thread once `wait` returns (it is given the
// canceller's own token, set when the synthesis has returned, so a polling wait can give up).
StopOutcome stop_during(const SynthesisInput& in, const SynthesisOptions& o, SynthesisBackend& backend,
                        const std::function<void(const std::stop_token&)>& wait,
                        std::function<void(const Progress&)> on_progress = {}) {
  std::stop_source stop;
  const JobControl job{stop.get_token(), std::move(on_progress)};
  std::chrono::steady_clock::time_point stopped_at;
  double stopped_cpu_ms = 0;
  std::jthread canceller([&](std::stop_token self) {
    wait(self);
    stopped_at = std::chrono::steady_clock::now();
    stopped_cpu_ms = retarget::test::process_cpu_ms();
    stop.request_stop();
  });
  StopOutcome r;
  try {
    synthesize(in, o, backend, job);
  } catch (const Error& e) {
    r.cancelled = e.kind() == ErrorKind::cancelled;
  }
  const auto returned_at = std::chrono::steady_clock::now();
  const double returned_cpu_ms = retarget::test::process_cpu_ms();
  canceller.request_stop();
  canceller.join();
  r.latency_ms = std::chrono::duration<double, std::milli>(returned_at - stopped_at).count();
  r.cpu_ms = returned_cpu_ms - stopped_cpu_ms;
  return r;
}

// Promptness is checked on the work done after the stop request (processor time, under 100 ms for
// each of the backend's 2 threads), which a loaded machine does not inflate; the wall-clock
// latency is printed.
TEST(Synthesis, CancellationReturnsWithin100ms) {
  // A 1024-px photo-sized job on the paper's path (exhaustive searches over the whole 1024-px
  // exemplar), stopped from another thread at several moments.
  const Image ex = blob_texture(1024, 683, 10);
  const SynthesisInput in = scaled_input(ex, {}, 700, 683);
  SynthesisOptions o;
  o.exhaustive_max_side = 1024;
  auto cpu = make_cpu_backend(2);
  for (int after_ms : {50, 400, 1500}) {
    const StopOutcome r = stop_during(in, o, *cpu, [&](const std::stop_token&) {
      std::this_thread::sleep_for(std::chrono::milliseconds(after_ms));
    });
    ASSERT_TRUE(r.cancelled) << "stopped after " << after_ms << " ms";
    EXPECT_LT(r.cpu_ms, 200.0) << "stopped after " << after_ms << " ms";
    std::printf("stop after %d ms: returned %.1f ms later (%.1f ms of processor time)\n", after_ms,
                r.latency_ms, r.cpu_ms);
  }
}

TEST(Synthesis, OmegaPullsMatchesTowardsTheBackwardMap) {
  // Mean |x_q − x_p| of the final matches at each level, for one ω used at every level: the
  // spatial term of Eq. 3 ties matches to their BackwardMap coordinate as ω grows.
  const Image ex = blob_texture(192, 128, 11);
  const SynthesisInput in = scaled_input(ex, {}, 96, 128);
  auto cpu = make_cpu_backend(2);
  const std::vector<float> omegas = {0.0f, 0.02f, 0.1f, 0.5f, 5.0f};
  std::vector<std::vector<double>> disp;  // [omega][level]
  for (float w : omegas) {
    SynthesisOptions o;
    o.omega = {w, w, w};
    const SynthesisResult r = synthesize(in, o, *cpu);
    disp.emplace_back();
    for (const LevelReport& lv : r.levels) disp.back().push_back(lv.mean_displacement.back());
  }
  std::printf("mean displacement (exemplar pixels) by omega, levels coarse..fine\n");
  for (std::size_t i = 0; i < omegas.size(); ++i)
    std::printf("  omega %5.2f: %7.2f %7.2f %7.2f\n", omegas[i], disp[i][0] * 192, disp[i][1] * 192,
                disp[i][2] * 192);
  for (std::size_t l = 0; l < 3; ++l) {
    for (std::size_t i = 1; i < omegas.size(); ++i)
      EXPECT_LE(disp[i][l], disp[i - 1][l] * 1.1 + 1e-4) << "omega " << omegas[i] << " level " << l;
    EXPECT_LT(disp.back()[l], disp.front()[l] / 3) << "level " << l;
  }
  // The paper's schedule: strong at the coarsest level (global layout), weak at the finest.
  const SynthesisResult r = synthesize(in, {}, *cpu);
  std::printf("paper omega (0.65, 0.25, 0.1): %7.2f %7.2f %7.2f\n",
              r.levels[0].mean_displacement.back() * 192, r.levels[1].mean_displacement.back() * 192,
              r.levels[2].mean_displacement.back() * 192);
}

TEST(Synthesis, ReportsProgressAndPreviewsEveryIteration) {
  const Image ex = blob_texture(96, 64, 12);
  const SynthesisInput in = scaled_input(ex, {}, 72, 64);
  std::vector<Progress> progress;
  std::vector<Preview> previews;
  JobControl job;
  job.on_progress = [&](const Progress& p) { progress.push_back(p); };
  auto cpu = make_cpu_backend(2);
  const SynthesisResult r = synthesize(in, {}, *cpu, job, [&](const Preview& p) { previews.push_back(p); });
  std::size_t iterations = 0;
  for (const LevelReport& lv : r.levels) iterations += static_cast<std::size_t>(lv.iterations);
  ASSERT_EQ(progress.size(), iterations);
  ASSERT_EQ(previews.size(), iterations);
  for (std::size_t i = 0; i < progress.size(); ++i) {
    EXPECT_EQ(progress[i].stage, "synthesis");
    EXPECT_EQ(progress[i].level, previews[i].level);
    EXPECT_EQ(progress[i].energy, previews[i].energy);
    const LevelReport& lv = r.levels[static_cast<std::size_t>(previews[i].level)];
    ASSERT_TRUE(previews[i].image);
    EXPECT_EQ(previews[i].image->width(), lv.width);
    EXPECT_EQ(previews[i].image->height(), lv.height);
    EXPECT_EQ(previews[i].image->channels(), 3);
    if (i > 0) {
      EXPECT_GE(progress[i].fraction, progress[i - 1].fraction);
    }
  }
  EXPECT_GT(progress.back().fraction, 0.6);
  EXPECT_LE(progress.back().fraction, 1.0);
  EXPECT_TRUE(same_bytes(*previews.back().image, r.output));
}

TEST(Synthesis, RejectsBadInputWithUsageErrors) {
  const Image ex = blob_texture(40, 30, 13);
  auto cpu = make_cpu_backend(1);
  auto expect_usage = [&](const SynthesisInput& in, const SynthesisOptions& o) {
    try {
      synthesize(in, o, *cpu);
      ADD_FAILURE() << "no error";
    } catch (const Error& e) {
      EXPECT_EQ(e.kind(), ErrorKind::usage) << e.what();
      EXPECT_EQ(std::string(e.what()).find('\n'), std::string::npos);
    }
  };
  const SynthesisInput good = scaled_input(ex, {}, 30, 30);
  SynthesisInput bad = good;
  bad.backward_map = Image(29, 30, 2, SampleType::f32);
  expect_usage(bad, {});
  bad = good;
  bad.exemplar_mask = Image(40, 30, 1, SampleType::u8);  // no T pixels
  expect_usage(bad, {});
  bad = good;
  bad.initial_mask = Image(30, 30, 3, SampleType::u8);
  expect_usage(bad, {});
  SynthesisOptions o;
  o.omega = {0.1f};
  expect_usage(good, o);
  o = {};
  o.patch_size = 6;
  expect_usage(good, o);
  o = {};
  o.spacing = 5;
  expect_usage(good, o);
  o = {};
  o.window_fraction = {1.0f, 0.0f, 0.2f};
  expect_usage(good, o);
  o = {};
  o.exhaustive_max_side = 8;
  expect_usage(good, o);
  o = {};
  o.refine_radius = 0;
  expect_usage(good, o);
  o = {};
  o.refine_iterations = 0;
  expect_usage(good, o);
  o = {};
  o.refine_later_radius = -1;
  expect_usage(good, o);
  o = {};
  o.refine_omega = std::numeric_limits<float>::quiet_NaN();
  expect_usage(good, o);
  bad = scaled_input(blob_texture(6, 6, 1), {}, 5, 5);  // smaller than a patch
  expect_usage(bad, {});
}

// ---- large photos: the paper's pyramid at a working resolution, then local refinement levels ----

// The CPU backend, recording what synthesize() asks of it: per level the exemplar size, per
// M-step call the largest and the whole window area, and whether every window holds the previous
// match and lies within `local` pixels of it.
class RecordingBackend final : public SynthesisBackend {
 public:
  struct Call {
    std::size_t sites = 0;
    long long max_area = 0;
    bool previous_inside = true;  // every window holds its site's previous match (where given)
    int max_reach = 0;            // largest distance (either axis) of a window edge from the previous match
    bool all_previous = true;     // every site had a previous match
  };
  struct Level {
    int ew = 0, eh = 0;
    std::vector<Call> calls;
  };
  std::vector<Level> levels;

  const char* name() const override { return "recording"; }
  void begin_level(const ExemplarLevel& ex, const JobControl& job) override {
    levels.push_back({ex.colour.width, ex.colour.height, {}});
    cpu_->begin_level(ex, job);
  }
  void nearest_neighbours(const SearchRequest& rq, std::span<Match> matches, const JobControl& job) override {
    Call c;
    c.sites = rq.sites.size();
    const int ew = levels.back().ew;
    for (std::size_t i = 0; i < rq.sites.size(); ++i) {
      const SearchWindow& w = rq.windows[i];
      c.max_area = std::max(c.max_area, static_cast<long long>(w.x1 - w.x0 + 1) * (w.y1 - w.y0 + 1));
      const std::int32_t q = rq.previous[i];
      if (q < 0) {
        c.all_previous = false;
        continue;
      }
      const int qx = q % ew, qy = q / ew;
      c.previous_inside = c.previous_inside && qx >= w.x0 && qx <= w.x1 && qy >= w.y0 && qy <= w.y1;
      c.max_reach = std::max({c.max_reach, qx - w.x0, w.x1 - qx, qy - w.y0, w.y1 - qy});
    }
    levels.back().calls.push_back(c);
    cpu_->nearest_neighbours(rq, matches, job);
  }
  void vote(const VoteRequest& rq, const JobControl& job) override { cpu_->vote(rq, job); }

 private:
  std::unique_ptr<SynthesisBackend> cpu_ = make_cpu_backend(2);
};

TEST(Synthesis, ExemplarWithinExhaustiveMaxSideKeepsThePaperPath) {
  // A 120x80 exemplar: exhaustive_max_side = its larger side (or more) changes nothing, bit for bit,
  // and the recorded searches are the paper's: three levels, each starting with whole-exemplar
  // windows. One pixel less adds a refinement level.
  const Image ex = blob_texture(120, 80, 21);
  const SynthesisInput in = scaled_input(ex, lower_mask(120, 80, 0.4), 80, 80);
  RecordingBackend rec;
  const SynthesisResult paper = synthesize(in, {}, rec);  // default 512
  ASSERT_EQ(paper.levels.size(), 3u);
  ASSERT_EQ(rec.levels.size(), 3u);
  for (std::size_t l = 0; l < 3; ++l) {
    EXPECT_FALSE(paper.levels[l].refinement);
    EXPECT_EQ(paper.levels[l].level, static_cast<int>(l));
    const RecordingBackend::Level& lv = rec.levels[l];
    EXPECT_EQ(lv.ew, 120 >> (2 - l));
    ASSERT_FALSE(lv.calls.empty());
    EXPECT_GE(lv.calls.front().max_area, static_cast<long long>(lv.ew - 6) * (lv.eh - 6)) << "level " << l;
  }
  for (int side : {120, 4096, 1 << 30}) {
    SynthesisOptions o;
    o.exhaustive_max_side = side;
    auto cpu = make_cpu_backend(2);
    const SynthesisResult r = synthesize(in, o, *cpu);
    EXPECT_TRUE(same_bytes(r.output, paper.output)) << "exhaustive_max_side " << side;
    ASSERT_EQ(r.levels.size(), paper.levels.size());
    for (std::size_t l = 0; l < r.levels.size(); ++l) EXPECT_EQ(r.levels[l].energy, paper.levels[l].energy);
  }
  SynthesisOptions o;
  o.exhaustive_max_side = 119;
  auto cpu = make_cpu_backend(2);
  const SynthesisResult r = synthesize(in, o, *cpu);
  ASSERT_FALSE(r.levels.empty());
  EXPECT_TRUE(r.levels.back().refinement);
  EXPECT_EQ(r.levels.back().exemplar_width, 120);
  EXPECT_EQ(r.levels.end()[-2].exemplar_width, 60);
}

// refine_later_radius: a refinement level's first iteration searches ±refine_radius, the later
// ones ±refine_later_radius (one penalty group: one search call per iteration).
TEST(Synthesis, LaterRefinementIterationsSearchTheirOwnRadius) {
  const Image ex = blob_texture(240, 160, 22);
  const SynthesisInput in = scaled_input(ex, lower_mask(240, 160, 0.4), 160, 160);
  SynthesisOptions o;
  o.exhaustive_max_side = 64;
  o.refine_iterations = 3;
  o.refine_radius = 6;
  o.refine_later_radius = 2;
  o.penalty_groups = 1;
  o.tolerance = 0.0;
  RecordingBackend rec;
  const SynthesisResult r = synthesize(in, o, rec);
  int refinement_levels = 0;
  for (std::size_t l = 0; l < r.levels.size(); ++l) {
    if (!r.levels[l].refinement) continue;
    ++refinement_levels;
    const auto& calls = rec.levels[l].calls;
    ASSERT_EQ(static_cast<int>(calls.size()), r.levels[l].iterations) << "level " << l;
    EXPECT_GT(calls.front().max_reach, o.refine_later_radius) << "level " << l;
    EXPECT_LE(calls.front().max_reach, o.refine_radius) << "level " << l;
    for (std::size_t k = 1; k < calls.size(); ++k) {
      EXPECT_LE(calls[k].max_reach, o.refine_later_radius) << "level " << l << " iteration " << k;
      EXPECT_LE(calls[k].max_area, 5 * 5) << "level " << l << " iteration " << k;
    }
  }
  EXPECT_EQ(refinement_levels, 2);
}

TEST(Synthesis, LargePhotoRefinesTheWorkingResolutionWithLocalSearches) {
  // 240x160 with exhaustive_max_side 64: the paper's levels run on a 60x40 working exemplar (its
  // 15x10 coarsest level is under two patches and dropped), then refinement levels at 120x80 and
  // 240x160 search only windows of ±refine_radius around each site's match.
  const Image ex = blob_texture(240, 160, 22);
  const SynthesisInput in = scaled_input(ex, lower_mask(240, 160, 0.4), 160, 160);
  SynthesisOptions o;
  o.exhaustive_max_side = 64;
  o.refine_iterations = 4;
  o.refine_radius = 5;
  o.beta = 0.0f;
  o.tolerance = 0.0;
  RecordingBackend rec;
  std::vector<Progress> progress;
  std::vector<Preview> previews;
  JobControl job;
  job.on_progress = [&](const Progress& p) { progress.push_back(p); };
  const SynthesisResult r = synthesize(in, o, rec, job, [&](const Preview& p) { previews.push_back(p); });

  ASSERT_EQ(r.levels.size(), 4u);
  ASSERT_EQ(rec.levels.size(), 4u);
  const int ews[] = {30, 60, 120, 240}, ows[] = {20, 40, 80, 160};
  for (std::size_t l = 0; l < 4; ++l) {
    const LevelReport& lv = r.levels[l];
    EXPECT_EQ(lv.level, static_cast<int>(l) + 1) << "the coarsest paper level is dropped";
    EXPECT_EQ(lv.exemplar_width, ews[l]);
    EXPECT_EQ(rec.levels[l].ew, ews[l]);
    EXPECT_EQ(lv.width, ows[l]);
    EXPECT_EQ(lv.height, ows[l]);
    EXPECT_EQ(lv.refinement, l >= 2);
    const auto& calls = rec.levels[l].calls;
    ASSERT_FALSE(calls.empty());
    if (!lv.refinement) {
      // The paper's schedule: the first M-step searches the whole exemplar.
      EXPECT_GE(calls.front().max_area,
                static_cast<long long>(lv.exemplar_width - 6) * (lv.exemplar_height - 6));
      continue;
    }
    EXPECT_FLOAT_EQ(lv.omega, o.omega.back());
    EXPECT_LE(lv.iterations, o.refine_iterations);
    for (const RecordingBackend::Call& c : calls) {
      EXPECT_TRUE(c.all_previous) << "level " << l << ": the upsampled matches seed every site";
      EXPECT_TRUE(c.previous_inside) << "level " << l;
      EXPECT_LE(c.max_reach, o.refine_radius) << "level " << l;
      EXPECT_LE(c.max_area, 11 * 11) << "level " << l;
    }
    // β = 0: both steps are exact minimizers over domains that hold the previous state.
    ASSERT_GE(lv.energy.size(), 2u) << "level " << l;
    for (std::size_t k = 1; k < lv.energy.size(); ++k)
      EXPECT_LE(lv.energy[k], lv.energy[k - 1] * (1 + 1e-5)) << "level " << l << " iteration " << k;
    EXPECT_GT(lv.changed.front(), 0) << "level " << l << ": the local search moved matches";
  }
  // The target size, and NT pixels kept bit for bit.
  ASSERT_EQ(r.output.width(), 160);
  ASSERT_EQ(r.output.height(), 160);
  EXPECT_FALSE(r.whole_image);
  int changed_t = 0;
  for (int y = 0; y < 160; ++y)
    for (int x = 0; x < 160; ++x) {
      const float* a = r.output.row<float>(y) + 3 * x;
      const float* b = in.initial.row<float>(y) + 3 * x;
      if (in.initial_mask.row<std::uint8_t>(y)[x] == 0)
        ASSERT_EQ(std::memcmp(a, b, 3 * sizeof(float)), 0) << "NT pixel (" << x << ", " << y << ") changed";
      else
        changed_t += std::memcmp(a, b, 3 * sizeof(float)) != 0;
    }
  EXPECT_GT(changed_t, 160 * 96 / 2);
  // Progress and a Preview after every iteration, the refinement levels counted in `levels`.
  std::size_t iterations = 0;
  for (const LevelReport& lv : r.levels) iterations += static_cast<std::size_t>(lv.iterations);
  ASSERT_EQ(progress.size(), iterations);
  ASSERT_EQ(previews.size(), iterations);
  for (std::size_t i = 0; i < previews.size(); ++i) {
    EXPECT_EQ(previews[i].levels, 5);
    EXPECT_EQ(previews[i].level, progress[i].level);
    if (i > 0) {
      EXPECT_GE(progress[i].fraction, progress[i - 1].fraction);
    }
  }
  EXPECT_EQ(previews.back().level, 4);
  EXPECT_LE(progress.back().fraction, 1.0);
  EXPECT_TRUE(same_bytes(*previews.back().image, r.output));

  // The same with the penalty and the default radius: refine_omega is used where given.
  o.beta = 10.0f;
  o.refine_radius = SynthesisOptions{}.refine_radius;
  o.refine_omega = 0.3f;
  auto cpu = make_cpu_backend(2);
  const SynthesisResult p = synthesize(in, o, *cpu);
  ASSERT_EQ(p.levels.size(), 4u);
  EXPECT_FLOAT_EQ(p.levels.back().omega, 0.3f);
  EXPECT_FLOAT_EQ(p.levels[1].omega, o.omega[2]);
}

TEST(Synthesis, CancellationReturnsWithin100msOnRefinementLevels) {
  // A 1024-px job on the large-photo path (working exemplar 256 px, refinement at 512 and 1024),
  // stopped a few milliseconds after the last working-resolution iteration (inside the setup of
  // the first refinement level) and after each refinement level's first iteration (inside an
  // M-step or the next level's setup at full resolution).
  const Image ex = blob_texture(1024, 683, 23);
  const SynthesisInput in = scaled_input(ex, {}, 700, 683);
  SynthesisOptions o;
  o.exhaustive_max_side = 256;
  o.max_iterations = {1, 1, 1};
  auto cpu = make_cpu_backend(2);
  const std::pair<int, int> moments[] = {{2, 2}, {3, 30}, {4, 2}, {4, 30}};  // level, delay (ms)
  for (const auto& [at_level, delay_ms] : moments) {
    std::atomic<bool> reached{false};
    const StopOutcome r = stop_during(
        in, o, *cpu,
        [&](const std::stop_token& self) {
          while (!reached && !self.stop_requested())
            std::this_thread::sleep_for(std::chrono::microseconds(200));
          std::this_thread::sleep_for(std::chrono::milliseconds(delay_ms));
        },
        [&](const Progress& p) {
          if (p.level == at_level) reached = true;
        });
    ASSERT_TRUE(r.cancelled) << "level " << at_level << " + " << delay_ms << " ms";
    EXPECT_LT(r.cpu_ms, 200.0) << "level " << at_level << " + " << delay_ms << " ms";
    std::printf(
        "stop %d ms after level %d's first report: returned %.1f ms later (%.1f ms of processor time)\n",
        delay_ms, at_level, r.latency_ms, r.cpu_ms);
  }
}

// ---- the CPU backend's search against a naive brute force -------------------------------------

double naive_cost(const Image& ex, const Image& out, const ExemplarLevel& el, const PatchSite& s, int qx,
                  int qy, float omega, float beta, int count, bool self) {
  double colour = 0, spatial = 0;
  for (int dy = s.y0; dy <= s.y1; ++dy)
    for (int dx = s.x0; dx <= s.x1; ++dx) {
      for (int k = 0; k < 3; ++k) {
        const double d =
            out.row<float>(s.y + dy)[3 * (s.x + dx) + k] - ex.row<float>(qy + dy)[3 * (qx + dx) + k];
        colour += d * d;
      }
      // ‖(ȳ + deviation) − x_q'‖², with the site's mean/spread split as the backend sees it.
    }
  const double ddx = el.origin_x + qx * el.step_x - s.cx, ddy = el.origin_y + qy * el.step_y - s.cy;
  spatial = s.pixels() * (ddx * ddx + ddy * ddy) + s.spread;
  return (1.0 + beta * std::max(count - (self ? 1 : 0), 0)) * (colour + omega * spatial);
}

TEST(Synthesis, CpuSearchEqualsNaiveBruteForce) {
  // Random exemplars, outputs, windows, candidate masks and counts; two rounds per ω as in the EM
  // loop: a first search without previous matches, then one whose previous matches are the first
  // round's (counted in use). Every match must cost what a plain double-precision scan finds.
  std::mt19937 rng(42);
  std::uniform_real_distribution<float> u(0.0f, 1.0f);
  for (int trial = 0; trial < 4; ++trial) {
    const int ew = 37 + 9 * trial, eh = 29 + 5 * trial, w = 23, h = 19;
    const Image ex = blob_texture(ew, eh, 100 + trial);
    Image out = blob_texture(w, h, 200 + trial);
    std::vector<std::uint8_t> cand(static_cast<std::size_t>(ew) * eh);
    for (auto& c : cand) c = u(rng) < 0.8f;
    ExemplarLevel el;
    el.colour = ex.view();
    el.candidates = {cand.data(), ew, eh, 1, SampleType::u8, static_cast<std::size_t>(ew)};
    el.step_x = el.step_y = 1.0f / ew;
    el.origin_x = el.origin_y = 0.25f / ew;
    el.patch_size = trial == 3 ? 5 : 7;
    const int r = el.patch_size / 2;
    auto cpu = make_cpu_backend(2);
    cpu->begin_level(el, {});
    std::vector<PatchSite> sites;
    std::vector<SearchWindow> windows;
    for (int y = 0; y < h; y += 2)
      for (int x = 0; x < w; x += 2) {
        PatchSite s;
        s.x = x;
        s.y = y;
        s.x0 = std::max(-r, -x);
        s.x1 = std::min(r, w - 1 - x);
        s.y0 = std::max(-r, -y);
        s.y1 = std::min(r, h - 1 - y);
        // Coordinates near where the output content really lies (so the spatial term and the
        // colour term compete), with random spreads.
        s.cx = (x + 7.0f * u(rng)) / ew;
        s.cy = (y + 5.0f * u(rng)) / ew;
        s.spread = 0.01f * u(rng);
        SearchWindow full{-s.x0, -s.y0, ew - 1 - s.x1, eh - 1 - s.y1};
        if (u(rng) < 0.5f) {  // a sub-window
          full.x0 += static_cast<int>(u(rng) * 5);
          full.y0 += static_cast<int>(u(rng) * 5);
          full.x1 -= static_cast<int>(u(rng) * 5);
          full.y1 -= static_cast<int>(u(rng) * 5);
        }
        sites.push_back(s);
        windows.push_back(full);
      }
    std::vector<std::int32_t> base_counts(static_cast<std::size_t>(ew) * eh);
    for (auto& c : base_counts) c = u(rng) < 0.1f ? static_cast<int>(u(rng) * 3) : 0;
    for (float omega : {0.0f, 0.1f, 3.0f}) {
      std::vector<std::int32_t> prev(sites.size(), -1), counts = base_counts;
      for (int round = 0; round < 2; ++round) {
        SearchRequest rq;
        rq.output = out.view();
        rq.sites = sites;
        rq.windows = windows;
        rq.previous = prev;
        rq.counts = counts;
        rq.omega = omega;
        rq.beta = 10.0f;
        std::vector<Match> got(sites.size());
        cpu->nearest_neighbours(rq, got, {});
        for (std::size_t i = 0; i < sites.size(); ++i) {
          double best = std::numeric_limits<double>::infinity();
          const SearchWindow& wnd = windows[i];
          for (int pass = 0; pass < 2 && best == std::numeric_limits<double>::infinity(); ++pass)
            for (int qy = wnd.y0; qy <= wnd.y1; ++qy)
              for (int qx = wnd.x0; qx <= wnd.x1; ++qx) {
                const int q = qy * ew + qx;
                if (!cand[q] && pass == 0 && q != prev[i]) continue;
                best = std::min(
                    best, naive_cost(ex, out, el, sites[i], qx, qy, omega, 10.0f, counts[q], q == prev[i]));
              }
          ASSERT_GE(got[i].index, 0);
          const int gx = got[i].index % ew, gy = got[i].index / ew;
          ASSERT_TRUE(gx >= wnd.x0 && gx <= wnd.x1 && gy >= wnd.y0 && gy <= wnd.y1);
          const double got_exact = naive_cost(ex, out, el, sites[i], gx, gy, omega, 10.0f,
                                              counts[got[i].index], got[i].index == prev[i]);
          EXPECT_LE(got_exact, best * (1 + 1e-5) + 1e-9)
              << "trial " << trial << " round " << round << " site " << i << " omega " << omega;
          EXPECT_NEAR(got[i].cost, got_exact, 1e-4 * got_exact + 1e-7);
        }
        for (std::size_t i = 0; i < sites.size(); ++i) {  // round 2 starts from round 1's matches
          prev[i] = got[i].index;
          ++counts[prev[i]];
        }
      }
    }
  }
}

}  // namespace
}  // namespace retarget
