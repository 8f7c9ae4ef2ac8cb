// Global (object) saliency for the NT-region (paper 3.3, last paragraph): graph-based manifold
// ranking (Yang et al., CVPR 2013) when the NT-region covers at least 30% of the image, otherwise a
// hierarchical multi-scale contrast saliency in the spirit of Yan et al. (CVPR 2013), which copes
// better with objects in front of a large textured background.
//
//   retarget::GlobalMethod used;
//   retarget::Image g = retarget::global_saliency(photo, tmask, {}, &used);
#pragma once

#include <vector>

#include "retarget/image.hpp"
#include "retarget/progress.hpp"
#include "retarget/slic.hpp"

namespace retarget {

enum class GlobalMethod { manifold_ranking, hierarchical };

// Graph-based manifold ranking. Nodes are super-pixels; each is joined to its neighbours and their
// neighbours (the 2-ring), and all super-pixels touching the image border are joined to each other
// (the closed loop). w_ij = exp(-d_ij / sigma2), d_ij the CIELAB distance of the mean colours,
// min-max normalized to [0,1] over the graph's edges. Ranking f = (D - alpha W)^-1 y, with the
// diagonal of the inverse set to zero so a query does not rank itself.
// Stage 1: each border side in turn is the background query; S_bq = prod over the four sides of
// (1 - normalized ranking). Stage 2: nodes with S_bq above its mean are foreground queries, and
// their normalized ranking is the saliency.
struct ManifoldRankingOptions {
  float alpha = 0.99f;  // Yang et al.'s value
  float sigma2 = 0.1f;  // Yang et al.'s value, for colour distances in [0,1]
};

// Hierarchical contrast: at each layer (super-pixels, finest first), the region contrast
// C_i = sum_j a_j exp(-D_s(i,j) / sigma_s2) ||c_i - c_j||^2 (a_j the area fraction of region j,
// c the mean CIELAB colour / 100, D_s the squared centroid distance in [0,1] coordinates) times the
// location prior H_i = mean over the region of exp(-lambda ||x - x_c||^2), normalized to [0,1] per
// layer. The layers are then made consistent by the tree-structured inference of Yan et al.: every
// region is linked to the coarser region it overlaps most, and the saliencies minimize
// sum beta (s - s_layer)^2 + sum consistency (s_child - s_parent)^2 (a sparse SPD solve). The map
// is the finest layer's result.
struct HierarchicalOptions {
  float sigma_s2 = 0.4f;     // spatial weighting of the contrast (ours; coordinates in [0,1])
  float lambda = 9.0f;       // location prior, as in the texture saliency and Yan et al.
  float consistency = 0.5f;  // weight of the parent-child term against the data term (beta = 1)
};

struct GlobalSaliencyOptions {
  // Manifold ranking when the NT-region (tmask == 0) covers at least this fraction of the image.
  float ranking_min_nt_fraction = 0.3f;
  bool force = false;  // when true, always use `forced` instead of the rule
  GlobalMethod forced = GlobalMethod::manifold_ranking;
  int ranking_superpixels = 500;                           // M of the ranking graph
  std::vector<int> hierarchy_superpixels{1000, 500, 100};  // M of the layers, finest first
  ManifoldRankingOptions ranking;
  HierarchicalOptions hierarchical;
  SlicOptions slic;  // compactness and iterations (superpixels is overridden)
};

// The method the rule picks for this T-mask (1-channel u8, non-zero = T). An empty mask means no
// texture (all NT). Throws Error(usage) for a mask that is not 1-channel u8.
GlobalMethod choose_global_method(const Image& tmask, const GlobalSaliencyOptions& options = {});

// Manifold-ranking saliency of a photo (any channels/type) on the given super-pixels of its size.
// Returns a 1-channel f32 map of the photo's size in [0,1] (constant per super-pixel).
// Throws Error(usage) for mismatched sizes or fewer than 2 super-pixels.
Image manifold_ranking_saliency(const Image& photo, const Superpixels& sp,
                                const ManifoldRankingOptions& options = {});

// Hierarchical contrast saliency on layers of super-pixels of the photo's size, finest first (at
// least one). Returns a 1-channel f32 map in [0,1]. Throws Error(usage) for mismatched sizes.
Image hierarchical_saliency(const Image& photo, const std::vector<const Superpixels*>& layers,
                            const HierarchicalOptions& options = {});

// Saliency of the whole photo by the method choose_global_method() picks (recorded in *used when
// given), on its own super-pixels. The T-region only decides the method: the texture saliency
// replaces it later (combine_significance). Returns a 1-channel f32 map of the photo's size in
// [0,1]. Throws Error(usage) for an empty photo or a tmask of another size or type;
// Error(cancelled) when job.stop is triggered.
Image global_saliency(const Image& photo, const Image& tmask, const GlobalSaliencyOptions& options = {},
                      GlobalMethod* used = nullptr, const JobControl& job = {});

const char* to_string(GlobalMethod method);

}  // namespace retarget
