// Content-aware synthesis (paper 3.5): the EM loop of Kwatra et al. 2005 with the metric of Eq. 3
// over a pyramid, shared by every backend, as a sequence of the steps in synthesis_steps.hpp:
// checked inputs, the T and T' regions, the level plan, then per level its inputs, its sites, the
// seeding from the coarser level and the EM iterations (windows, M-step, E-step, energies). The
// backend does the M-step search and the E-step average. Photos larger than exhaustive_max_side
// get refinement levels with local windows on top of the paper's pyramid, through the same loop
// and the same backend calls.
#include "retarget/synthesis.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <memory>
#include <string>
#include <vector>

#include "retarget/error.hpp"
#include "synthesis_steps.hpp"

namespace retarget {

namespace {

using Clock = std::chrono::steady_clock;
using namespace detail;

[[noreturn]] void usage(const std::string& message) {
  throw Error(ErrorKind::usage, message);
}

double ms_since(Clock::time_point start) {
  return std::chrono::duration<double, std::milli>(Clock::now() - start).count();
}

// The report of level l before its first iteration.
LevelReport start_report(const Level& lv, const Sites& sites, bool refining, float omega) {
  LevelReport report;
  report.level = lv.index;
  report.width = lv.w;
  report.height = lv.h;
  report.exemplar_width = lv.ew;
  report.exemplar_height = lv.eh;
  report.sites = static_cast<int>(sites.list.size());
  report.refinement = refining;
  report.omega = omega;
  return report;
}

// Level l of the plan: its EM iterations until they converge or reach the cap. Takes the coarser
// level's output and matches from `previous_output` and `coarse` and leaves its own there.
LevelReport synthesize_level(const CheckedInputs& in, const Regions& regions, const LevelPlan& plan, int l,
                             const SynthesisOptions& options, SynthesisBackend& backend,
                             const JobControl& job, const PreviewSink& preview, Image& previous_output,
                             Coarse& coarse) {
  const auto level_start = Clock::now();
  job.check_cancel();
  const bool refining = plan.refining(l);
  Level lv(in, regions, plan, l, job);
  const Sites sites = make_sites(lv, options, job);
  const std::size_t ns = sites.list.size();
  const float refine_omega = options.refine_omega >= 0.0f ? options.refine_omega : options.omega.back();
  LevelReport report = start_report(lv, sites, refining, refining ? refine_omega : options.omega[lv.index]);
  const float omega = report.omega, beta = options.beta;
  const float fraction = refining ? 0.0f : options.window_fraction[lv.index];
  const int max_it = refining ? options.refine_iterations : options.max_iterations[lv.index];
  LevelState st(lv, sites);
  std::vector<Match> level_matches;

  if (ns > 0) {
    backend.begin_level(lv.exemplar_level(options.patch_size), job);
    seed_from_coarser(coarse, previous_output, lv, sites, refining, options, backend, st, job);
    previous_output = Image();
    const auto groups = penalty_groups(sites, std::min<int>(options.penalty_groups, static_cast<int>(ns)),
                                       options.spacing, options.seed);
    for (int k = 0; k < max_it; ++k) {
      job.check_cancel();
      const auto iteration_start = Clock::now();
      const int radius =
          k > 0 && options.refine_later_radius > 0 ? options.refine_later_radius : options.refine_radius;
      choose_windows(lv, sites, refining, k, fraction, radius, st);
      const int changed = m_step(lv, sites, groups, omega, beta, backend, st, job);
      // The new matches against O^{k-1}, between the two steps.
      job.check_cancel();
      const double searched = search_energy(lv, sites, st, omega);
      job.check_cancel();
      backend.vote(vote_request(lv, sites, st, st.matches, options.spacing), job);
      job.check_cancel();
      const IterationEnergies e = iteration_energies(lv, sites, st, k, omega);
      job.check_cancel();
      level_matches = st.matches;
      for (std::size_t i = 0; i < ns; ++i) st.prev[i] = st.matches[i].index;
      st.prev_distance.swap(st.distance);

      report.energy.push_back(e.energy);
      report.start_energy.push_back(k == 0 ? std::numeric_limits<double>::quiet_NaN() : e.start);
      report.search_energy.push_back(searched);
      report.changed.push_back(changed);
      report.mean_displacement.push_back(e.displacement / static_cast<double>(ns));
      report.max_reuse = *std::max_element(st.counts.begin(), st.counts.end());
      report.iterations = k + 1;
      report.iteration_ms.push_back(ms_since(iteration_start));

      job.report(
          {"synthesis", lv.index, k, e.energy,
           plan.progress_from[l] + (plan.progress_from[l + 1] - plan.progress_from[l]) * (k + 1) / max_it});
      if (preview)
        preview({lv.index, options.levels + plan.refine, k, e.energy, std::make_shared<const Image>(st.out)});
      if (k > 0) {
        const double before = report.energy[k - 1];
        if (changed == 0 || std::abs(e.energy - before) <= options.tolerance * before) {
          report.converged = true;
          break;
        }
      }
    }
  }
  report.ms = ms_since(level_start);
  previous_output = std::move(st.out);
  coarse.sites = sites;
  coarse.matches = std::move(level_matches);
  coarse.exemplar_width = lv.ew;
  coarse.exemplar_height = lv.eh;
  coarse.width = lv.w;
  coarse.height = lv.h;
  return report;
}

}  // namespace

void validate(const SynthesisOptions& o) {
  if (o.levels < 1 || o.levels > 8)
    usage("synthesis levels " + std::to_string(o.levels) + " is out of range 1..8");
  const auto n = static_cast<std::size_t>(o.levels);
  if (o.omega.size() != n || o.max_iterations.size() != n || o.window_fraction.size() != n)
    usage("synthesis omega, max_iterations and window_fraction must have one entry per level (" +
          std::to_string(o.levels) + ")");
  for (float w : o.omega)
    if (!(w >= 0.0f && w < 1e30f)) usage("synthesis omega " + std::to_string(w) + " is out of range 0..1e30");
  for (int it : o.max_iterations)
    if (it < 1 || it > 1000)
      usage("synthesis max_iterations " + std::to_string(it) + " is out of range 1..1000");
  for (float f : o.window_fraction)
    if (!(f > 0.0f && f <= 1.0f))
      usage("synthesis window_fraction " + std::to_string(f) + " is out of range (0,1]");
  if (!(o.beta >= 0.0f && o.beta < 1e6f))
    usage("synthesis beta " + std::to_string(o.beta) + " is out of range 0..1e6");
  if (o.patch_size < 3 || o.patch_size > 15 || o.patch_size % 2 == 0)
    usage("synthesis patch_size " + std::to_string(o.patch_size) + " must be odd and in 3..15");
  if (o.spacing < 1 || o.spacing > (o.patch_size + 1) / 2)
    usage("synthesis spacing " + std::to_string(o.spacing) + " is out of range 1.." +
          std::to_string((o.patch_size + 1) / 2) + " (patches must cover every pixel)");
  if (o.penalty_groups < 1 || o.penalty_groups > 64)
    usage("synthesis penalty_groups " + std::to_string(o.penalty_groups) + " is out of range 1..64");
  if (!(o.tolerance >= 0.0)) usage("synthesis tolerance " + std::to_string(o.tolerance) + " must be >= 0");
  if (!(o.whole_image_threshold >= 0.0f))
    usage("synthesis whole_image_threshold " + std::to_string(o.whole_image_threshold) + " must be >= 0");
  if (o.exhaustive_max_side < 16)
    usage("synthesis exhaustive_max_side " + std::to_string(o.exhaustive_max_side) + " must be >= 16");
  if (o.refine_iterations < 1 || o.refine_iterations > 1000)
    usage("synthesis refine_iterations " + std::to_string(o.refine_iterations) + " is out of range 1..1000");
  if (o.refine_radius < 1 || o.refine_radius > 256)
    usage("synthesis refine_radius " + std::to_string(o.refine_radius) + " is out of range 1..256");
  if (o.refine_later_radius < 0 || o.refine_later_radius > 256)
    usage("synthesis refine_later_radius " + std::to_string(o.refine_later_radius) +
          " is out of range 0..256");
  if (!(o.refine_omega < 1e30f))
    usage("synthesis refine_omega " + std::to_string(o.refine_omega) +
          " is out of range (negative: the finest level's omega, else 0..1e30)");
}

SynthesisResult synthesize(const SynthesisInput& input, const SynthesisOptions& options,
                           SynthesisBackend& backend, const JobControl& job, const PreviewSink& preview) {
  validate(options);
  const CheckedInputs in(input, options, job);
  const Regions regions = synthesis_regions(input, in, options.whole_image_threshold, job);
  SynthesisResult result;
  result.t_fraction = regions.t_fraction;
  result.whole_image = regions.whole_image;
  if (regions.nothing_to_synthesize) {
    result.output = *in.initial;
    return result;
  }
  const LevelPlan plan = plan_levels(in.ew, in.eh, options);
  Image previous_output;
  Coarse coarse;
  for (int l = 0; l < plan.total; ++l)
    result.levels.push_back(
        synthesize_level(in, regions, plan, l, options, backend, job, preview, previous_output, coarse));
  // The finest level has the target size and its pixels outside T' were never written.
  result.output = std::move(previous_output);
  return result;
}

}  // namespace retarget
