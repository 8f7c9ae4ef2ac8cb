// Bidirectional similarity (Simakov, Caspi, Shechtman, Irani, CVPR 2008): how well a retargeted
// image keeps the source's patches. Used by `retarget-eval` to compare methods.
//
//   auto s = retarget::bidirectional_similarity(source, result);
//   // s.coherence: every output patch has a close match in the source (no new artefacts)
//   // s.completeness: every source patch has a close match in the output (nothing lost)
#pragma once

#include <cstdint>

#include "retarget/image.hpp"

namespace retarget {

struct SimilarityOptions {
  int patch_size = 7;      // square patches, odd
  int max_side = 256;      // both images are scaled by the factor that brings the source's long side here
  int iterations = 6;      // PatchMatch iterations (propagation + random search)
  std::uint64_t seed = 1;  // PatchMatch initialization; results are deterministic for a seed
};

struct Similarity {
  double coherence = 0.0;     // mean over output patches of the distance to their nearest source patch
  double completeness = 0.0;  // mean over source patches of the distance to their nearest output patch
  double bds() const { return coherence + completeness; }
};

// Distances are mean squared differences per sample of RGB patches with values in [0,1] (so 0 is a
// perfect match and 1 the largest possible); nearest neighbours are found with PatchMatch (Barnes
// et al. 2009), which approximates the exact minimum from above. Grey images are compared as grey.
// Throws Error(usage) if either image is smaller than a patch after scaling, or the channel counts
// differ.
Similarity bidirectional_similarity(const Image& source, const Image& output,
                                    const SimilarityOptions& options = {});

// The coherence half alone, for checking a result against its source: `mean` is
// Similarity::coherence (the same value for the same options), `worst` the mean of the worst 1% of
// the output's patches, where a visible seam or broken edge shows even when the mean hides it.
struct Coherence {
  double mean = 0.0;
  double worst = 0.0;
};
Coherence coherence(const Image& source, const Image& output, const SimilarityOptions& options = {});

}  // namespace retarget
