// Content-aware synthesis of the T-regions (paper 3.5, docs/ARCHITECTURE.md stage 7): re-synthesizes the
// texture part of the F-MultiOp result from the original's T-region with the neighbourhood metric
// Eq. 3 (colour + ω·spatial term, times the reuse penalty μ), minimizing the energy (Eq. 4) by the EM
// iterations of Kwatra et al. 2005 on a 3-level pyramid. Photos larger than the paper's ~500 px run
// that pyramid on a working resolution and refine it level by level with local searches up to the
// full resolution (SynthesisOptions::exhaustive_max_side).
//
//   retarget::SynthesisInput in{photo_f32, tmask, initial, tmask_out, backward_map};
//   auto cpu = retarget::make_cpu_backend();
//   retarget::SynthesisResult r = retarget::synthesize(in, {}, *cpu, job, on_preview);
//
// synthesize() owns the pyramid and the EM loop once for every backend; a backend implements only
// the two heavy per-level primitives (the exact nearest-neighbour search of the M-step and the
// weighted average of the E-step) over plain buffers, so that CPU and CUDA runs differ only where
// their searches return different matches, and report energies computed by the same code.
//
// Units (the paper leaves them open): colours are RGB in [0,1] per channel; a position x is in
// exemplar pixels divided by the exemplar's larger side (so x is in [0,1] and ω means the same at
// every pyramid level and for every photo size). The spatial term compares an output pixel's
// BackwardMap coordinate x_p' with the exemplar pixel's own coordinate x_q'.
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "retarget/image.hpp"
#include "retarget/progress.hpp"
#include "retarget/shared_image.hpp"

namespace retarget {

// What the synthesis works on. Colour images may have 1 (grey, replicated), 3 (RGB) or 4 (alpha
// dropped) channels of any sample type; they are converted to RGB f32. Masks are 1-channel; a pixel
// is in the T-region when its sample is at least half the full scale (u8 >= 128, f32 >= 0.5). An
// empty mask means "everything is texture".
struct SynthesisInput {
  SharedImage exemplar;       // the original photo
  SharedImage exemplar_mask;  // its T-region mask (same size)
  SharedImage initial;        // the initial result (F-MultiOp output) at the target size
  SharedImage initial_mask;   // T-mask' of the initial result (same size as `initial`)
  SharedImage backward_map;   // 2-channel f32, size of `initial`: per output pixel the source (x, y)
                              // in exemplar pixels (see op_plan.hpp)
  // Kept objects (protected or detected; may be empty): never synthesized and never copied, even
  // under the whole-image rule, which then synthesizes everything else. Masks like the ones above.
  SharedImage exemplar_keep{};  // exemplar size
  SharedImage initial_keep{};   // size of `initial`
};

// All parameters; the defaults are the paper's where it gives them. Per-level vectors are indexed
// from the coarsest level (0) to the finest (levels-1) and must hold `levels` entries.
struct SynthesisOptions {
  int levels = 3;                                   // pyramid levels, each half the size of the next
  std::vector<float> omega = {0.65f, 0.25f, 0.1f};  // ω of Eq. 3 per level
  float beta = 10.0f;                               // β of the reuse penalty μ_q = 1 + β·t_q
  // Patch side (odd). Not stated in the paper; 7x7 is Kwatra's usual finest neighbourhood and is
  // large enough at the coarsest level (about 1/8 of the photo's side) to carry texel structure.
  int patch_size = 7;
  // Output patches are centred on a grid with this spacing (Kwatra et al. 2005 use w/4); every
  // grid patch that overlaps a T' pixel takes part. 1 = a patch at every pixel (4x slower).
  // Must be in 1..(patch_size+1)/2 so that every output pixel is covered.
  int spacing = 2;
  // true: a grid patch that would cross the output's border moves inward until it lies whole inside
  // (a cell whose moved patch repeats its neighbour's stays empty), so every comparison is between
  // whole patches — the tensor-core search takes them all; false: such patches are cut at the
  // border and compare only their visible part. Levels smaller than a patch always cut.
  bool whole_patches = true;
  // The M-step lets the sites search in this many fixed groups, one group after another, each
  // under the usage counts t left by the groups before it ("how often q is used now"). With 1
  // group every site sees the previous iteration's counts, and sites with similar neighbourhoods
  // all jump onto the same unused patch at once and off it again at the next step, so the penalty
  // would raise reuse instead of lowering it. Has no effect when β = 0.
  int penalty_groups = 16;
  // Which group each site falls in (a seeded hash of its grid position), hence the order in which
  // the penalty sees the sites. The only free choice of the method: the same seed gives the same
  // output bit for bit; another seed gives another, equally valid, synthesis.
  std::uint64_t seed = 1;
  // How a finer level starts. true: through the coarser level's matches (each site takes the
  // exemplar patch its coarse match points to, scaled up, and the E-step assembles them), which
  // keeps the detail a pixel upsampling blurs away, so the finer level starts from real texture
  // (an identity resize then stays the identity). false: Kwatra's bilinear upsampling of the
  // coarser result. Either way only T' pixels take it.
  bool upsample_matches = true;
  // EM iterations per level: at most this many, fewer when the relative energy change drops below
  // `tolerance` or no match changes.
  std::vector<int> max_iterations = {8, 5, 3};
  double tolerance = 1e-3;
  // Area fraction of the exemplar searched around each patch's current match after the first
  // M-step of a level (the first M-step of every level searches everything; 1 = always full).
  std::vector<float> window_fraction = {1.0f, 0.4f, 0.2f};
  // When the exemplar's T-region covers more than this fraction of the photo, the whole image is
  // synthesized (both masks taken as all-T but the kept objects). A value above 1 never does.
  float whole_image_threshold = 0.7f;

  // Large photos. The paper works at about 500 px; the exhaustive first M-steps cost sites x
  // exemplar pixels, which grows with the square of the pixel count (~1 TFLOP at 500x333, ~280
  // TFLOP per M-step at 2048x1364 to half width). So the `levels` levels above, with their ω,
  // iterations and windows, run on a working resolution whose exemplar's larger side is at most
  // exhaustive_max_side (the photo halved until it fits); a larger photo gets refinement levels
  // on top, each twice the size of the one below, up to the full resolution. A refinement level
  // starts from the upsampled matches of the level below (upsample_matches) and runs at most
  // refine_iterations EM iterations whose M-step searches only the exemplar centres within
  // refine_radius pixels (both axes) of each site's current match, never the whole exemplar. An
  // exemplar that fits is synthesized exactly as before (the paper's path).
  int exhaustive_max_side = 512;
  // At 2x the resolution below, an upsampled match is about a pixel off; a few pixels of slack let
  // each refinement level correct it. 17x17 candidates per site: on a 2048-px photo to half width
  // the finest level's energy (Eq. 4) ends 5 % below radius 6's at the same CPU time (the exact
  // search's bounds prune most of the window); 16 lowers it 9 % more for 1.5x the time.
  int refine_iterations = 2;
  int refine_radius = 8;
  // The radius of a refinement level's iterations after its first (0: refine_radius). The first
  // corrects the upsampled matches; the later ones only polish what it found.
  int refine_later_radius = 0;
  // ω of Eq. 3 at the refinement levels; negative: the finest level's (omega.back()).
  float refine_omega = -1.0f;
};

struct LevelReport {
  int level = 0;              // 0 = coarsest
  int width = 0, height = 0;  // output size at this level
  int exemplar_width = 0, exemplar_height = 0;
  int sites = 0;           // output patches taking part
  int iterations = 0;      // EM iterations run
  bool converged = false;  // stopped by the tolerance / no change, not the cap
  float omega = 0.0f;
  // Per iteration k, all three scored with the penalty μ_p each site searched under (see
  // synthesize()): start_energy[k] = the previous output and matches (NaN for k = 0);
  // search_energy[k] = the new matches against the previous output (after the M-step);
  // energy[k] = Eq. 4's Σ_p μ_p·M(Z_p; Z_q(p)) after the E-step. start >= search >= energy
  // always holds (up to float rounding, relative 1e-6); with β = 0, μ ≡ 1 and energy[] never rises
  // within a level.
  std::vector<double> energy;
  std::vector<double> start_energy;
  std::vector<double> search_energy;
  std::vector<int> changed;               // matches that differ from the previous iteration's
  std::vector<double> mean_displacement;  // mean |x_q - x_p| of the matches, normalized units
  std::vector<double> iteration_ms;       // wall time of each iteration
  int max_reuse = 0;                      // max t_q after the last M-step
  double ms = 0.0;                        // wall time of the level
  // A refinement level above the working resolution (see exhaustive_max_side): its `level` is
  // options.levels + j (j = 0 for the first), its M-steps search only local windows.
  bool refinement = false;
};

struct SynthesisResult {
  Image output;                     // RGB f32 at the target size; pixels outside T' are `initial`'s
  std::vector<LevelReport> levels;  // coarsest first, refinement levels last; empty when T' is empty
  bool whole_image = false;         // the whole-image rule applied
  double t_fraction = 0.0;          // fraction of the exemplar in its T-region
};

// The current estimate of a level after an EM iteration: RGB f32 at that level's size. `levels`
// counts the refinement levels too (LevelReport::level runs up to levels - 1).
struct Preview {
  int level = 0, levels = 0, iteration = 0;
  double energy = 0.0;
  std::shared_ptr<const Image> image;
};
using PreviewSink = std::function<void(const Preview&)>;  // called on the worker thread

// ---- Backend interface: plain buffers, no OpenCV, so cuda/ can implement it -------------------

// One output patch of a level ("site"): centred at (x, y); the part inside the output spans the
// offsets dx in [x0, x1], dy in [y0, y1] (-r..r, clipped at the image border; n = its pixel count).
// The spatial term of Eq. 3 against an exemplar patch centred at q,
//   Σ_{d in part} ‖x_p(p+d) − x_e(q+d)‖² = n·‖x_e(q) − (cx, cy)‖² + spread,
// is exact because exemplar coordinates are affine in the pixel index: (cx, cy) is the mean over the
// part of x_p(p+d) − d·step and `spread` the sum of squared deviations from that mean.
struct PatchSite {
  int x = 0, y = 0;
  int x0 = 0, x1 = 0, y0 = 0, y1 = 0;
  float cx = 0.0f, cy = 0.0f, spread = 0.0f;
  int pixels() const { return (x1 - x0 + 1) * (y1 - y0 + 1); }
};

// Inclusive range of exemplar patch centres a site may match (its part must fit in the exemplar).
struct SearchWindow {
  int x0 = 0, y0 = 0, x1 = 0, y1 = 0;
};

struct Match {
  std::int32_t index = -1;  // exemplar centre y*width + x
  float cost = 0.0f;        // μ·M(Z_p; Z_q) of Eq. 3 against the output searched
};

// The exemplar of one level, handed to the backend once per level.
struct ExemplarLevel {
  ImageView colour;      // RGB f32
  ImageView candidates;  // 1-channel u8, nonzero where a patch centred there may be matched
  // Normalized coordinate of exemplar pixel (i, j): (origin_x + i·step_x, origin_y + j·step_y).
  float origin_x = 0.0f, origin_y = 0.0f, step_x = 0.0f, step_y = 0.0f;
  int patch_size = 7;
};

// The M-step: for every site, the exemplar centre q in its window minimizing
//   cost(p, q) = μ_pq · ( Σ_{d in part} ‖O(p+d) − E(q+d)‖² + ω·spatial(p, q) ),
//   μ_pq = 1 + β·max(0, counts[q] − [q == previous[p]])
// (a site's own previous use does not count against it), over valid candidates; ties go to the
// smaller index. If no candidate in the window is valid, invalid ones are used. The previous
// match, when given, must lie in the window, so the M-step never raises the energy (Eq. 4).
struct SearchRequest {
  ImageView output;  // RGB f32, the current estimate of the level
  std::span<const PatchSite> sites;
  std::span<const SearchWindow> windows;   // one per site
  std::span<const std::int32_t> previous;  // one per site, -1 for none
  std::span<const std::int32_t> counts;    // one per exemplar pixel: t_q
  float omega = 0.0f;
  float beta = 0.0f;
};

// The E-step: every output pixel with a nonzero mask becomes the weighted average of the
// exemplar pixels that the matched patches covering it put there (weight μ_p per site, which makes
// it the exact minimizer of the energy (Eq. 4) for fixed matches). `site_grid` maps grid cell (x/spacing,
// y/spacing) to its site index or -1; the sum runs over the grid cells in row-major order, so the
// result does not depend on how the work is split.
struct VoteRequest {
  ImageView output;  // RGB f32, updated in place
  ImageView mask;    // 1-channel u8 of the output size
  std::span<const PatchSite> sites;
  std::span<const Match> matches;
  std::span<const float> weights;
  std::span<const std::int32_t> site_grid;
  int grid_width = 0, grid_height = 0, spacing = 1;
};

// What a backend says about its work, for reports and the editor (the CPU reference: nothing).
struct BackendLevelReport {
  int exemplar_width = 0, exemplar_height = 0;
  std::string path;             // how the search ran, e.g. "tensor_f16", "exact_simt", "cpu"
  double search_device_ms = 0;  // device time of the search kernels
  double search_ms = 0, vote_ms = 0, setup_ms = 0;  // host time inside the calls
  double search_tflops = 0;                         // effective rate of the distance computation
};
struct BackendReport {
  std::string device;                      // e.g. "NVIDIA H100 80GB HBM3"; empty for the CPU
  std::string notice;                      // e.g. an out-of-memory fallback to the CPU
  std::vector<BackendLevelReport> levels;  // one per begin_level since the backend was made
};

// A synthesis backend. Parity between backends: synthesize() computes every reported energy
// itself from the returned matches, so two backends that return the same matches report identical
// energies; a backend must return, for every site, a match whose cost is within a relative 1e-5
// of the exact minimum (float rounding), which keeps energies within about that of the CPU
// reference per iteration (near-ties may still pick different patches and drift apart later).
// One synthesis at a time per instance (it keeps the current level's exemplar). Every call may throw
// Error(cancelled) when job.stop is triggered, and must return promptly (well under 100 ms) after it is.
class SynthesisBackend {
 public:
  virtual ~SynthesisBackend() = default;
  virtual const char* name() const = 0;
  // Prepares a level; the views must stay valid until the next begin_level (the CPU backend reads
  // the exemplar where the level's searches reach it).
  virtual void begin_level(const ExemplarLevel& exemplar, const JobControl& job) = 0;
  // Exact nearest neighbours; `matches` has one entry per site.
  virtual void nearest_neighbours(const SearchRequest& request, std::span<Match> matches,
                                  const JobControl& job) = 0;
  virtual void vote(const VoteRequest& request, const JobControl& job) = 0;
  virtual BackendReport report() const { return {}; }
};

// The multi-threaded exact CPU reference. threads = 0 uses all hardware threads. The result does not
// depend on the thread count (every site's search and every pixel's average is computed alone).
std::unique_ptr<SynthesisBackend> make_cpu_backend(int threads = 0);

// Re-synthesizes the T' pixels of input.initial (all pixels under the whole-image rule); the others
// are kept bit for bit and act as boundary conditions.
//
// Per level (coarsest first; the first level starts from the downsampled initial result, later
// ones from the previous result upsampled, see upsample_matches, on T' pixels only), EM
// iteration k:
//   M-step: matches q^k for O^{k-1}. The sites search in penalty_groups fixed groups, one group
//           after another; site p's penalty μ_pq = 1 + β·t_q counts t_q = how many sites use q at
//           that moment (earlier groups with their new matches, the rest with q^{k-1}), leaving
//           out p's own current use. Domain: the whole exemplar in every level's first iteration
//           (and always where window_fraction is 1, as at the coarsest level by default), later a
//           window of window_fraction of the exemplar around q^{k-1}. At a refinement level (an
//           exemplar larger than exhaustive_max_side) the centres within refine_radius of q^{k-1},
//           q^0 being the upsampled matches of the level below.
//   E-step: O^k = the μ_p-weighted average of the matched patches, T' pixels only.
// Monotonicity, precisely: with each site's penalty held at the value it searched under, neither
// step raises E = Σ_p μ_p·M(Z_p; Z_q(p)) (Eq. 4): the M-step because each site's previous
// match lies in its domain, the E-step because it is the exact minimizer for fixed matches. Hence
// LevelReport::start_energy[k] >= search_energy[k] >= energy[k]; with β = 0 energy[] never rises
// within a level.
// Reports Progress{"synthesis", level, k, energy, fraction} and a Preview after every iteration.
// Deterministic: the output depends on the seed (penalty groups) only, and backends are exact.
// Throws Error(usage) for mismatched sizes, wrong channel counts or types, an empty exemplar
// T-region, an exemplar smaller than a patch, or options out of range; Error(cancelled) when
// job.stop is triggered.
SynthesisResult synthesize(const SynthesisInput& input, const SynthesisOptions& options,
                           SynthesisBackend& backend, const JobControl& job = {},
                           const PreviewSink& preview = {});

// Checks options on their own (the checks synthesize() makes first); throws Error(usage).
void validate(const SynthesisOptions& options);

}  // namespace retarget
