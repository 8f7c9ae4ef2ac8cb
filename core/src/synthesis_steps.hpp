// Private to core: the steps of synthesize() (synthesis.cpp), each with its own contract so that
// tests can check it alone: input checks, the T and T' regions, the level plan, one pyramid level
// of every input, its sites, the seeding from the coarser level, the M-step in penalty groups and
// the energies of Eq. 4.
#pragma once

#include <cstdint>
#include <span>
#include <vector>

#include "retarget/synthesis.hpp"

namespace retarget::detail {

// The synthesis inputs checked and as RGB f32: the caller's images where they already are, else
// converted copies kept here (so neither copyable nor movable: the pointers may point inside).
// Throws Error(usage) for empty or mismatched images, an exemplar smaller than a patch or a wrong
// BackwardMap layout, Error(bad_input) for a non-finite BackwardMap value.
struct CheckedInputs {
  CheckedInputs(const SynthesisInput& input, const SynthesisOptions& options, const JobControl& job);
  CheckedInputs(const CheckedInputs&) = delete;
  CheckedInputs& operator=(const CheckedInputs&) = delete;

  const Image* exemplar = nullptr;      // RGB f32
  const Image* initial = nullptr;       // RGB f32
  const Image* backward_map = nullptr;  // input.backward_map itself
  int ew = 0, eh = 0, w = 0, h = 0;     // exemplar and output sizes

 private:
  Image exemplar_store_, initial_store_;
};

// Where patches come from (T, exemplar size) and what is synthesized (T', output size), as 0/255
// masks without the kept objects; empty = everywhere.
struct Regions {
  Image exemplar, output;
  double t_fraction = 1.0;             // of the exemplar in the given T-region
  bool whole_image = false;            // t_fraction above the threshold: both masks all but the kept
  bool nothing_to_synthesize = false;  // T' holds no pixel: the output is the initial result
};
// Throws Error(usage) for masks of the wrong size or channels, an empty exemplar T-region, or no
// exemplar pixel left outside the kept objects.
Regions synthesis_regions(const SynthesisInput& input, const CheckedInputs& in, float whole_image_threshold,
                          const JobControl& job);

// n halved `shift` times, rounded, at least 1: a side of a pyramid level.
int level_size(int n, int shift);

// Which levels run for an exemplar of ew x eh. Level l (0 = coarsest) is the photo halved
// total - 1 - l times; the last `refine` levels are refinement levels (see exhaustive_max_side).
struct LevelPlan {
  int levels = 0;        // the paper's levels that run (options.levels, fewer for a tiny exemplar)
  int refine = 0;        // refinement levels on top of them
  int total = 0;         // levels + refine
  int first_option = 0;  // options' per-level index of level 0 (options.levels - levels)
  // The progress bar's share: level l covers [progress_from[l], progress_from[l + 1]) of [0, 1].
  std::vector<double> progress_from;

  int shift(int l) const { return total - 1 - l; }
  bool refining(int l) const { return l >= levels; }
  int option_index(int l) const { return first_option + l; }  // levels() + j at refinement level j
};
LevelPlan plan_levels(int ew, int eh, const SynthesisOptions& options);

// One pyramid level of every input. The images point at the inputs at full resolution and at the
// level's own downsampled copies below it (so neither copyable nor movable).
struct Level {
  Level(const CheckedInputs& in, const Regions& regions, const LevelPlan& plan, int l, const JobControl& job);
  Level(const Level&) = delete;
  Level& operator=(const Level&) = delete;

  int index = 0;  // into the options' per-level vectors; options.levels + j at refinement level j
  int ew = 0, eh = 0, w = 0, h = 0;
  const Image* exemplar = nullptr;             // RGB f32
  const Image* initial = nullptr;              // RGB f32
  const Image* coords = nullptr;               // the BackwardMap in exemplar pixels (normalized on use)
  std::vector<std::uint8_t> candidates, mask;  // 0/1: exemplar centres that may match; T' pixels
  float norm = 1;                              // 1 / the exemplar's larger side, full resolution
  float origin_x = 0, origin_y = 0, step_x = 0, step_y = 0;

  ExemplarLevel exemplar_level(int patch_size);  // what the backend's begin_level takes

 private:
  Image exemplar_store_, initial_store_, coords_store_;
};

// Output patches of a level and the grid that finds them again in the E-step.
struct Sites {
  std::vector<PatchSite> list;
  std::vector<SearchWindow> full;  // the whole exemplar, as far as each part fits
  std::vector<std::int32_t> grid;
  int grid_width = 0, grid_height = 0;
};
// Every grid patch of the level that touches a T' pixel, with its spatial-term constants.
Sites make_sites(const Level& lv, const SynthesisOptions& o, const JobControl& job);

// The last matches of a level, for starting the next one.
struct Coarse {
  Sites sites;
  std::vector<Match> matches;
  int exemplar_width = 0, exemplar_height = 0, width = 0, height = 0;
};

// Matches for all the sites of a finer level from the coarser level's (see upsample_site in
// synthesis_steps.cpp), each inside its site's full window.
std::vector<std::int32_t> upsample(const Coarse& c, const Sites& fine, const Level& lv, int r, int spacing,
                                   const JobControl& job);

// Fixed groups of sites for the M-step (a seeded hash of the grid position, so neither the site
// order nor the thread count matters).
std::vector<std::vector<std::size_t>> penalty_groups(const Sites& sites, int groups, int spacing,
                                                     std::uint64_t seed);

// The EM state of one level (paper 3.5, Kwatra et al. 2005): the current estimate and, per site,
// its previous and current match, its penalty μ_p and its previous distance.
struct LevelState {
  LevelState(const Level& lv, const Sites& sites);

  Image out;                                    // O^k, RGB f32 at the level's size
  std::vector<std::int32_t> counts;             // t_q: per exemplar pixel, how many sites use it now
  std::vector<std::int32_t> prev;               // q^{k-1}, -1 before the first M-step
  std::vector<float> weights;                   // μ_p each site searched under
  std::vector<double> start_weight;             // the same penalty for its previous match
  std::vector<double> prev_distance, distance;  // M(Z_p; Z_q) / μ after the last and this E-step
  std::vector<Match> matches;                   // q^k
  std::vector<SearchWindow> windows;            // where each site searches in this M-step
};

// The E-step request over the whole level.
VoteRequest vote_request(const Level& lv, const Sites& sites, LevelState& st, std::span<const Match> matches,
                         int spacing);

// The starting estimate of a finer level, on T' pixels only: through the coarser level's matches
// (which also become st.prev, a tight bound for the first search) or its upsampled output. A
// refinement level takes the upsampled matches either way: its windows are centred on them.
void seed_from_coarser(const Coarse& coarse, const Image& previous_output, const Level& lv,
                       const Sites& sites, bool refining, const SynthesisOptions& options,
                       SynthesisBackend& backend, LevelState& st, const JobControl& job);

// Each site's search window for EM iteration k (see synthesize() in synthesis.hpp).
void choose_windows(const Level& lv, const Sites& sites, bool refining, int k, float fraction,
                    int refine_radius, LevelState& st);

// The M-step, group after group, under the usage counts the groups before left; fills st.matches,
// st.weights, st.start_weight and st.counts. Returns how many matches changed.
int m_step(const Level& lv, const Sites& sites, const std::vector<std::vector<std::size_t>>& groups,
           float omega, float beta, SynthesisBackend& backend, LevelState& st, const JobControl& job);

// Σ_p μ_p·M(Z_p; Z_q) of the new matches against the estimate they were searched on.
double search_energy(const Level& lv, const Sites& sites, const LevelState& st, float omega);

// After the E-step: the energy (Eq. 4), the previous state under the same penalties (k > 0) and
// the summed displacement |x_q - x_p|; fills st.distance.
struct IterationEnergies {
  double energy = 0, start = 0, displacement = 0;
};
IterationEnergies iteration_energies(const Level& lv, const Sites& sites, LevelState& st, int k, float omega);

}  // namespace retarget::detail
