// Significance from saliency (paper 3.3, docs/ARCHITECTURE.md stage 3): the texture saliency of the T-region
// (Gabor + colour uniqueness with a centre prior on super-pixels at three scales, refined per
// pixel), its combination with the global saliency of the NT-region into one significance map,
// and the whole stage in one call that computes the shared super-pixels and Gabor responses once.
//
// All maps are at analysis resolution (the photo given, long side <= 1024 by the pipeline's
// convention); the caller upsamples.
//
//   retarget::SaliencyResult r = retarget::saliency_significance(photo, tmask);
//   // r.significance: f32 in [1/255, 254/255]; r.texture, r.global: the two parts in [0,1]
#pragma once

#include <vector>

#include "retarget/global_saliency.hpp"
#include "retarget/image.hpp"
#include "retarget/progress.hpp"
#include "retarget/slic.hpp"

namespace retarget {

// SLIC segmentations of one photo at several M, computed once and shared by the stages.
struct SuperpixelSet {
  std::vector<int> requested;              // the M asked for, in order
  std::vector<Superpixels> segmentations;  // one per entry of `requested`
  // The segmentation computed for M, or nullptr.
  const Superpixels* find(int superpixels) const;
};

// Runs slic() once per distinct M of `counts` (base gives compactness and iterations). SLIC costs
// per pixel, so a coarse scale runs on a copy of the photo downscaled by a power of two (area
// averaging) as long as its super-pixels stay at least 16 px across there, and its labels are
// upsampled by nearest neighbour: at 1024 px, M = 100 runs at 1/4 and M = 500 at 1/2 size, with
// boundaries accurate to the factor (under 1/8 of a super-pixel's width).
// Throws as slic() does; Error(cancelled) between runs when job.stop is triggered.
SuperpixelSet make_superpixel_set(const Image& photo, const std::vector<int>& counts,
                                  const SlicOptions& base = {}, const JobControl& job = {});

struct TextureSaliencyOptions {
  std::vector<int> scales{100, 500, 1000};  // M of the three patch scales (paper)
  float sigma_s2 = 0.5f;       // sigma_s^2 of the uniqueness' spatial weight, coordinates in [0,1] (paper)
  float lambda = 9.0f;         // centre prior (paper)
  bool refine = true;          // the per-pixel Gaussian-weighted refinement
  float refine_sigma = 30.0f;  // its sigma (paper); units in texture_saliency's comment
  int gabor_frequencies = 4;
  int gabor_orientations = 6;
  float gabor_max_frequency = 0.25f;  // cycles per analysis pixel (wavelengths 4..32 px)
  SlicOptions slic;                   // compactness and iterations (superpixels is overridden per scale)
};

// Texture saliency of the T-region (tmask non-zero) of a photo (1..4 channels, any sample type),
// per the paper's section 3.3:
//  - Gabor responses (4 frequencies x 6 orientations) are computed once, on lightness; at each
//    scale M every super-pixel A_i gets its mean CIELAB colour C_i and the 48-D texture feature
//    G_i (mean and standard deviation of each magnitude, see gabor_patch_features), both over its
//    T-pixels only and normalized to [0,1] per dimension (min-max over the scale's T
//    super-pixels; a colour dimension spanning under 10 CIELAB units is not stretched, so the
//    chroma noise of a grey texture does not become a feature).
//  - Uniqueness (Eq. 2): U_i = t_i * sum_j w(A_j) exp(-D_s(A_i,A_j) / sigma_s^2) *
//    (||C_i - C_j||^2 + ||G_i - G_j||^2), j over the super-pixels with T-pixels, w(A_j) their
//    T-pixel count, t_i the T fraction of A_i, D_s the squared distance of the T-pixel centroids
//    in [0,1] coordinates. The printed equation has w(A_i) inside the sum over j, which would only
//    scale U_i by the size of A_i; we keep the two roles the text gives it, "patches with more
//    T-pixels contribute higher weights" (w(A_j)) and a patch straddling the T-region counting
//    by its texture part (t_i).
//  - Centre prior (H_i, unnumbered): mean over the T-pixels of A_i of exp(-lambda ||x_j - x_c||^2), x in
//    [0,1] per axis; S_i = U_i H_i, normalized to max 1 per scale; the scales are averaged.
//  - Refinement (S~_i, unnumbered): every T-pixel i becomes the normalized Gaussian-weighted mean of the
//    coarse saliency S_j of the finest-scale super-pixels j around it (its own, its neighbours and
//    theirs), exp(-(||c_i - c_j||^2 + ||g_i - g_j||^2 + ||x_i - x_j||^2) / (2 sigma)), sigma = 30,
//    as in the element-to-pixel up-sampling of Perazzi et al. that the paper cites. Units (ours,
//    so one sigma is meaningful for all three and the result does not depend on the analysis
//    size): c in CIELAB (L 0..100), g the 24 magnitudes in percent of their range over the T
//    super-pixels, root-mean-square over the filters, x in percent of the image's long side; so
//    sigma = 30 is a standard deviation of about 5.5 units of each.
// Returns a 1-channel f32 map of the photo's size, rescaled to [0,1] over the T-region and 0
// outside it (all 0 when the mask has no T-pixel).
// Throws Error(usage) for an empty photo, a tmask that is not 1-channel u8 of its size or bad
// options; Error(cancelled) when job.stop is triggered.
Image texture_saliency(const Image& photo, const Image& tmask, const TextureSaliencyOptions& options = {},
                       const JobControl& job = {});

// The same on precomputed super-pixels: `superpixels` must hold every M of options.scales.
Image texture_saliency(const Image& photo, const Image& tmask, const SuperpixelSet& superpixels,
                       const TextureSaliencyOptions& options = {}, const JobControl& job = {});

// How the texture and global maps are balanced (see combine_significance).
struct CombineOptions {
  // Target ratio mean(T part) / mean(NT part), interpolated by the T-region's area fraction a_T:
  // rho = balance_small_t + (balance_large_t - balance_small_t) * a_T.
  float balance_small_t = 0.5f;
  float balance_large_t = 1.0f;
  // The NT mean used above is at least this, so that a near-empty global map (manifold ranking on
  // a plain NT-region scores almost everything 0) does not flatten the texture map to nothing.
  float min_nt_reference = 0.1f;
};

// One significance map from the two saliencies (1-channel f32 of tmask's size, [0,1]):
//  - NT pixels take the global saliency as it is;
//  - T pixels take the texture saliency times k, with k chosen so that
//    mean over T = rho * max(mean over NT of the global map, min_nt_reference), rho from
//    CombineOptions. The paper
//    replaces the T part by the texture map and warns that the balance breaks when T saliency is
//    much lower or higher than NT's, "especially when the sizes of T- and NT-regions are similar",
//    and adjusts by the T-area percentage. Our rule: texture is re-synthesized after the resize,
//    so on a small T-region it matters half as much as the objects (rho = 0.5); as T grows to
//    fill the picture it becomes the content and approaches parity (rho -> 1). k is capped so that
//    the T part stays <= 1 (then the ratio is below rho). With no NT pixel, k = 1; with no T pixel
//    the global map is used alone.
//  - The result v is mapped affinely to 1/255 + v * 253/255, so automatic values never reach the
//    0 and 1 that significance.hpp reserves for the user's discard and protect.
// Throws Error(usage) for maps or a mask of different sizes or wrong types.
Image combine_significance(const Image& texture_sal, const Image& global_sal, const Image& tmask,
                           const CombineOptions& options = {});

struct SaliencyOptions {
  TextureSaliencyOptions texture;
  GlobalSaliencyOptions global;
  CombineOptions combine;
};

struct SaliencyResult {
  Image significance;                                    // combined, [1/255, 254/255]
  Image texture;                                         // texture_saliency()
  Image global;                                          // the global saliency
  GlobalMethod method = GlobalMethod::manifold_ranking;  // which global method ran
};

// The whole significance stage: one set of super-pixels for the texture scales, the ranking graph
// and the hierarchy (shared where the M agree, as with the defaults 100/500/1000), then both
// saliencies and their combination. Reports Progress{stage "significance"}.
// Throws as texture_saliency() and global_saliency() do.
SaliencyResult saliency_significance(const Image& photo, const Image& tmask,
                                     const SaliencyOptions& options = {}, const JobControl& job = {});

}  // namespace retarget
