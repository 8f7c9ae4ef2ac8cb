// Merge of T- and NT-regions (paper 3.6, docs/ARCHITECTURE.md stage 8): the synthesized T-region and the kept
// NT-region meet along a seam that the synthesis may have broken. The merge grows that boundary
// 4 px inward and outward into a band and re-synthesizes the band alone, with the whole original
// photo as exemplar, so that patches straddling the boundary are copied from places where T and NT
// met in the original.
//
//   retarget::MergeResult m = retarget::merge({photo, synthesized, tmask_out, backward_map}, {}, *cpu, job);
#pragma once

#include "retarget/image.hpp"
#include "retarget/progress.hpp"
#include "retarget/synthesis.hpp"

namespace retarget {

struct MergeInput {
  SharedImage original;         // the whole original photo (the exemplar), as for SynthesisInput::exemplar
  SharedImage result;           // the synthesized image at the target size
  SharedImage result_mask;      // T-mask' of the result: 1-channel, T where >= half the full scale
  SharedImage backward_map;     // 2-channel f32 BackwardMap of the result (output pixel -> source pixel)
  SharedImage keep{};           // kept objects at the result's size (may be empty): never in the band
  SharedImage original_keep{};  // the same at the original's size: never copied into the band
};

// The band's synthesis: one level at the target resolution (a 9 px band vanishes in a pyramid)
// with the finest level's ω (0.1) and search schedule (full first, then 20 % windows), 4
// iterations. The whole-image rule is always off here. The large-photo rule of synthesize() holds
// here too (exhaustive_max_side): for a photo over 512 px that level runs at the working
// resolution, where the band is thinner (2.25 px at 2048 px) but its exhaustive search cheap, and
// refinement levels bring it up to the full resolution with 4 iterations in ±64 px windows (wide:
// a thin band has few sites). Where the band vanishes at the working resolution, the refinement
// windows start at the BackwardMap coordinate. Measured on a 2048x1536 photo to half width (18355
// band sites, 2-core CPU): exhaustive at full resolution 14.4 s, final energy (Eq. 4) 448; this rule
// 3.7 s, 502 (±8 px, 2 iterations: 2.2 s, 692). The iterations after a refinement level's first
// search ±8 px: on a 6000x4000 photo to half width (32865 band sites at full size) the band took
// 11.4 s at ±64 throughout and takes 5.9 s so, its final energy 859 against 914, and the results
// differ in 0.001 % of the pixels by more than 30 of 255.
SynthesisOptions band_synthesis_options();

struct MergeOptions {
  int band_radius = 4;  // pixels grown on each side of the T/NT boundary (paper: 4)
  SynthesisOptions synthesis = band_synthesis_options();
};

struct MergeResult {
  Image output;               // RGB f32: `result` with the band re-synthesized
  Image band;                 // 1-channel u8, 255 on the band
  SynthesisResult synthesis;  // the band synthesis' report (levels empty when the band is empty)
};

// Pixels within `radius` (Euclidean) of the T/NT boundary of `mask`, on either side: the mask
// dilated minus the mask eroded, both by a disc. The image border is not a boundary.
// Returns 1-channel u8 (255 in the band). Throws Error(usage) for an empty or multi-channel mask
// or a radius outside 0..64.
Image boundary_band(const Image& mask, int radius);

// Re-synthesizes the boundary band of `input.result`; pixels outside the band are kept bit for bit.
// Reports Progress{"merge", ...} after every EM iteration and Previews as synthesize() does.
// Throws what synthesize() throws, and Error(usage) when the sizes disagree or the radius is out
// of range 0..64. A mask without both T and NT pixels gives an empty band and returns the result.
// The input is taken by value: a caller that moves it in spares copies of the photo-sized images.
MergeResult merge(MergeInput input, const MergeOptions& options, SynthesisBackend& backend,
                  const JobControl& job = {}, const PreviewSink& preview = {});

}  // namespace retarget
