// F-MultiOp: planning a resize as a mix of cropping, seam carving and homogeneous scaling
// (Dong, Bao, Zhang, Paul, "Fast multi-operator image resizing and evaluation", JCST 27(1), 2012),
// plus the single-operator plans (scale, crop, seam) that share its machinery.
//
// The search, per axis that changes (the width first, then the height of the result):
//  - The change D (pixels) is split into a crop amount c, a seam amount k and a scale amount s,
//    c + k + s = D, on the grid c = i/n D, k = j/n D (i + j <= n, n = search_steps; c = 0 when
//    enlarging, where the seams are inserted in steps of at most 2x).
//  - Every split is evaluated on a working copy whose long side is at most search_max_side:
//      cost = D_dcd(source, candidate) + energy_weight * (L_crop + L_seam + L_scale)
//    with the losses as fractions of the significance mass of the axis' input:
//      L_crop  = mass outside the crop window (the window keeping the most mass),
//      L_seam  = mass on the removed (or duplicated) seam pixels,
//      L_scale = |1 - r| * (mass left when scaling starts, each pixel's times scale_distortion, or
//                texture_scale_distortion in the T-region), r the scale factor: a squeezed pixel
//                loses that share of what a removed one does.
//    D_dcd compares dominant-colour percentages (dominant_colours.hpp): a k-means palette of the
//    source in CIELAB, the share of pixels nearest each colour in the source and in the
//    candidate, D = sqrt((p-q)^T A (p-q)). Scaling is taken to keep the percentages (area
//    resampling does, up to blending at edges), so a candidate's percentages are those of its
//    crop window minus (plus) its seam pixels and need no candidate image at all.
//  - The seams are found incrementally: once per crop amount, up to the largest seam count any
//    split with that crop needs; L_seam and the percentages of every smaller count are prefix
//    sums along the way. A search therefore costs about (n+1)/2 seam-carving runs of the copy.
//  - The height search runs on the width's chosen result (crop and seams replayed on the copy's
//    pixels, significance and palette labels), and its cost adds the width's losses, so the
//    cost of the final split is that of the whole plan. The search is greedy over the two axes,
//    so the pure plans (all scale, all crop, all seams on both axes) are evaluated as well and
//    win when they are cheaper: the plan's cost is never above that of any single operator.
// The real plan is then built at full resolution with the chosen fractions: the crop window
// chosen on the full-resolution significance, seams found on the full-resolution cropped image,
// and one final ScaleOp to the target (scaling both axes at the end resamples the photo once).
// Every plan_retarget method stores this cost in plan.cost, so the methods can be compared.
#include "retarget/multiop.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <exception>
#include <map>
#include <mutex>
#include <opencv2/core/utility.hpp>
#include <opencv2/imgproc.hpp>
#include <optional>
#include <string>
#include <vector>

#include "cv_bridge.hpp"
#include "dominant_colours.hpp"
#include "image_resizing.hpp"
#include "retarget/error.hpp"
#include "seam_kernels.hpp"

namespace retarget {
namespace {

// --- Small image helpers ----------------------------------------------------------------------

Image transposed(const Image& src) {
  Image out(src.height(), src.width(), src.channels(), src.type());
  cv::Mat dst = detail::as_mat(out);
  cv::transpose(detail::as_mat(src), dst);
  return out;
}

// Transposes the mask, or keeps it empty.
Image transposed_mask(const Image& m) {
  return m.empty() ? Image() : transposed(m);
}

Image crop_columns(const Image& src, int x0, int width) {
  if (x0 == 0 && width == src.width()) return src;
  Image out(width, src.height(), src.channels(), src.type());
  const std::size_t px = static_cast<std::size_t>(src.channels()) * sample_size(src.type());
  for (int y = 0; y < src.height(); ++y)
    std::memcpy(out.row<std::byte>(y), src.row<std::byte>(y) + px * x0, out.stride());
  return out;
}

// The sum of a non-negative f32 map.
double plain_mass(const Image& m) {
  double total = 0.0;
  for (int y = 0; y < m.height(); ++y) {
    const float* s = m.row<float>(y);
    for (int x = 0; x < m.width(); ++x) total += s[x];
  }
  return total;
}

double mass(const Image& sig) {
  double total = 0.0;
  for (int y = 0; y < sig.height(); ++y) {
    const float* s = sig.row<float>(y);
    for (int x = 0; x < sig.width(); ++x) total += std::clamp(s[x], 0.0f, 1.0f);
  }
  return total;
}

// The columns [first, last + 1) holding any pixel of a kept region; an empty span when none.
Span kept_extent(const Image& keep) {
  Span extent{0, 0};
  if (keep.empty()) return extent;
  int lo = keep.width(), hi = -1;
  for (int y = 0; y < keep.height(); ++y) {
    const std::uint8_t* k = keep.row<std::uint8_t>(y);
    for (int x = 0; x < keep.width(); ++x)
      if (k[x]) lo = std::min(lo, x), hi = std::max(hi, x);
  }
  if (hi >= lo) extent = {lo, hi + 1};
  return extent;
}

// Every column holding a pixel of a kept region, as sorted disjoint spans.
std::vector<Span> kept_columns(const Image& keep) {
  std::vector<bool> any(keep.width(), false);
  for (int y = 0; y < keep.height(); ++y) {
    const std::uint8_t* k = keep.row<std::uint8_t>(y);
    for (int x = 0; x < keep.width(); ++x)
      if (k[x]) any[x] = true;
  }
  std::vector<Span> spans;
  for (int x = 0; x < keep.width(); ++x) {
    if (!any[x]) continue;
    if (!spans.empty() && spans.back().end == x)
      spans.back().end = x + 1;
    else
      spans.push_back({x, x + 1});
  }
  return spans;
}

// Where a crop window of the working width may lie: it holds the columns `must` spans (regions it
// may not leave out), and neither of its edges falls inside a kept region's columns, so a region
// is either in the window whole or left out whole. cuts[x] (x = 0..w): an edge between columns
// x - 1 and x would cut a region.
struct CropRules {
  Span must;
  std::vector<bool> cuts;

  bool allows(int x0, int len) const {
    if (must.end > must.begin && (x0 > must.begin || x0 + len < must.end)) return false;
    return !cuts[static_cast<std::size_t>(x0)] && !cuts[static_cast<std::size_t>(x0 + len)];
  }
  // Whether any window of `len` columns is allowed.
  bool any(int len) const {
    const int w = static_cast<int>(cuts.size()) - 1;
    for (int x0 = 0; x0 + len <= w; ++x0)
      if (allows(x0, len)) return true;
    return false;
  }
};

// The rules of the regions of `uncut` (u8, may be empty: no rule) of which those of `must` may
// not be left out; a width of w columns.
CropRules crop_rules(const Image& uncut, const Image& must, int w) {
  CropRules r{kept_extent(must), std::vector<bool>(static_cast<std::size_t>(w) + 1, false)};
  if (uncut.empty()) return r;
  cv::Mat labels, stats, centroids;
  const int n =
      cv::connectedComponentsWithStats(detail::as_mat(uncut) != 0, labels, stats, centroids, 8, CV_32S);
  for (int i = 1; i < n; ++i) {
    const int x0 = stats.at<int>(i, cv::CC_STAT_LEFT), x1 = x0 + stats.at<int>(i, cv::CC_STAT_WIDTH);
    for (int x = x0 + 1; x < x1; ++x) r.cuts[static_cast<std::size_t>(x)] = true;
  }
  return r;
}

// Start of the allowed window of `len` columns that keeps the most significance; among (nearly)
// equal windows the one nearest the centre, so a uniform image is cropped symmetrically. The crop
// amounts are limited so that an allowed window exists.
int best_window(const Image& sig, int len, double& kept, const CropRules& rules) {
  const int w = sig.width();
  std::vector<double> prefix(w + 1, 0.0);
  std::vector<double> column(w, 0.0);
  for (int y = 0; y < sig.height(); ++y) {
    const float* s = sig.row<float>(y);
    for (int x = 0; x < w; ++x) column[x] += std::clamp(s[x], 0.0f, 1.0f);
  }
  for (int x = 0; x < w; ++x) prefix[x + 1] = prefix[x] + column[x];
  const double tolerance = 1e-9 * (prefix[w] + 1.0);
  const double centre = 0.5 * (w - len);
  int best = -1;
  double best_mass = -1.0;
  for (int x0 = 0; x0 + len <= w; ++x0) {
    if (!rules.allows(x0, len)) continue;
    const double m = prefix[x0 + len] - prefix[x0];
    if (best < 0 || m > best_mass + tolerance ||
        (m >= best_mass - tolerance && std::abs(x0 - centre) < std::abs(best - centre))) {
      best = x0;
      best_mass = std::max(m, best_mass);
    }
  }
  if (best < 0) throw Error(ErrorKind::internal, "best_window: no allowed crop window");
  kept = prefix[best + len] - prefix[best];
  return best;
}

// A sub-job that forwards the stop token and maps a stage's 0..1 into [from, to] of "plan".
JobControl sub_job(const JobControl& job, double from, double to) {
  JobControl sub;
  sub.stop = job.stop;
  if (job.on_progress)
    sub.on_progress = [&job, from, to](const Progress& p) {
      job.report({"plan", 0, p.iteration, 0.0, from + (to - from) * p.fraction});
    };
  return sub;
}

// The dominant colours of a search copy. The last one is kept and given again for the same copy:
// the editor's size slider plans one photo at every frame of a drag, and the k-means would be a
// quarter of such a plan. The copy is compared whole, so what comes back is what the k-means gives.
detail::Palette palette_of(const Image& lab, int count, const JobControl& job) {
  static std::mutex mutex;
  static Image last_lab;
  static int last_count = 0;
  static detail::Palette last;
  {
    const std::lock_guard lock(mutex);
    if (count == last_count && lab.width() == last_lab.width() && lab.height() == last_lab.height() &&
        std::memcmp(lab.data(), last_lab.data(), lab.size_bytes()) == 0)
      return last;
  }
  detail::Palette palette = detail::dominant_colours(lab, count, job);
  const std::lock_guard lock(mutex);
  last_lab = lab;
  last_count = count;
  last = palette;
  return palette;
}

// --- The working copy -------------------------------------------------------------------------

// What the search carries through the operators, oriented so that the changing axis is the width.
struct Work {
  Image rgb;     // the pixels (the seam finder's intensities), in the photo's type and channels
  Image sig;     // f32 significance
  Image labels;  // u8 nearest palette colour per pixel
  Image keep;    // u8 regions the crop must not cut (rigid ones and whole ones), or empty
  Image rigid;   // u8 rigid regions (seams cross whole ones first), or empty
  Image must;    // u8 regions of keep the crop may not leave out, or empty
  Image scaled;  // f32 what scaling distorts: significance times the scale distortion of its region

  int width() const { return sig.width(); }
  Work transposed() const {
    return {retarget::transposed(rgb),   retarget::transposed(sig), retarget::transposed(labels),
            transposed_mask(keep),       transposed_mask(rigid),    transposed_mask(must),
            retarget::transposed(scaled)};
  }
  Work cropped(int x0, int len) const {
    const auto crop = [&](const Image& m) { return m.empty() ? Image() : crop_columns(m, x0, len); };
    return {crop_columns(rgb, x0, len),
            crop_columns(sig, x0, len),
            crop_columns(labels, x0, len),
            crop(keep),
            crop(rigid),
            crop(must),
            crop_columns(scaled, x0, len)};
  }
  Work removed(const std::vector<Seam>& seams) const {
    const std::vector<Seam> source = seams_in_source(seams, rgb.width());
    const auto remove = [&](const Image& m) { return m.empty() ? Image() : remove_source_seams(m, source); };
    return {remove_source_seams(rgb, source),
            remove_source_seams(sig, source),
            remove_source_seams(labels, source),
            remove(keep),
            remove(rigid),
            remove(must),
            remove_source_seams(scaled, source)};
  }
  Work inserted(const std::vector<Seam>& source_seams) const {
    const auto insert = [&](const Image& m) {
      return m.empty() ? Image() : insert_seams(m, source_seams, Resample::nearest);
    };
    return {insert_seams(rgb, source_seams, Resample::linear),
            insert_seams(sig, source_seams, Resample::linear),
            insert_seams(labels, source_seams, Resample::nearest),
            insert(keep),
            insert(rigid),
            insert(must),
            insert_seams(scaled, source_seams, Resample::linear)};
  }
};

// The significance the seam finder sees: the rigid regions above everything else, so that when a
// whole region (protected, 1) spans the photo, seams cross it rather than a rigid piece.
Image seam_significance(const Image& sig, const Image& rigid) {
  if (rigid.empty()) return sig;
  Image s = sig;
  detail::as_mat(s).setTo(kRigidSignificance, detail::as_mat(rigid) != 0);
  return s;
}

// The seams of one crop amount, found up to the largest count needed, with what each one costs.
struct SeamRun {
  bool insert = false;
  // Removal: one list of sequential seams. Insertion: per step, the source seams of the image the
  // step started from (every step but the last takes all of its seams).
  std::vector<std::vector<Seam>> steps;
  std::vector<double> mass;                 // per seam: significance removed or duplicated
  std::vector<double> scaled;               // per seam: the same of Work::scaled
  std::vector<std::vector<double>> colour;  // per seam: pixels per palette colour
};

SeamRun run_seams(const Work& in, int count, bool insert, int palette_size, const SeamOptions& options,
                  const JobControl& job) {
  SeamRun run;
  run.insert = insert;
  const auto account = [&](const Work& w, const std::vector<Seam>& source) {
    for (const Seam& s : source) {
      double m = 0.0, sc = 0.0;
      std::vector<double> c(palette_size, 0.0);
      for (int y = 0; y < w.sig.height(); ++y) {
        m += std::clamp(w.sig.row<float>(y)[s[y]], 0.0f, 1.0f);
        sc += w.scaled.row<float>(y)[s[y]];
        c[w.labels.row<std::uint8_t>(y)[s[y]]] += 1.0;
      }
      run.mass.push_back(m);
      run.scaled.push_back(sc);
      run.colour.push_back(std::move(c));
    }
  };
  if (count == 0) return run;
  if (!insert) {
    run.steps.push_back(find_seams(in.rgb, seam_significance(in.sig, in.rigid), count, options, job));
    account(in, seams_in_source(run.steps[0], in.width()));
    return run;
  }
  Work current = in;
  for (int left = count; left > 0;) {
    const int n = std::min(left, current.width());
    run.steps.push_back(seams_in_source(
        find_seams(current.rgb, seam_significance(current.sig, current.rigid), n, options, job),
        current.width()));
    account(current, run.steps.back());
    left -= n;
    if (left > 0) current = current.inserted(run.steps.back());
  }
  return run;
}

// Replays the first `count` seams of a run.
Work replay_seams(const Work& in, const SeamRun& run, int count) {
  if (count == 0) return in;
  if (!run.insert) return in.removed(std::vector<Seam>(run.steps[0].begin(), run.steps[0].begin() + count));
  Work current = in;
  for (const auto& step : run.steps) {
    const int n = std::min<int>(count, static_cast<int>(step.size()));
    current = current.inserted(std::vector<Seam>(step.begin(), step.begin() + n));
    count -= n;
    if (count == 0) break;
  }
  return current;
}

// --- The search -------------------------------------------------------------------------------

struct GridPoint {
  int crop = 0, seams = 0;  // in steps of 1/n of the change; the rest scales
  bool operator==(const GridPoint&) const = default;
};

// What the cost of a plan is measured against, fixed for a whole planning run.
struct Context {
  detail::Palette palette;
  std::vector<double> source_colours;
  MultiOpOptions options;
};

struct Evaluated {
  GridPoint point;
  int crop = 0, seams = 0;  // working-copy pixels
  int window = 0;           // crop window start
  double loss = 0.0;        // L_crop + L_seam + L_scale of this axis
  double cost = 0.0;        // D_dcd + energy_weight * (losses of the axes so far)
};

struct AxisSearch {
  std::vector<Evaluated> points;
  std::map<int, SeamRun> runs;  // by crop amount
};

// Amounts of a grid point for a change of `change` pixels (negative: shrink) of a width `w`: the
// crop is reduced until a window its rules allow exists (scaling takes the rest).
void amounts(GridPoint g, int change, int steps, int w, const CropRules& rules, int& crop, int& seams) {
  const int d = std::abs(change);
  crop = change < 0 ? static_cast<int>(std::lround(static_cast<double>(g.crop) * d / steps)) : 0;
  crop = std::min(crop, w - (rules.must.end - rules.must.begin));
  while (crop > 0 && !rules.any(w - crop)) --crop;
  seams = std::min(static_cast<int>(std::lround(static_cast<double>(g.seams) * d / steps)), d - crop);
}

// Evaluates grid points for changing the width of `in` to `target`; `prior_loss` is the loss of
// the axes already planned.
AxisSearch search_axis(const Work& in, int target, const std::vector<GridPoint>& points, double prior_loss,
                       const Context& ctx, const JobControl& job, double from, double to) {
  const MultiOpOptions& opt = ctx.options;
  const int w = in.width(), change = target - w;
  const int k = ctx.palette.size();
  const double total = mass(in.sig), total_scaled = plain_mass(in.scaled);
  const double norm = total > 0.0 ? 1.0 / total : 0.0;
  const CropRules rules = crop_rules(in.keep, in.must, w);

  std::map<int, int> needed;  // crop amount -> most seams
  std::vector<Evaluated> evaluated;
  for (GridPoint g : points) {
    Evaluated e;
    e.point = g;
    amounts(g, change, opt.search_steps, w, rules, e.crop, e.seams);
    needed[e.crop] = std::max(needed[e.crop], e.seams);
    evaluated.push_back(e);
  }

  // Each crop amount's seams are independent of the others': found in parallel, each with the
  // job's stop token alone (progress is reported here, once all are found).
  struct Group {
    int crop = 0, most = 0, x0 = 0;
    double kept = 0.0, window_scaled = 0.0;
    std::vector<double> window_colours;
    SeamRun run;
  };
  std::vector<Group> groups;
  for (const auto& [crop, most] : needed) {
    groups.emplace_back();
    groups.back().crop = crop;
    groups.back().most = most;
  }
  job.report({"plan", 0, 0, 0.0, from});
  std::vector<std::exception_ptr> failed(groups.size());
  const JobControl quiet{job.stop, {}};
  cv::parallel_for_(cv::Range(0, static_cast<int>(groups.size())), [&](const cv::Range& r) {
    for (int i = r.start; i < r.end; ++i) {
      Group& g = groups[static_cast<std::size_t>(i)];
      try {
        quiet.check_cancel();
        g.kept = total;
        g.x0 = g.crop > 0 ? best_window(in.sig, w - g.crop, g.kept, rules) : 0;
        const Work window = in.cropped(g.x0, w - g.crop);
        g.window_scaled = g.crop > 0 ? plain_mass(window.scaled) : total_scaled;
        g.window_colours = detail::colour_histogram(window.labels, k);
        g.run = run_seams(window, g.most, change > 0, k, opt.seams, quiet);
      } catch (...) {
        failed[static_cast<std::size_t>(i)] = std::current_exception();
      }
    }
  });
  for (const std::exception_ptr& e : failed)
    if (e) std::rethrow_exception(e);
  job.report({"plan", 0, 0, 0.0, to});

  AxisSearch result;
  for (Group& g : groups) {
    const int crop = g.crop, most = g.most, x0 = g.x0;
    const double kept = g.kept, window_scaled = g.window_scaled;
    const std::vector<double>& window_colours = g.window_colours;
    SeamRun& run = result.runs[crop] = std::move(g.run);

    // Walk the seams once, taking the running sums at every count a point asks for.
    struct Sums {
      double mass = 0.0, scaled = 0.0;
      std::vector<double> colours;
    };
    std::map<int, Sums> at;  // by seam count
    for (const Evaluated& e : evaluated)
      if (e.crop == crop) at[e.seams];
    double seam_mass = 0.0, seam_scaled = 0.0;
    std::vector<double> colours = window_colours;
    const double sign = change > 0 ? 1.0 : -1.0;
    for (int i = 0;; ++i) {
      if (auto it = at.find(i); it != at.end()) it->second = {seam_mass, seam_scaled, colours};
      if (i == most) break;
      seam_mass += run.mass[i];
      seam_scaled += run.scaled[i];
      for (int c = 0; c < k; ++c) colours[c] += sign * run.colour[i][c];
    }
    for (Evaluated& e : evaluated) {
      if (e.crop != crop) continue;
      const Sums& sums = at[e.seams];
      const double removed = sums.mass;
      const std::vector<double>& cand_colours = sums.colours;
      e.window = x0;
      const int before_scale = w - crop + static_cast<int>(sign) * e.seams;
      const double left = window_scaled + sign * sums.scaled;  // what scaling distorts
      const double r = static_cast<double>(target) / before_scale;
      const double l_crop = (total - kept) * norm;
      const double l_seam = removed * norm;
      const double l_scale = std::abs(1.0 - r) * left * norm;
      e.loss = l_crop + l_seam + l_scale;
      e.cost = detail::dcd_distance(ctx.source_colours, cand_colours, ctx.palette) +
               opt.energy_weight * (prior_loss + e.loss);
    }
  }
  result.points = std::move(evaluated);
  return result;
}

Work replay_point(const Work& in, const AxisSearch& search, const Evaluated& e) {
  return replay_seams(in.cropped(e.window, in.width() - e.crop), search.runs.at(e.crop), e.seams);
}

const Evaluated& cheapest(const AxisSearch& s) {
  // Strictly cheaper wins, so ties go to the earliest point (pure scaling comes first).
  const Evaluated* best = &s.points.front();
  for (const Evaluated& e : s.points)
    if (e.cost < best->cost) best = &e;
  return *best;
}

std::vector<GridPoint> full_grid(int steps, bool shrink) {
  std::vector<GridPoint> g;
  for (int i = 0; i <= (shrink ? steps : 0); ++i)
    for (int j = 0; i + j <= steps; ++j) g.push_back({i, j});
  return g;
}

GridPoint pure(Method m, int steps) {
  return m == Method::crop ? GridPoint{steps, 0} : m == Method::seam ? GridPoint{0, steps} : GridPoint{0, 0};
}

// The choice for both axes and what it costs.
struct Choice {
  GridPoint width, height;
  double cost = 0.0;
};

// Plans the search on the working copy. `only`: evaluate just that single-operator plan.
Choice choose(const Work& source, int tw, int th, const Context& ctx, const std::optional<Method>& only,
              const JobControl& job) {
  const int n = ctx.options.search_steps;
  const bool width_changes = tw != source.width(), height_changes = th != source.sig.height();
  const auto grid = [&](bool shrink) {
    return only ? std::vector<GridPoint>{pure(*only, n)} : full_grid(n, shrink);
  };

  Choice choice;
  Work after_width = source;
  double width_loss = 0.0;
  AxisSearch width_search;
  if (width_changes) {
    width_search =
        search_axis(source, tw, grid(tw < source.width()), 0.0, ctx, job, 0.05, height_changes ? 0.3 : 0.6);
    const Evaluated& best = cheapest(width_search);
    choice.width = best.point;
    choice.cost = best.cost;
    width_loss = best.loss;
    if (height_changes) after_width = replay_point(source, width_search, best);
  }
  if (!height_changes) return choice;

  const Work rotated = after_width.transposed();
  const AxisSearch height_search =
      search_axis(rotated, th, grid(th < rotated.width()), width_loss, ctx, job, 0.3, 0.55);
  const Evaluated& best = cheapest(height_search);
  choice.height = best.point;
  choice.cost = best.cost;
  if (only || !width_changes) return choice;

  // The greedy pass may miss a single-operator plan on both axes: evaluate those too.
  double at = 0.55;
  for (Method m : {Method::scale, Method::crop, Method::seam}) {
    job.check_cancel();
    if (m == Method::crop && (tw > source.width() || th > source.sig.height())) continue;
    const GridPoint g = pure(m, n);
    const auto it = std::find_if(width_search.points.begin(), width_search.points.end(),
                                 [&](const Evaluated& e) { return e.point == g; });
    const Work rot = replay_point(source, width_search, *it).transposed();
    const AxisSearch h = search_axis(rot, th, {g}, it->loss, ctx, job, at, at + 0.05);
    at += 0.05;
    if (h.points[0].cost < choice.cost) choice = {g, g, h.points[0].cost};
  }
  return choice;
}

// --- The real plan ----------------------------------------------------------------------------

// What the full-resolution plan carries: the image and significance after the ops so far.
struct Full {
  Image image, sig;
  Image keep;   // the rigid regions, or empty
  Image whole;  // what the crop must not cut: the rigid and the whole regions, or empty
  Image must;   // the regions of whole the crop may not leave out, or empty
};

// Appends the ops of one axis (given as the width of the oriented `cur`) and updates `cur`.
// A guide plan's operators on one axis, in this plan's pixels (MultiOpOptions::guide).
struct GuidedAxis {
  int crop = 0, crop_x0 = -1;  // columns cropped and the window's first column (-1: no crop)
  int seams = 0;               // seams removed or inserted
  // Removal: the guide's own seams (sequential, on its image coarse_width wide), which the
  // full-resolution seams follow.
  std::vector<Seam> coarse;
  int coarse_width = 0;
};

// The guide's crop and seams per axis, scaled by this photo's size over the guide's. Throws
// Error(usage) for a guide that is not a plan of a reduced copy to the same target.
void guided_axes(const OpPlan& guide, int w, int h, int target_width, int target_height, GuidedAxis& width,
                 GuidedAxis& height) {
  const double fx = static_cast<double>(w) / std::max(1, guide.source_width),
               fy = static_cast<double>(h) / std::max(1, guide.source_height);
  if (guide.source_width < 1 || guide.source_height < 1 || guide.source_width > w ||
      guide.source_height > h || std::abs(guide.target_width * fx - target_width) > fx + 1 ||
      std::abs(guide.target_height * fy - target_height) > fy + 1)
    throw Error(ErrorKind::usage,
                "the guide plan (" + std::to_string(guide.source_width) + "x" +
                    std::to_string(guide.source_height) + " to " + std::to_string(guide.target_width) + "x" +
                    std::to_string(guide.target_height) + ") is not for a reduced copy of " +
                    std::to_string(w) + "x" + std::to_string(h) + " to " + std::to_string(target_width) +
                    "x" + std::to_string(target_height));
  const auto scaled = [](int v, double f) { return static_cast<int>(std::lround(v * f)); };
  int cur_w = guide.source_width, cur_h = guide.source_height;
  for (const Op& op : guide.ops) {
    if (const auto* c = std::get_if<CropOp>(&op)) {
      if (c->width < cur_w) {
        width.crop = scaled(cur_w - c->width, fx);
        width.crop_x0 = scaled(c->x, fx);
      }
      if (c->height < cur_h) {
        height.crop = scaled(cur_h - c->height, fy);
        height.crop_x0 = scaled(c->y, fy);
      }
      cur_w = c->width;
      cur_h = c->height;
    } else if (const auto* sm = std::get_if<SeamOp>(&op)) {
      const int n = static_cast<int>(sm->seams.size());
      GuidedAxis& axis = sm->axis == Axis::width ? width : height;
      axis.seams += scaled(n, sm->axis == Axis::width ? fx : fy);
      if (!sm->insert) {
        axis.coarse = sm->seams;
        axis.coarse_width = sm->axis == Axis::width ? cur_w : cur_h;
      }
      (sm->axis == Axis::width ? cur_w : cur_h) += sm->insert ? n : -n;
    }
  }
}

// What the full-resolution build reads of the image: the intensities the seam finder would take
// from it (seam_kernels.hpp), in one channel, upsampled bilinearly when the image is reduced.
Image guide_intensity(const Image& image, int w, int h) {
  Image lum(image.width(), image.height(), 1, SampleType::f32);
  cv::parallel_for_(cv::Range(0, image.height()), [&](const cv::Range& rows) {
    for (int y = rows.start; y < rows.end; ++y) detail::intensity_row(image, y, lum.row<float>(y));
  });
  if (image.width() == w && image.height() == h) return lum;
  cv::Mat up;
  cv::resize(detail::as_mat(lum), up, cv::Size(w, h), 0, 0, cv::INTER_LINEAR);
  return detail::to_image(up);
}

void build_axis(Full& cur, Axis axis, int target, GridPoint g, const GuidedAxis* guided,
                const MultiOpOptions& opt, std::vector<Op>& ops, const JobControl& job, double from,
                double to) {
  const int w = cur.sig.width(), change = target - w;
  int crop = 0, seams = 0;
  const CropRules rules = crop_rules(cur.whole, cur.must, w);
  if (guided) {
    crop = std::clamp(guided->crop, 0, std::max(0, -change));
    while (crop > 0 && !rules.any(w - crop)) --crop;
    seams = std::min(guided->seams, std::abs(change) - crop);
  } else {
    amounts(g, change, opt.search_steps, w, rules, crop, seams);
  }
  if (crop > 0) {
    double kept = 0.0;
    int x0 = best_window(cur.sig, w - crop, kept, rules);
    // The guide's window where the rules allow it: the export shows what the proxy showed.
    if (guided && guided->crop_x0 >= 0 && guided->crop_x0 <= crop && rules.allows(guided->crop_x0, w - crop))
      x0 = guided->crop_x0;
    if (axis == Axis::width)
      ops.push_back(CropOp{x0, 0, w - crop, cur.sig.height()});
    else
      ops.push_back(CropOp{0, x0, cur.sig.height(), w - crop});
    cur.image = crop_columns(cur.image, x0, w - crop);
    cur.sig = crop_columns(cur.sig, x0, w - crop);
    if (!cur.keep.empty()) cur.keep = crop_columns(cur.keep, x0, w - crop);
    if (!cur.whole.empty()) cur.whole = crop_columns(cur.whole, x0, w - crop);
    if (!cur.must.empty()) cur.must = crop_columns(cur.must, x0, w - crop);
  }
  if (seams == 0) return;
  if (change < 0) {
    // Guided: the guide's seams, followed at this resolution, so the export carves where the
    // proxy did.
    const bool follow = guided && !guided->coarse.empty() && guided->coarse_width <= w - crop;
    SeamOp op{
        axis, false,
        follow ? detail::guided_seams(cur.image, seam_significance(cur.sig, cur.keep), seams, guided->coarse,
                                      guided->coarse_width, opt.seams, sub_job(job, from, to))
               : find_seams(cur.image, seam_significance(cur.sig, cur.keep), seams, opt.seams,
                            sub_job(job, from, to))};
    const std::vector<Seam> source = seams_in_source(op.seams, cur.sig.width());
    cur.image = remove_source_seams(cur.image, source);
    cur.sig = remove_source_seams(cur.sig, source);
    if (!cur.keep.empty()) cur.keep = remove_source_seams(cur.keep, source);
    if (!cur.whole.empty()) cur.whole = remove_source_seams(cur.whole, source);
    if (!cur.must.empty()) cur.must = remove_source_seams(cur.must, source);
    ops.push_back(std::move(op));
    return;
  }
  // Insertion in steps of at most 2x, each finding its seams on the image made so far.
  for (int left = seams; left > 0;) {
    const int n = std::min(left, cur.sig.width());
    const double f0 = from + (to - from) * (seams - left) / seams,
                 f1 = from + (to - from) * (seams - left + n) / seams;
    SeamOp op{axis, true,
              seams_in_source(find_seams(cur.image, seam_significance(cur.sig, cur.keep), n, opt.seams,
                                         sub_job(job, f0, f1)),
                              cur.sig.width())};
    cur.image = insert_seams(cur.image, op.seams, Resample::linear);
    cur.sig = insert_seams(cur.sig, op.seams, Resample::linear);
    if (!cur.keep.empty()) cur.keep = insert_seams(cur.keep, op.seams, Resample::nearest);
    if (!cur.whole.empty()) cur.whole = insert_seams(cur.whole, op.seams, Resample::nearest);
    if (!cur.must.empty()) cur.must = insert_seams(cur.must, op.seams, Resample::nearest);
    ops.push_back(std::move(op));
    left -= n;
  }
}

// The search's choice of amounts, made on a working copy of the image and its maps.
Choice search_copy_choice(const Image& image, const Image& significance, const Image& uncut,
                          const Image& rigid, const Image& must, const Image& texture, int target_width,
                          int target_height, Method method, const MultiOpOptions& options,
                          const JobControl& job) {
  const int w = significance.width(), h = significance.height();
  // The working copy: area-downscaled so its long side is at most search_max_side.
  const double f = std::min(1.0, static_cast<double>(options.search_max_side) / std::max(w, h));
  const int sw = std::max(1, static_cast<int>(std::lround(w * f))),
            sh = std::max(1, static_cast<int>(std::lround(h * f)));
  Context ctx;
  ctx.options = options;
  Work source;
  source.rgb = detail::resized(image, sw, sh, cv::INTER_AREA);
  source.sig = detail::resized(significance, sw, sh, cv::INTER_AREA);
  source.keep = detail::reduced_mask(uncut, sw, sh, 1);
  source.rigid = detail::reduced_mask(rigid, sw, sh, 1);
  source.must = detail::reduced_mask(must, sw, sh, 1);
  // What scaling distorts: the significance times scale_distortion, texture_scale_distortion in
  // the T-region (a squeezed texel is seen where a squeezed sky is not).
  source.scaled = Image(sw, sh, 1, SampleType::f32);
  {
    const Image small_texture = detail::reduced_mask(texture, sw, sh, 1);
    const auto plain = static_cast<float>(options.scale_distortion);
    const auto textured = static_cast<float>(options.texture_scale_distortion);
    for (int y = 0; y < sh; ++y) {
      const float* sg = source.sig.row<float>(y);
      const std::uint8_t* tx = small_texture.empty() ? nullptr : small_texture.row<std::uint8_t>(y);
      float* o = source.scaled.row<float>(y);
      for (int x = 0; x < sw; ++x) o[x] = std::clamp(sg[x], 0.0f, 1.0f) * (tx && tx[x] ? textured : plain);
    }
  }
  const Image lab = detail::to_lab(source.rgb);
  ctx.palette = palette_of(lab, options.dominant_colours, job);
  source.labels = detail::palette_labels(lab, ctx.palette);
  ctx.source_colours = detail::colour_histogram(source.labels, ctx.palette.size());
  const int stw = detail::reduced_length(target_width, w, sw),
            sth = detail::reduced_length(target_height, h, sh);
  job.report({"plan", 0, 0, 0.0, 0.05});
  const std::optional<Method> only = method == Method::multiop ? std::nullopt : std::optional<Method>(method);
  return choose(source, target_width != w ? stw : sw, target_height != h ? sth : sh, ctx, only, job);
}

}  // namespace

Image rigid_regions(const Image& keep) {
  if (keep.empty()) return {};
  if (keep.channels() != 1 || keep.type() != SampleType::u8)
    throw Error(ErrorKind::usage, "the kept regions must be a 1-channel 8-bit mask");
  cv::Mat grown;
  cv::dilate(detail::as_mat(keep) != 0, grown, cv::Mat::ones(3, 3, CV_8U));
  cv::Mat labels, stats, centroids;
  const int n = cv::connectedComponentsWithStats(grown, labels, stats, centroids, 8, CV_32S);
  Image out(keep.width(), keep.height(), 1, SampleType::u8);
  cv::Mat o = detail::as_mat(out);
  for (int i = 1; i < n; ++i) {
    const int x0 = stats.at<int>(i, cv::CC_STAT_LEFT), y0 = stats.at<int>(i, cv::CC_STAT_TOP);
    const int bw = stats.at<int>(i, cv::CC_STAT_WIDTH), bh = stats.at<int>(i, cv::CC_STAT_HEIGHT);
    std::vector<int> row_lo(bh, bw), row_hi(bh, -1), col_lo(bw, bh), col_hi(bw, -1);
    for (int y = 0; y < bh; ++y) {
      const int* l = labels.ptr<int>(y0 + y) + x0;
      for (int x = 0; x < bw; ++x) {
        if (l[x] != i) continue;
        row_lo[y] = std::min(row_lo[y], x), row_hi[y] = std::max(row_hi[y], x);
        col_lo[x] = std::min(col_lo[x], y), col_hi[x] = std::max(col_hi[x], y);
      }
    }
    for (int y = 0; y < bh; ++y) {
      std::uint8_t* r = o.ptr<std::uint8_t>(y0 + y) + x0;
      for (int x = 0; x < bw; ++x)
        if ((x >= row_lo[y] && x <= row_hi[y]) || (y >= col_lo[x] && y <= col_hi[x])) r[x] = 255;
    }
  }
  return out;
}

namespace {

void check_options(const MultiOpOptions& o) {
  const auto fail = [](const std::string& what) { throw Error(ErrorKind::usage, what); };
  if (o.search_steps < 1 || o.search_steps > 64)
    fail("search_steps " + std::to_string(o.search_steps) + " is out of range 1..64");
  if (o.search_max_side < 16 || o.search_max_side > 8192)
    fail("search_max_side " + std::to_string(o.search_max_side) + " is out of range 16..8192");
  if (!std::isfinite(o.energy_weight) || o.energy_weight < 0.0)
    fail("energy_weight " + std::to_string(o.energy_weight) + " must be finite and >= 0");
  if (!std::isfinite(o.scale_distortion) || o.scale_distortion < 0.0)
    fail("scale_distortion " + std::to_string(o.scale_distortion) + " must be finite and >= 0");
  if (!std::isfinite(o.enlarging_structure_significance) || o.enlarging_structure_significance < 0.0 ||
      o.enlarging_structure_significance > 1.0)
    fail("enlarging_structure_significance " + std::to_string(o.enlarging_structure_significance) +
         " is out of range 0..1");
  if (!std::isfinite(o.texture_scale_distortion) || o.texture_scale_distortion < 0.0)
    fail("texture_scale_distortion " + std::to_string(o.texture_scale_distortion) +
         " must be finite and >= 0");
  if (o.dominant_colours < 1 || o.dominant_colours > 64)
    fail("dominant_colours " + std::to_string(o.dominant_colours) + " is out of range 1..64");
}

}  // namespace

void check_target_size(int target_width, int target_height, int width, int height) {
  const auto check = [](int t, int s, const char* axis) {
    if (t < 1 || t > 4 * s)
      throw Error(ErrorKind::usage, std::string("target ") + axis + " " + std::to_string(t) +
                                        " is out of range 1.." + std::to_string(4 * s) + " (4x the source " +
                                        axis + ")");
  };
  check(target_width, width, "width");
  check(target_height, height, "height");
}

const char* to_string(Method method) {
  switch (method) {
    case Method::scale: return "scale";
    case Method::crop: return "crop";
    case Method::seam: return "seam";
    case Method::multiop: return "multiop";
  }
  return "unknown";
}

OpPlan plan_retarget(const Image& image, const Image& significance, int target_width, int target_height,
                     Method method, const MultiOpOptions& options, const JobControl& job) {
  return plan_retarget(image, significance, Image(), Image(), target_width, target_height, method, options,
                       job);
}

OpPlan plan_retarget(const Image& image, const Image& significance, const Image& keep, const Image& whole,
                     int target_width, int target_height, Method method, const MultiOpOptions& options,
                     const JobControl& job) {
  return plan_retarget(image, significance, keep, whole, Image(), Image(), target_width, target_height,
                       method, options, job);
}

OpPlan plan_retarget(const Image& image, const Image& significance_in, const Image& keep, const Image& whole,
                     const Image& droppable, const Image& texture, int target_width, int target_height,
                     Method method, const MultiOpOptions& options, const JobControl& job) {
  if (image.empty()) throw Error(ErrorKind::usage, "plan_retarget: the image is empty");
  if (significance_in.empty() || significance_in.channels() != 1 || significance_in.type() != SampleType::f32)
    throw Error(ErrorKind::usage, "plan_retarget: the significance must be a 1-channel f32 map");
  const int w = significance_in.width(), h = significance_in.height();
  // The image may be a reduced copy (the smoothing's): no larger, and of the same shape.
  if (image.width() > w || image.height() > h ||
      std::abs(static_cast<long long>(image.width()) * h - static_cast<long long>(image.height()) * w) >
          std::max(w, h))
    throw Error(ErrorKind::usage, "plan_retarget: the image is " + std::to_string(image.width()) + "x" +
                                      std::to_string(image.height()) + ", neither the significance's size " +
                                      std::to_string(w) + "x" + std::to_string(h) +
                                      " nor a reduced copy of it");
  for (const Image* m : {&keep, &whole, &droppable, &texture})
    if (!m->empty() &&
        (m->width() != w || m->height() != h || m->channels() != 1 || m->type() != SampleType::u8))
      throw Error(ErrorKind::usage,
                  "plan_retarget: the kept regions must be a 1-channel u8 mask of the image's size " +
                      std::to_string(w) + "x" + std::to_string(h));
  check_target_size(target_width, target_height, w, h);
  if (method == Method::crop && (target_width > w || target_height > h))
    throw Error(ErrorKind::usage, "crop cannot enlarge: the target " + std::to_string(target_width) + "x" +
                                      std::to_string(target_height) + " is larger than the source " +
                                      std::to_string(w) + "x" + std::to_string(h) + " on an axis");
  check_options(options);
  job.check_cancel();
  job.report({"plan", 0, 0, 0.0, 0.0});
  // Kept regions are rigid: no seam may enter them (the seam finder's rigid tier, above the
  // protection of significance 1 that the whole regions get), no crop cuts them, and the final
  // scale copies their columns and rows.
  const Image rigid = rigid_regions(keep);
  // What neither a seam nor the crop may enter: the rigid regions and the whole ones.
  Image uncut = rigid;
  if (!whole.empty()) {
    Image both = keep.empty() ? Image(w, h, 1, SampleType::u8) : keep;
    cv::Mat b = detail::as_mat(both);
    b.setTo(255, detail::as_mat(whole) != 0);
    uncut = rigid_regions(both);
  }
  // What the crop may not leave out: every region of uncut holding a kept or whole pixel that is
  // not droppable (uncut also holds what rigid_regions adds around them).
  Image must = uncut;
  if (!uncut.empty() && !droppable.empty()) {
    cv::Mat labels;
    const int n = cv::connectedComponents(detail::as_mat(uncut) != 0, labels, 8, CV_32S);
    std::vector<bool> needed(static_cast<std::size_t>(n), false);
    for (int y = 0; y < h; ++y) {
      const int* l = labels.ptr<int>(y);
      const std::uint8_t* d = droppable.row<std::uint8_t>(y);
      const std::uint8_t* k = keep.empty() ? nullptr : keep.row<std::uint8_t>(y);
      const std::uint8_t* wh = whole.empty() ? nullptr : whole.row<std::uint8_t>(y);
      for (int x = 0; x < w; ++x)
        if (l[x] && !d[x] && ((k && k[x]) || (wh && wh[x]))) needed[static_cast<std::size_t>(l[x])] = true;
    }
    for (int y = 0; y < h; ++y) {
      const int* l = labels.ptr<int>(y);
      std::uint8_t* m = must.row<std::uint8_t>(y);
      for (int x = 0; x < w; ++x) m[x] = l[x] && needed[static_cast<std::size_t>(l[x])] ? 255 : 0;
    }
  }
  // At most 1 (above it is the seam finder's rigid tier), and 1 where nothing may cut.
  Image significance = significance_in;
  cv::parallel_for_(cv::Range(0, h), [&](const cv::Range& rows) {
    for (int y = rows.start; y < rows.end; ++y) {
      float* s = significance.row<float>(y);
      const std::uint8_t* k = uncut.empty() ? nullptr : uncut.row<std::uint8_t>(y);
      for (int x = 0; x < w; ++x) s[x] = k && k[x] ? 1.0f : std::min(s[x], 1.0f);
    }
  });
  // Enlarging: structure outside the T-region counts more, so that inserted seams pass through
  // texture, which the synthesis re-creates, rather than duplicate a wheel or a face.
  const bool enlarging = target_width > w || target_height > h;
  if (enlarging && !texture.empty() && options.enlarging_structure_significance > 0.0) {
    const auto raise = static_cast<float>(options.enlarging_structure_significance);
    for (int y = 0; y < h; ++y) {
      float* s = significance.row<float>(y);
      const std::uint8_t* t = texture.row<std::uint8_t>(y);
      // 0 and 1 keep their meaning (discard, protect); what is raised stays below 1.
      for (int x = 0; x < w; ++x)
        if (!t[x] && s[x] > 0.0f && s[x] < 1.0f) s[x] = std::min(s[x] + raise, 254.0f / 255.0f);
    }
  }

  OpPlan plan;
  plan.source_width = w;
  plan.source_height = h;
  plan.target_width = target_width;
  plan.target_height = target_height;
  plan.method = to_string(method);

  GuidedAxis guided_width, guided_height;
  Choice choice;
  if (options.guide) {
    // The operators of the plan made for a reduced copy, scaled, instead of a search: what the
    // editor's proxy showed is what its export gets.
    guided_axes(*options.guide, w, h, target_width, target_height, guided_width, guided_height);
    choice.cost = options.guide->cost;
  } else {
    choice = search_copy_choice(image, significance, uncut, rigid, must, texture, target_width, target_height,
                                method, options, job);
  }
  plan.cost = choice.cost;
  job.report({"plan", 0, 0, plan.cost, 0.7});
  const GuidedAxis* gw = options.guide ? &guided_width : nullptr;
  const GuidedAxis* gh = options.guide ? &guided_height : nullptr;

  // The full-resolution plan. The search used the working copy only to pick the fractions.
  Full cur{guide_intensity(image, w, h), significance, rigid, uncut, must};
  if (target_width != w)
    build_axis(cur, Axis::width, target_width, choice.width, gw, options, plan.ops, job, 0.7, 0.85);
  int out_w = cur.sig.width(), out_h = cur.sig.height();
  Image rigid_now = cur.keep;
  if (target_height != h) {
    Full rotated{transposed(cur.image), transposed(cur.sig), transposed_mask(cur.keep),
                 transposed_mask(cur.whole), transposed_mask(cur.must)};
    build_axis(rotated, Axis::height, target_height, choice.height, gh, options, plan.ops, job, 0.85, 1.0);
    out_w = rotated.sig.height();
    out_h = rotated.sig.width();
    rigid_now = transposed_mask(rotated.keep);
  }
  if (out_w != target_width || out_h != target_height) {
    ScaleOp scale{target_width, target_height, {}, {}};
    if (!rigid_now.empty()) {
      if (out_w != target_width) scale.keep_columns = kept_columns(rigid_now);
      if (out_h != target_height) scale.keep_rows = kept_columns(transposed(rigid_now));
      if (!kept_spans_fit(scale.keep_columns, out_w, target_width) ||
          !kept_spans_fit(scale.keep_rows, out_h, target_height))
        throw Error(ErrorKind::usage, "the kept regions do not fit in " + std::to_string(target_width) + "x" +
                                          std::to_string(target_height) + ": protect less of the photo");
    }
    plan.ops.push_back(std::move(scale));
  }
  job.report({"plan", 0, 0, plan.cost, 1.0});
  return plan;
}

}  // namespace retarget
