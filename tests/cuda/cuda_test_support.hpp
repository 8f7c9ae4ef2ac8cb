// Shared pieces of the CUDA test suites: the skip-or-backend helper, real or photo-like test
// images, and one hand-built M-step request (a level, its sites, windows, previous matches and
// counts) that both backends answer.
#pragma once

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <memory>
#include <random>
#include <span>
#include <string>
#include <vector>

#include "retarget/image.hpp"
#include "retarget/synthesis.hpp"
#include "retarget_cuda/backend.hpp"
#include "support/synthesis_inputs.hpp"
#ifdef RETARGET_CUDA_FULL_BUILD
#include "retarget/io.hpp"
#endif

namespace cuda_test {

using retarget::Image;
using retarget::ImageView;
using retarget::Match;
using retarget::PatchSite;
using retarget::SampleType;
using retarget::SearchWindow;

// `var` = a CUDA backend with `options`, or the test is skipped (no device or driver).
#define CUDA_BACKEND_OR_SKIP(var, options)                                                                 \
  std::string var##_why;                                                                                   \
  std::unique_ptr<retarget::SynthesisBackend> var = retarget_cuda::make_cuda_backend(&var##_why, options); \
  if (!var) GTEST_SKIP() << "no usable CUDA device: " << var##_why

inline retarget_cuda::BackendOptions path_options(retarget_cuda::SearchPath path) {
  retarget_cuda::BackendOptions o;
  o.path = path;
  return o;
}

inline const char* path_of(const retarget::SynthesisBackend& b) {
  const retarget_cuda::BackendStats* s = retarget_cuda::backend_stats(b);
  return s && !s->levels.empty() ? s->levels.back().path.c_str() : "?";
}

// A real photograph at w x h when one is available (the bundled sample in the full build; the
// PPM named by RETARGET_CUDA_TEST_PPM in the standalone one), else an empty image.
inline Image real_photo(int w, int h) {
  Image f;
#ifdef RETARGET_CUDA_FULL_BUILD
  try {
    const retarget::Photo p = retarget::load_photo(std::string(RETARGET_SAMPLES_DIR) + "/coffee.jpg");
    if (p.pixels.channels() == 3) f = retarget::convert(p.pixels, SampleType::f32);
  } catch (const std::exception&) {
  }
#endif
  if (f.empty()) {
    if (const char* path = std::getenv("RETARGET_CUDA_TEST_PPM")) f = cuda_inputs::load_ppm(path);
  }
  return f.empty() ? f : cuda_inputs::area_resize(f, w, h);
}

// Relative agreement of two match lists (the costs are the NN energies).
struct Agreement {
  int sites = 0, within_1e5 = 0, same_index = 0, identical = 0;
  double max_rel = 0, sum_ref = 0, sum_got = 0;
  double sum_rel() const { return std::abs(sum_got - sum_ref) / std::max(sum_ref, 1e-30); }
  double fraction_1e5() const { return sites ? static_cast<double>(within_1e5) / sites : 1.0; }
};

inline Agreement agree(std::span<const Match> ref, std::span<const Match> got) {
  Agreement a;
  a.sites = static_cast<int>(ref.size());
  for (std::size_t i = 0; i < ref.size(); ++i) {
    const double r = ref[i].cost, g = got[i].cost;
    const double rel = std::abs(g - r) / std::max(std::abs(r), 1e-30);
    a.max_rel = std::max(a.max_rel, rel);
    a.within_1e5 += rel <= 1e-5;
    a.same_index += ref[i].index == got[i].index;
    a.identical += ref[i].index == got[i].index && ref[i].cost == got[i].cost;
    a.sum_ref += r;
    a.sum_got += g;
  }
  return a;
}

inline std::string describe(const Agreement& a) {
  return std::to_string(a.sites) + " sites: " + std::to_string(a.identical) + " identical, " +
         std::to_string(a.same_index) + " same index, " + std::to_string(a.within_1e5) +
         " within 1e-5, max rel " + std::to_string(a.max_rel) + ", energy rel " + std::to_string(a.sum_rel());
}

struct CaseOptions {
  bool photo = true;                    // photo-like content (else uniform noise)
  double valid = 1.0;                   // fraction of the exemplar that may be matched (an ellipse), 1 = all
  bool windows = false;                 // search windows of 20% of the exemplar around the previous match
  double prev = 0.0;                    // fraction of sites with a previous match
  bool counts = false;                  // random usage counts (reuse penalty)
  int pad = 0;                          // extra pixels per row of the views (odd strides)
  const Image* photo_source = nullptr;  // a real photo to use instead of the generated one
};

// One M-step request built the way synthesize() builds them (sites on a grid of spacing 2, parts
// clipped at the border, the spatial mean and spread of a horizontal scaling).
struct NnCase {
  int ew = 0, eh = 0, w = 0, h = 0, patch = 7;
  Image ex_store, out_store;  // padded when CaseOptions::pad > 0
  ImageView exemplar, output;
  std::vector<std::uint8_t> cand;
  std::vector<PatchSite> sites;
  std::vector<SearchWindow> windows;
  std::vector<std::int32_t> prev, counts;
  float omega = 0.25f, beta = 10.0f, step = 0.0f;

  retarget::ExemplarLevel level() const {
    retarget::ExemplarLevel l;
    l.colour = exemplar;
    l.candidates = {
        const_cast<std::uint8_t*>(cand.data()), ew, eh, 1, SampleType::u8, static_cast<std::size_t>(ew)};
    l.origin_x = 0.0f;
    l.origin_y = 0.0f;
    l.step_x = step;
    l.step_y = step;
    l.patch_size = patch;
    return l;
  }
  retarget::SearchRequest request() const {
    retarget::SearchRequest r;
    r.output = output;
    r.sites = sites;
    r.windows = windows;
    r.previous = prev;
    r.counts = counts;
    r.omega = omega;
    r.beta = beta;
    return r;
  }
};

inline ImageView padded_copy(const Image& src, int pad, Image& store) {
  if (pad == 0) {
    store = src;
    return store.view();
  }
  store = Image(src.width() + pad, src.height(), 3, SampleType::f32);
  for (int y = 0; y < src.height(); ++y) std::copy_n(src.row<float>(y), 3 * src.width(), store.row<float>(y));
  ImageView v = store.view();
  v.width = src.width();
  return v;
}

inline NnCase make_case(int ew, int eh, int w, int h, int patch, std::uint32_t seed, const CaseOptions& o) {
  NnCase c;
  c.ew = ew, c.eh = eh, c.w = w, c.h = h, c.patch = patch;
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  Image ex = o.photo_source ? cuda_inputs::area_resize(*o.photo_source, ew, eh)
             : o.photo      ? cuda_inputs::photo_like(ew, eh, seed)
                            : cuda_inputs::random_rgb(ew, eh, seed);
  // The current estimate: the exemplar squeezed to the output size, plus noise.
  Image out = cuda_inputs::area_resize(ex, w, h);
  std::normal_distribution<float> noise(0.0f, o.photo ? 0.02f : 0.2f);
  for (int y = 0; y < h; ++y)
    for (int i = 0; i < 3 * w; ++i)
      out.row<float>(y)[i] = std::clamp(out.row<float>(y)[i] + noise(rng), 0.0f, 1.0f);
  c.exemplar = padded_copy(ex, o.pad, c.ex_store);
  c.output = padded_copy(out, o.pad, c.out_store);

  c.cand.assign(static_cast<std::size_t>(ew) * eh, 1);
  if (o.valid < 1.0) {
    const double rx = std::sqrt(o.valid / 3.14159) * ew * 1.1, ry = std::sqrt(o.valid / 3.14159) * eh * 1.1;
    const double cx = ew * (0.35 + 0.3 * u(rng)), cy = eh * (0.35 + 0.3 * u(rng));
    for (int y = 0; y < eh; ++y)
      for (int x = 0; x < ew; ++x) {
        const double dx = (x - cx) / rx, dy = (y - cy) / ry;
        c.cand[static_cast<std::size_t>(y) * ew + x] = dx * dx + dy * dy <= 1.0;
      }
  }
  const float norm = 1.0f / static_cast<float>(std::max(ew, eh));
  c.step = norm;
  const int r = patch / 2;
  auto map_x = [&](int x) { return ((x + 0.5) * ew / w - 0.5) * norm; };
  auto map_y = [&](int y) { return ((y + 0.5) * eh / h - 0.5) * norm; };
  for (int y = 0; y < h; y += 2)
    for (int x = 0; x < w; x += 2) {
      PatchSite p;
      p.x = x, p.y = y;
      p.x0 = std::max(-r, -x), p.x1 = std::min(r, w - 1 - x);
      p.y0 = std::max(-r, -y), p.y1 = std::min(r, h - 1 - y);
      double sx = 0, sy = 0;
      for (int dy = p.y0; dy <= p.y1; ++dy)
        for (int dx = p.x0; dx <= p.x1; ++dx)
          sx += map_x(x + dx) - dx * norm, sy += map_y(y + dy) - dy * norm;
      const double n = p.pixels(), mx = sx / n, my = sy / n;
      double spread = 0;
      for (int dy = p.y0; dy <= p.y1; ++dy)
        for (int dx = p.x0; dx <= p.x1; ++dx) {
          const double a = map_x(x + dx) - dx * norm - mx, b = map_y(y + dy) - dy * norm - my;
          spread += a * a + b * b;
        }
      p.cx = static_cast<float>(mx), p.cy = static_cast<float>(my), p.spread = static_cast<float>(spread);
      const SearchWindow full{-p.x0, -p.y0, ew - 1 - p.x1, eh - 1 - p.y1};
      std::int32_t pv = -1;
      int mx_px = static_cast<int>(full.x0 + u(rng) * (full.x1 - full.x0 + 1));
      int my_px = static_cast<int>(full.y0 + u(rng) * (full.y1 - full.y0 + 1));
      mx_px = std::min(mx_px, full.x1), my_px = std::min(my_px, full.y1);
      if (u(rng) < o.prev) pv = my_px * ew + mx_px;
      SearchWindow win = full;
      if (o.windows) {
        // window_around() of synthesis_steps.cpp: sides √0.2 of the exemplar's, shifted inside the full one.
        const double side = std::sqrt(0.2);
        const int ww = std::clamp(static_cast<int>(std::lround(side * ew)), 1, full.x1 - full.x0 + 1);
        const int wh = std::clamp(static_cast<int>(std::lround(side * eh)), 1, full.y1 - full.y0 + 1);
        win.x0 = std::clamp(mx_px - ww / 2, full.x0, full.x1 - ww + 1);
        win.y0 = std::clamp(my_px - wh / 2, full.y0, full.y1 - wh + 1);
        win.x1 = win.x0 + ww - 1;
        win.y1 = win.y0 + wh - 1;
      }
      c.sites.push_back(p);
      c.windows.push_back(win);
      c.prev.push_back(pv);
    }
  c.counts.assign(static_cast<std::size_t>(ew) * eh, 0);
  if (o.counts) {
    for (auto& t : c.counts)
      if (u(rng) < 0.3) t = static_cast<std::int32_t>(u(rng) * 4);
    for (std::int32_t p : c.prev)
      if (p >= 0) c.counts[p] = std::max(c.counts[p], 1);  // a previous match is in use
  } else {
    c.beta = 0.0f;
  }
  return c;
}

inline std::vector<Match> search(retarget::SynthesisBackend& b, const NnCase& c) {
  std::vector<Match> m(c.sites.size());
  b.begin_level(c.level(), {});
  b.nearest_neighbours(c.request(), m, {});
  return m;
}

}  // namespace cuda_test
