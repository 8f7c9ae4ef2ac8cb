// The steps of the synthesis (see synthesis_steps.hpp): everything that decides what is searched
// (sites, windows, counts, weights) and everything that is reported (energies, displacements) is
// computed here, once, for every backend.
//
// Memory: full-resolution inputs are used in place, not copied (a fresh 8 MB buffer costs tens of
// milliseconds in page faults, time in which a stop request would go unnoticed).
#include "synthesis_steps.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <opencv2/imgproc.hpp>
#include <string>
#include <vector>

#include "band_sums.hpp"
#include "cv_bridge.hpp"
#include "image_resizing.hpp"
#include "retarget/error.hpp"
#include "synthesis_internal.hpp"

namespace retarget::detail {

namespace {

[[noreturn]] void usage(const std::string& message) {
  throw Error(ErrorKind::usage, message);
}

std::string size_str(int w, int h) {
  return std::to_string(w) + "x" + std::to_string(h);
}

bool is_rgb_f32(const Image& image) {
  return image.channels() == 3 && image.type() == SampleType::f32;
}

// RGB f32 copy of a 1-, 3- or 4-channel image of any sample type.
Image to_rgb_f32(const Image& image, const char* what) {
  const int c = image.channels();
  if (c == 2) usage(std::string(what) + " has 2 channels; expected 1 (grey), 3 (RGB) or 4 (RGBA)");
  const Image f = convert(image, SampleType::f32);
  if (c == 3) return f;
  Image rgb(f.width(), f.height(), 3, SampleType::f32);
  for (int y = 0; y < f.height(); ++y) {
    const float* s = f.row<float>(y);
    float* d = rgb.row<float>(y);
    for (int x = 0; x < f.width(); ++x)
      for (int k = 0; k < 3; ++k) d[3 * x + k] = s[c * x + (c == 1 ? 0 : k)];
  }
  return rgb;
}

// The input as RGB f32: itself when it already is, else a converted copy kept in `store`.
const Image& rgb_f32(const Image& image, Image& store, const char* what) {
  if (image.empty()) usage(std::string(what) + " is empty");
  if (is_rgb_f32(image)) return image;
  store = to_rgb_f32(image, what);
  return store;
}

// A mask as 1-channel u8, 255 in T (sample >= half the full scale), 0 elsewhere; empty stays empty
// (= all T).
Image binary_mask(const Image& mask, int w, int h, const char* what) {
  if (mask.empty()) return {};
  if (mask.channels() != 1 || mask.width() != w || mask.height() != h)
    usage(std::string(what) + " is " + size_str(mask.width(), mask.height()) + "x" +
          std::to_string(mask.channels()) + "; expected 1 channel of " + size_str(w, h));
  Image m(w, h, 1, SampleType::u8);
  for (int y = 0; y < h; ++y) {
    std::uint8_t* d = m.row<std::uint8_t>(y);
    for (int x = 0; x < w; ++x) {
      bool t = false;
      switch (mask.type()) {
        case SampleType::u8: t = mask.row<std::uint8_t>(y)[x] >= 128; break;
        case SampleType::u16: t = mask.row<std::uint16_t>(y)[x] >= 32768; break;
        case SampleType::f32: t = mask.row<float>(y)[x] >= 0.5f; break;
      }
      d[x] = t ? 255 : 0;
    }
  }
  return m;
}

// `mask` (empty = all set) minus `keep` (empty = none), as a 0/255 mask of w x h; empty when
// nothing is taken away from an empty mask.
Image without(const Image& mask, const Image& keep, int w, int h) {
  if (keep.empty()) return mask;
  Image out(w, h, 1, SampleType::u8);
  for (int y = 0; y < h; ++y) {
    const std::uint8_t* k = keep.row<std::uint8_t>(y);
    const std::uint8_t* m = mask.empty() ? nullptr : mask.row<std::uint8_t>(y);
    std::uint8_t* d = out.row<std::uint8_t>(y);
    for (int x = 0; x < w; ++x) d[x] = (!m || m[x]) && !k[x] ? 255 : 0;
  }
  return out;
}

// A binary mask at w x h as 0/1 bytes: area-averaged, then at least half T (or, with `any`, some
// T). An empty mask is all T.
std::vector<std::uint8_t> level_mask(const Image& full, int w, int h, bool any) {
  std::vector<std::uint8_t> out(static_cast<std::size_t>(w) * h, 1);
  if (full.empty()) return out;
  const Image small =
      full.width() == w && full.height() == h ? Image() : detail::resized(full, w, h, cv::INTER_AREA);
  const Image& m = small.empty() ? full : small;
  for (int y = 0; y < h; ++y) {
    const std::uint8_t* s = m.row<std::uint8_t>(y);
    for (int x = 0; x < w; ++x) out[static_cast<std::size_t>(y) * w + x] = any ? s[x] > 0 : s[x] >= 128;
  }
  return out;
}

// A 0/1 byte mask as a view (the backends only read it).
ImageView byte_view(const std::vector<std::uint8_t>& bytes, int w, int h) {
  return {const_cast<std::uint8_t*>(bytes.data()), w, h, 1, SampleType::u8, static_cast<std::size_t>(w)};
}

std::size_t count_set(const Image& mask) {
  std::size_t t = 0;
  for (int y = 0; y < mask.height(); ++y)
    for (int x = 0; x < mask.width(); ++x) t += mask.row<std::uint8_t>(y)[x] != 0;
  return t;
}

bool any_set(const Image& mask) {
  for (int y = 0; y < mask.height(); ++y)
    for (int x = 0; x < mask.width(); ++x)
      if (mask.row<std::uint8_t>(y)[x]) return true;
  return false;
}

// The match of fine site i from the coarser level's: the coarse site nearest to where the fine
// site's centre falls, shifted by that offset inside its patch, scaled to the finer exemplar and
// clamped into the site's full window. Sites no coarse site reaches take the exemplar patch at
// their BackwardMap coordinate.
std::int32_t upsample_site(const Coarse& c, const Sites& fine, const Level& lv, int r, int spacing,
                           std::size_t i) {
  const PatchSite& f = fine.list[i];
  const double pcx = (f.x + 0.5) * c.width / lv.w - 0.5, pcy = (f.y + 0.5) * c.height / lv.h - 0.5;
  const int cx = std::clamp(static_cast<int>(std::lround(pcx)), 0, c.width - 1);
  const int cy = std::clamp(static_cast<int>(std::lround(pcy)), 0, c.height - 1);
  int best = -1, best_d = std::numeric_limits<int>::max();
  // A cell's patch may sit up to r from the cell (whole_patches), hence the 2r reach.
  const int gx0 = std::max(0, (cx - 2 * r + spacing - 1) / spacing);
  const int gx1 = std::min(c.sites.grid_width - 1, (cx + 2 * r) / spacing);
  const int gy0 = std::max(0, (cy - 2 * r + spacing - 1) / spacing);
  const int gy1 = std::min(c.sites.grid_height - 1, (cy + 2 * r) / spacing);
  for (int gy = gy0; gy <= gy1; ++gy)
    for (int gx = gx0; gx <= gx1; ++gx) {
      const std::int32_t si = c.sites.grid[static_cast<std::size_t>(gy) * c.sites.grid_width + gx];
      if (si < 0) continue;
      const PatchSite& s = c.sites.list[si];
      const int d = (s.x - cx) * (s.x - cx) + (s.y - cy) * (s.y - cy);
      if (d < best_d) best_d = d, best = si;
    }
  double fx, fy;
  if (best >= 0) {
    const PatchSite& s = c.sites.list[best];
    const std::int32_t q = c.matches[best].index;
    const double ecx = q % c.exemplar_width + (pcx - s.x), ecy = q / c.exemplar_width + (pcy - s.y);
    fx = (ecx + 0.5) * lv.ew / c.exemplar_width - 0.5;
    fy = (ecy + 0.5) * lv.eh / c.exemplar_height - 0.5;
  } else {
    fx = (f.cx - lv.origin_x) / lv.step_x;
    fy = (f.cy - lv.origin_y) / lv.step_y;
  }
  const SearchWindow& full = fine.full[i];
  const int qx = static_cast<int>(std::clamp<double>(std::round(fx), full.x0, full.x1));
  const int qy = static_cast<int>(std::clamp<double>(std::round(fy), full.y0, full.y1));
  return qy * lv.ew + qx;
}

// A window of area fraction f of the exemplar (sides √f·W x √f·H) centred on the match, shifted
// inside the site's full window.
SearchWindow window_around(const SearchWindow& full, int mx, int my, float f, int ew, int eh) {
  const float side = std::sqrt(f);
  const int ww = std::clamp(static_cast<int>(std::lround(side * ew)), 1, full.x1 - full.x0 + 1);
  const int wh = std::clamp(static_cast<int>(std::lround(side * eh)), 1, full.y1 - full.y0 + 1);
  SearchWindow w;
  w.x0 = std::clamp(mx - ww / 2, full.x0, full.x1 - ww + 1);
  w.y0 = std::clamp(my - wh / 2, full.y0, full.y1 - wh + 1);
  w.x1 = w.x0 + ww - 1;
  w.y1 = w.y0 + wh - 1;
  return w;
}

// The centres within `radius` of the match (both axes) that lie in the site's full window; the
// match itself always does, so the M-step of a refinement level never raises the energy (Eq. 4).
SearchWindow window_local(const SearchWindow& full, int mx, int my, int radius) {
  return {std::max(full.x0, mx - radius), std::max(full.y0, my - radius), std::min(full.x1, mx + radius),
          std::min(full.y1, my + radius)};
}

// M(Z_p; Z_q) / μ of Eq. 3 for the current output, in double: the energy every backend
// reports, computed by this one piece of code.
double site_distance(const Level& lv, const Image& out, const PatchSite& s, std::int32_t q, float omega) {
  const int qx = q % lv.ew, qy = q / lv.ew;
  double colour = 0;
  for (int dy = s.y0; dy <= s.y1; ++dy) {
    const float* o = out.row<float>(s.y + dy) + 3 * (s.x + s.x0);
    const float* e = lv.exemplar->row<float>(qy + dy) + 3 * (qx + s.x0);
    for (int i = 0; i < 3 * (s.x1 - s.x0 + 1); ++i) {
      const double d = static_cast<double>(o[i]) - e[i];
      colour += d * d;
    }
  }
  const float spatial = detail::spatial_term(s, lv.origin_x + qx * lv.step_x, lv.origin_y + qy * lv.step_y);
  return colour + static_cast<double>(omega) * spatial;
}

// The energy sums over sites, in parallel bands of 2048 sites (detail::band_sums: the same bits
// whatever the thread count; a 2048-px level has 350k sites, 0.2 s of serial work per pass).
template <std::size_t N, class Body>
std::array<double, N> sum_over_sites(std::size_t count, const Body& body) {
  return detail::band_sums<N>(count, 2048, body);
}

}  // namespace

CheckedInputs::CheckedInputs(const SynthesisInput& input, const SynthesisOptions& options,
                             const JobControl& job) {
  exemplar = &rgb_f32(input.exemplar, exemplar_store_, "synthesis exemplar");
  job.check_cancel();
  initial = &rgb_f32(input.initial, initial_store_, "synthesis initial result");
  job.check_cancel();
  ew = exemplar->width(), eh = exemplar->height();
  w = initial->width(), h = initial->height();
  if (ew < options.patch_size || eh < options.patch_size)
    usage("synthesis exemplar " + size_str(ew, eh) + " is smaller than a " +
          std::to_string(options.patch_size) + "x" + std::to_string(options.patch_size) + " patch");
  const Image& bmap = input.backward_map;
  if (bmap.channels() != 2 || bmap.type() != SampleType::f32 || bmap.width() != w || bmap.height() != h)
    usage("synthesis backward map is " + size_str(bmap.width(), bmap.height()) + "x" +
          std::to_string(bmap.channels()) + "; expected 2-channel f32 of " + size_str(w, h));
  for (int y = 0; y < h; ++y) {
    if ((y & 63) == 0) job.check_cancel();
    const float* s = bmap.row<float>(y);
    for (int i = 0; i < 2 * w; ++i)
      if (!std::isfinite(s[i]))
        throw Error(ErrorKind::bad_input, "synthesis backward map has a non-finite value at (" +
                                              std::to_string(i / 2) + ", " + std::to_string(y) + ")");
  }
  backward_map = &bmap;
}

Regions synthesis_regions(const SynthesisInput& input, const CheckedInputs& in, float whole_image_threshold,
                          const JobControl& job) {
  const int ew = in.ew, eh = in.eh, w = in.w, h = in.h;
  Regions r;
  r.exemplar = binary_mask(input.exemplar_mask, ew, eh, "synthesis exemplar mask");
  r.output = binary_mask(input.initial_mask, w, h, "synthesis initial mask");
  const Image ex_keep = binary_mask(input.exemplar_keep, ew, eh, "synthesis exemplar keep mask");
  const Image out_keep = binary_mask(input.initial_keep, w, h, "synthesis initial keep mask");
  job.check_cancel();

  if (!r.exemplar.empty())
    r.t_fraction = static_cast<double>(count_set(r.exemplar)) / (static_cast<double>(ew) * eh);
  if (r.t_fraction == 0.0) usage("synthesis exemplar mask has no T-region pixels");
  r.whole_image = r.t_fraction > whole_image_threshold;
  if (r.whole_image) {
    r.exemplar = Image();
    r.output = Image();
  }
  // The whole-image rule synthesizes everything but the kept objects: they stay where the plan
  // put them, as boundary conditions, and no patch of theirs is copied elsewhere.
  r.exemplar = without(r.exemplar, ex_keep, ew, eh);
  r.output = without(r.output, out_keep, w, h);
  if (!ex_keep.empty() && count_set(r.exemplar) == 0)
    usage("synthesis exemplar has no pixels to copy outside the kept objects");
  r.nothing_to_synthesize = !r.output.empty() && !any_set(r.output);
  return r;
}

int level_size(int n, int shift) {
  return std::max(1, static_cast<int>(std::lround(std::ldexp(static_cast<double>(n), -shift))));
}

LevelPlan plan_levels(int ew, int eh, const SynthesisOptions& options) {
  LevelPlan p;
  // Refinement levels: halvings of the photo until the exemplar's larger side is at most
  // exhaustive_max_side (none for the paper's sizes), but never below two patches on a side.
  while (std::max(level_size(ew, p.refine), level_size(eh, p.refine)) > options.exhaustive_max_side &&
         std::min(level_size(ew, p.refine + 1), level_size(eh, p.refine + 1)) >= 2 * options.patch_size)
    ++p.refine;
  // Levels whose exemplar would be under two patches on a side are dropped from the coarse end;
  // the per-level options are then read from their fine end.
  p.levels = options.levels;
  while (p.levels > 1 && std::min(level_size(ew, p.refine + p.levels - 1),
                                  level_size(eh, p.refine + p.levels - 1)) < 2 * options.patch_size)
    --p.levels;
  p.total = p.levels + p.refine;
  p.first_option = options.levels - p.levels;

  // Each level's share: its sites (4x per finer level) times its iterations, close to the
  // measured times, so that a large photo's refinement levels do not stall the bar.
  p.progress_from.assign(static_cast<std::size_t>(p.total) + 1, 0.0);
  for (int l = 0; l < p.total; ++l) {
    const int its = p.refining(l) ? options.refine_iterations : options.max_iterations[p.option_index(l)];
    p.progress_from[l + 1] = p.progress_from[l] + std::ldexp(static_cast<double>(its), -2 * p.shift(l));
  }
  for (double& f : p.progress_from) f /= p.progress_from[p.total];
  return p;
}

Level::Level(const CheckedInputs& in, const Regions& regions, const LevelPlan& plan, int l,
             const JobControl& job) {
  const int shift = plan.shift(l);
  index = plan.option_index(l);
  ew = level_size(in.ew, shift);
  eh = level_size(in.eh, shift);
  w = level_size(in.w, shift);
  h = level_size(in.h, shift);
  norm = 1.0f / static_cast<float>(std::max(in.ew, in.eh));  // normalized coordinates
  auto at_level = [](const Image& full, int lw, int lh, Image& store) -> const Image* {
    if (full.width() == lw && full.height() == lh) return &full;
    store = detail::resized(full, lw, lh, cv::INTER_AREA);
    return &store;
  };
  exemplar = at_level(*in.exemplar, ew, eh, exemplar_store_);
  initial = at_level(*in.initial, w, h, initial_store_);
  coords = at_level(*in.backward_map, w, h, coords_store_);
  candidates = level_mask(regions.exemplar, ew, eh, false);
  if (std::find(candidates.begin(), candidates.end(), 1) == candidates.end())
    candidates = level_mask(regions.exemplar, ew, eh, true);  // a thin T-region vanished here
  mask = level_mask(regions.output, w, h, false);
  // Area averaging maps exemplar pixel i of this level to the centre of its footprint,
  // (i + 0.5)·(W / W_l) − 0.5 full-resolution pixels: the same place the averaged BackwardMap
  // of an identity plan puts it.
  step_x = static_cast<float>(in.ew) / ew * norm;
  step_y = static_cast<float>(in.eh) / eh * norm;
  origin_x = (0.5f * static_cast<float>(in.ew) / ew - 0.5f) * norm;
  origin_y = (0.5f * static_cast<float>(in.eh) / eh - 0.5f) * norm;
  job.check_cancel();
}

ExemplarLevel Level::exemplar_level(int patch_size) {
  ExemplarLevel el;
  el.colour = exemplar->view();
  el.candidates = byte_view(candidates, ew, eh);
  el.origin_x = origin_x;
  el.origin_y = origin_y;
  el.step_x = step_x;
  el.step_y = step_y;
  el.patch_size = patch_size;
  return el;
}

LevelState::LevelState(const Level& lv, const Sites& sites)
    : out(*lv.initial),
      counts(static_cast<std::size_t>(lv.ew) * lv.eh, 0),
      prev(sites.list.size(), -1),
      weights(sites.list.size(), 1.0f),
      start_weight(sites.list.size(), 1.0),
      prev_distance(sites.list.size(), 0.0),
      distance(sites.list.size()),
      matches(sites.list.size()),
      windows(sites.list.size()) {}

VoteRequest vote_request(const Level& lv, const Sites& sites, LevelState& st, std::span<const Match> matches,
                         int spacing) {
  VoteRequest vr;
  vr.output = st.out.view();
  vr.mask = byte_view(lv.mask, lv.w, lv.h);
  vr.sites = sites.list;
  vr.matches = matches;
  vr.weights = st.weights;
  vr.site_grid = sites.grid;
  vr.grid_width = sites.grid_width;
  vr.grid_height = sites.grid_height;
  vr.spacing = spacing;
  return vr;
}

void seed_from_coarser(const Coarse& coarse, const Image& previous_output, const Level& lv,
                       const Sites& sites, bool refining, const SynthesisOptions& options,
                       SynthesisBackend& backend, LevelState& st, const JobControl& job) {
  if (previous_output.empty()) return;
  const std::size_t ns = sites.list.size();
  const bool from_matches = options.upsample_matches && !coarse.matches.empty();
  if (from_matches || refining)
    st.prev = upsample(coarse, sites, lv, options.patch_size / 2, options.spacing, job);
  if (from_matches) {
    std::vector<Match> seeded(ns);
    for (std::size_t i = 0; i < ns; ++i) seeded[i].index = st.prev[i];
    backend.vote(vote_request(lv, sites, st, seeded, options.spacing), job);
  } else {
    const Image up = detail::resized(previous_output, lv.w, lv.h, cv::INTER_LINEAR);
    for (int y = 0; y < lv.h; ++y)
      for (int x = 0; x < lv.w; ++x)
        if (lv.mask[static_cast<std::size_t>(y) * lv.w + x])
          std::copy_n(up.row<float>(y) + 3 * x, 3, st.out.row<float>(y) + 3 * x);
  }
}

void choose_windows(const Level& lv, const Sites& sites, bool refining, int k, float fraction,
                    int refine_radius, LevelState& st) {
  for (std::size_t i = 0; i < sites.list.size(); ++i) {
    const int mx = st.prev[i] % lv.ew, my = st.prev[i] / lv.ew;
    if (refining)
      st.windows[i] = window_local(sites.full[i], mx, my, refine_radius);
    else if (k == 0 || fraction >= 1.0f)
      st.windows[i] = sites.full[i];
    else
      st.windows[i] = window_around(sites.full[i], mx, my, fraction, lv.ew, lv.eh);
  }
}

int m_step(const Level& lv, const Sites& sites, const std::vector<std::vector<std::size_t>>& groups,
           float omega, float beta, SynthesisBackend& backend, LevelState& st, const JobControl& job) {
  // t_q = how many sites use exemplar patch q now; a site's own current use is not counted
  // against it (else every used patch would be abandoned at the next step). μ_p, the weight of
  // site p in the energy (Eq. 4) and in the E-step, is the penalty it searched under;
  // start_weight the same penalty for its previous match.
  std::fill(st.counts.begin(), st.counts.end(), 0);
  for (std::size_t i = 0; i < sites.list.size(); ++i)
    if (st.prev[i] >= 0) ++st.counts[st.prev[i]];
  std::vector<PatchSite> g_sites;
  std::vector<SearchWindow> g_windows;
  std::vector<std::int32_t> g_prev;
  std::vector<Match> g_matches;
  int changed = 0;
  for (const auto& group : groups) {
    if (group.empty()) continue;
    g_sites.clear();
    g_windows.clear();
    g_prev.clear();
    for (std::size_t i : group) {
      g_sites.push_back(sites.list[i]);
      g_windows.push_back(st.windows[i]);
      g_prev.push_back(st.prev[i]);
    }
    g_matches.assign(group.size(), Match{});
    SearchRequest sr;
    sr.output = st.out.view();
    sr.sites = g_sites;
    sr.windows = g_windows;
    sr.previous = g_prev;
    sr.counts = st.counts;
    sr.omega = omega;
    sr.beta = beta;
    backend.nearest_neighbours(sr, g_matches, job);
    for (std::size_t j = 0; j < group.size(); ++j) {
      const std::size_t i = group[j];
      const std::int32_t q = g_matches[j].index;
      if (q < 0 || q >= lv.ew * lv.eh)
        throw Error(ErrorKind::internal, "synthesis backend returned no match");
      st.matches[i] = g_matches[j];
      st.weights[i] = 1.0f + beta * static_cast<float>(std::max(st.counts[q] - (q == st.prev[i] ? 1 : 0), 0));
      if (st.prev[i] >= 0) st.start_weight[i] = 1.0 + beta * std::max(st.counts[st.prev[i]] - 1, 0);
      changed += q != st.prev[i];
    }
    for (std::size_t i : group) {
      if (st.prev[i] >= 0) --st.counts[st.prev[i]];
      ++st.counts[st.matches[i].index];
    }
  }
  return changed;
}

double search_energy(const Level& lv, const Sites& sites, const LevelState& st, float omega) {
  return sum_over_sites<1>(sites.list.size(), [&](std::size_t first, std::size_t last) {
    std::array<double, 1> sum{};
    for (std::size_t i = first; i < last; ++i)
      sum[0] += st.weights[i] * site_distance(lv, st.out, sites.list[i], st.matches[i].index, omega);
    return sum;
  })[0];
}

IterationEnergies iteration_energies(const Level& lv, const Sites& sites, LevelState& st, int k,
                                     float omega) {
  const auto sums = sum_over_sites<3>(sites.list.size(), [&](std::size_t first, std::size_t last) {
    std::array<double, 3> sum{};  // energy, start, displacement
    for (std::size_t i = first; i < last; ++i) {
      const std::int32_t q = st.matches[i].index;
      st.distance[i] = site_distance(lv, st.out, sites.list[i], q, omega);
      sum[0] += st.weights[i] * st.distance[i];
      if (k > 0) sum[1] += st.start_weight[i] * st.prev_distance[i];
      const double dx = lv.origin_x + (q % lv.ew) * lv.step_x - sites.list[i].cx;
      const double dy = lv.origin_y + (q / lv.ew) * lv.step_y - sites.list[i].cy;
      sum[2] += std::sqrt(dx * dx + dy * dy);
    }
    return sum;
  });
  return {sums[0], sums[1], sums[2]};
}

Sites make_sites(const Level& lv, const SynthesisOptions& o, const JobControl& job) {
  Sites s;
  const int w = lv.w, h = lv.h;
  const int r = o.patch_size / 2, sp = o.spacing;
  s.grid_width = (w - 1) / sp + 1;
  s.grid_height = (h - 1) / sp + 1;
  s.grid.assign(static_cast<std::size_t>(s.grid_width) * s.grid_height, -1);
  // Where grid cell g puts its patch centre along an axis of length n, or -1 for no patch.
  auto centre = [&](int g, int n) {
    if (!o.whole_patches || n < 2 * r + 1) return g * sp;
    const int c = std::clamp(g * sp, r, n - 1 - r);
    return g > 0 && std::clamp((g - 1) * sp, r, n - 1 - r) == c ? -1 : c;
  };
  for (int gy = 0; gy < s.grid_height; ++gy) {
    if ((gy & 15) == 0) job.check_cancel();
    const int cy = centre(gy, h);
    if (cy < 0) continue;
    for (int gx = 0; gx < s.grid_width; ++gx) {
      const int cx = centre(gx, w);
      if (cx < 0) continue;
      PatchSite p;
      p.x = cx;
      p.y = cy;
      p.x0 = std::max(-r, -p.x);
      p.x1 = std::min(r, w - 1 - p.x);
      p.y0 = std::max(-r, -p.y);
      p.y1 = std::min(r, h - 1 - p.y);
      bool touches_t = false;
      for (int dy = p.y0; dy <= p.y1 && !touches_t; ++dy)
        for (int dx = p.x0; dx <= p.x1; ++dx)
          if (lv.mask[static_cast<std::size_t>(p.y + dy) * w + p.x + dx]) {
            touches_t = true;
            break;
          }
      if (!touches_t) continue;
      // ȳ = mean of x_p(p+d) − d·step, spread = Σ‖·−ȳ‖² (two passes in double for accuracy).
      double sx = 0, sy = 0;
      for (int dy = p.y0; dy <= p.y1; ++dy) {
        const float* c = lv.coords->row<float>(p.y + dy);
        for (int dx = p.x0; dx <= p.x1; ++dx) {
          sx += static_cast<double>(c[2 * (p.x + dx)]) * lv.norm - static_cast<double>(dx) * lv.step_x;
          sy += static_cast<double>(c[2 * (p.x + dx) + 1]) * lv.norm - static_cast<double>(dy) * lv.step_y;
        }
      }
      const double n = p.pixels(), mx = sx / n, my = sy / n;
      double spread = 0;
      for (int dy = p.y0; dy <= p.y1; ++dy) {
        const float* c = lv.coords->row<float>(p.y + dy);
        for (int dx = p.x0; dx <= p.x1; ++dx) {
          const double ex =
              static_cast<double>(c[2 * (p.x + dx)]) * lv.norm - static_cast<double>(dx) * lv.step_x - mx;
          const double ey =
              static_cast<double>(c[2 * (p.x + dx) + 1]) * lv.norm - static_cast<double>(dy) * lv.step_y - my;
          spread += ex * ex + ey * ey;
        }
      }
      p.cx = static_cast<float>(mx);
      p.cy = static_cast<float>(my);
      p.spread = static_cast<float>(spread);
      s.grid[static_cast<std::size_t>(gy) * s.grid_width + gx] = static_cast<std::int32_t>(s.list.size());
      s.list.push_back(p);
      s.full.push_back({-p.x0, -p.y0, lv.ew - 1 - p.x1, lv.eh - 1 - p.y1});
    }
  }
  return s;
}

// Matches for all the sites of a finer level. Each depends on its site alone, so bands of sites
// run on OpenCV's thread pool (at 2048 px the serial loop took 53 ms, ~5% of a GPU synthesis).
std::vector<std::int32_t> upsample(const Coarse& c, const Sites& fine, const Level& lv, int r, int spacing,
                                   const JobControl& job) {
  std::vector<std::int32_t> out(fine.list.size());
  constexpr int kBand = 4096;
  const int bands = static_cast<int>((fine.list.size() + kBand - 1) / kBand);
  cv::parallel_for_(cv::Range(0, bands), [&](const cv::Range& range) {
    for (int b = range.start; b < range.end && !job.stop_requested(); ++b) {
      const std::size_t end = std::min(fine.list.size(), static_cast<std::size_t>(b + 1) * kBand);
      for (std::size_t i = static_cast<std::size_t>(b) * kBand; i < end; ++i)
        out[i] = upsample_site(c, fine, lv, r, spacing, i);
    }
  });
  job.check_cancel();
  return out;
}

std::vector<std::vector<std::size_t>> penalty_groups(const Sites& sites, int groups, int spacing,
                                                     std::uint64_t seed) {
  std::vector<std::vector<std::size_t>> out(static_cast<std::size_t>(groups));
  const auto salt = static_cast<std::uint32_t>((seed - 1) * 0x9E3779B97F4A7C15ull >> 32);
  for (std::size_t i = 0; i < sites.list.size(); ++i) {
    std::uint32_t hsh = static_cast<std::uint32_t>(sites.list[i].x / spacing) * 0x9E3779B1u ^
                        (static_cast<std::uint32_t>(sites.list[i].y / spacing) + 0x7F4A7C15u) * 0x85EBCA77u;
    hsh ^= salt;
    hsh ^= hsh >> 15;
    hsh *= 0x2C1B3C6Du;
    hsh ^= hsh >> 13;
    out[hsh % static_cast<std::uint32_t>(groups)].push_back(i);
  }
  return out;
}

}  // namespace retarget::detail
