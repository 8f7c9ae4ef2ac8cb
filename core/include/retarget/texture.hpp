// T-region (texture region) detection, paper section 3.2 ("Automatic Texture Detection"):
// RTV reliability -> iterative threshold -> SLIC vote -> graph cut, then an edge-aware upsampling
// of the mask to the photo's full size.
//
//   retarget::TextureMaps t = retarget::detect_texture(photo.pixels);
//   // t.tmask: u8 0/255 of the photo's size, 255 = texture (T-region)
//
// All analysis runs on a working copy whose long side is at most analysis_max_side, so a 24 MP
// photo costs about what a 1 MP one does; only the final upsampling touches every input pixel.
#pragma once

#include "retarget/image.hpp"
#include "retarget/progress.hpp"
#include "retarget/slic.hpp"

namespace retarget {

struct TextureOptions {
  // Working resolution: the photo is reduced (area averaging) so its long side is at most this.
  int analysis_max_side = 1024;

  // Reliability R (paper, Eq. 1, after Xu et al. 2012).
  float sigma = 3.0f;     // Gaussian window of the windowed variations D and L, analysis pixels
  float epsilon = 1e-5f;  // epsilon of R, also the convergence tolerance of the threshold
  float alpha = 0.5f;     // weight of the T side in the iterative threshold
  // ours: run the threshold rule on log(1 + R) instead of R. Inside textures R is heavy-tailed
  // (where the windowed gradients cancel, L ~ 0 and R reaches 1e2..1e4), which drags the plain
  // mean far up: on our 20 composites the plain rule gives R_T ~ 400..1600 and IoU ~ 0 (almost
  // nothing is texture); on log(1 + R) it gives R_T ~ 3..10 and IoU 0.97. log1p keeps the many
  // R ~ 0 pixels of flat regions from pulling the log mean to -inf.
  bool log_threshold = true;
  // ours: R is contrast-invariant (noise in a clear sky scores like grass), so R is multiplied by
  // 1 / (1 + (contrast_floor / D)^4), D = Dx + Dy, which leaves R unchanged where the windowed
  // total variation is well above the floor. Measured at 500 px: skies D ~ 0.004..0.007 with
  // R ~ 4..20; textures D ~ 0.05..0.15 with R ~ 10..50. 0 turns the gate off (the paper's R).
  float contrast_floor = 0.015f;
  // ours: also evaluate R at half the analysis resolution (a 2 sigma window) and keep the larger
  // value, so that large regular textures count: on a close-up brick wall the smooth brick faces
  // have low R at sigma = 3 (brick composites: IoU 0.52..0.83 without, 0.93..0.95 with).
  bool coarse_scale = true;
  // ours: upper bound of R_T. Any monotone signal (edge, ramp) has R <= 2, so a threshold far above
  // that only splits a photo that is all texture into halves: pure grass/gravel/frosted/stream
  // photos are 6..17% T without the cap and 100% with it (composites unchanged). 8 would also
  // make the brick wall 74% T (58% at 10) but marks more of the control photos (astronaut 48% T
  // instead of 42%); falsely marked objects get re-synthesized, which is the worse error.
  // 0 turns the cap off.
  float max_threshold = 10.0f;

  // Super-pixels for the vote (paper: "more than half of its pixels").
  int superpixels = 500;
  float compactness = 10.0f;

  // Graph cut (ours: the paper gives no energy). Unary: -log of a logistic of
  // (log R - log R_T) / unary_temperature, plus vote_weight when the label disagrees with the
  // super-pixel vote. Pairwise: smoothness * exp(-|I_p - I_q|^2 / (2 beta)) on the 8-neighbourhood
  // (diagonals weighted 1/sqrt 2, so boundary length is nearly isotropic), beta = mean
  // |I_p - I_q|^2 of the image (GrabCut's choice), I = RGB in [0,1]. Tuned on the composites:
  // smoothness 4 -> 16 raises mean IoU 0.946 -> 0.967.
  // Only a band of +-band_radius super-pixel steps around the vote mask's boundary is free; the
  // rest keeps its vote label (the cut refines boundaries; it would not move a region's interior).
  float unary_temperature = 1.0f;
  float vote_weight = 1.0f;
  float smoothness = 16.0f;
  float band_radius = 0.5f;
  // The cut runs on a grid whose long side is at most this (the analysis grid when smaller); its
  // result is brought back to analysis size by the guided upsampling below, which re-snaps the
  // boundary to the analysis-size luminance. A coarse cut is both faster and, with that snapping,
  // no worse: composites' mean IoU 0.966 / 0.970 / 0.977 at 512 / 384 / 256, while the cut on a
  // fragmented 500x500 mask (astronaut) took 0.9 s at 512 and 0.15..0.3 s at 256 on a loaded
  // 2-core machine (Boost's BK keeps ~24 bytes per arc; building the graph is mostly page faults).
  int graph_max_side = 256;

  // Upsampling to the full size: a guided filter of the analysis mask, radius in analysis pixels
  // and regularization eps (guide = luminance in [0,1]); its linear coefficients are upsampled and
  // applied to the full-resolution luminance, then thresholded at 0.5.
  int upsample_radius = 4;
  float upsample_eps = 1e-3f;
};

// Wall-clock milliseconds of each sub-stage of detect_texture.
struct TextureTimings {
  double prepare = 0;      // downscale, luminance and colour conversion
  double reliability = 0;  // D, L and R
  double threshold = 0;    // iterative threshold and tmask_raw
  double slic = 0;
  double vote = 0;
  double graphcut = 0;
  double upsample = 0;
  double total = 0;
};

struct TextureMaps {
  Image reliability;        // f32, analysis size: R after the contrast floor (not normalized)
  float threshold = 0;      // R_T, in R units (even when log_threshold is on)
  Image tmask_raw;          // u8 0/255, analysis size: R >= R_T
  Superpixels superpixels;  // of the analysis image
  Image tmask_vote;         // u8 0/255, analysis size: after the super-pixel vote
  Image tmask_cut;          // u8 0/255, analysis size: after the graph cut
  Image tmask;              // u8 0/255, the INPUT's full size: the T-region mask
  TextureTimings ms;
};

// The whole detection. `photo`: 1..4 channels (grey, grey+alpha, RGB, RGBA; alpha ignored), any
// sample type. Reports Progress{"texture", fraction} and honours job.stop between sub-stages
// (throws Error(cancelled)). Throws Error(usage) for an empty photo or an option out of range.
TextureMaps detect_texture(const Image& photo, const TextureOptions& options = {},
                           const JobControl& job = {});

// Per-pixel reliability R (paper, Eq. 1): R = Dx/(Lx+eps) + Dy/(Ly+eps), where
// D = G_sigma * |dS| (windowed total variation) and L = |G_sigma * dS| (windowed inherent
// variation) with forward differences dS. `image`: f32, 1 channel (luminance), or 3/4 channels, in
// which case D and L are summed over the colour channels. With contrast_floor > 0, R is gated as
// described in TextureOptions. Returns f32, 1 channel, same size. Throws Error(usage) for a
// non-f32 or empty image, sigma <= 0, eps <= 0 or a negative floor.
Image rtv_reliability(const Image& image, float sigma = 3.0f, float eps = 1e-5f, float contrast_floor = 0.0f);

// The paper's iterative threshold: R_T = mean(R); repeat R_T' = alpha*mean(R >= R_T) +
// (1-alpha)*mean(R < R_T) until |R_T' - R_T| < eps (at most 1000 rounds). With `log_domain` the rule
// runs on log(R + eps) and the result is mapped back to R units. Throws Error(usage) for a
// non-f32/1-channel image or alpha outside [0,1].
float iterative_threshold(const Image& reliability, float alpha = 0.5f, float eps = 1e-5f,
                          bool log_domain = true);

// Super-pixel vote: a super-pixel is texture (255) when more than half of its pixels are nonzero
// in `mask` (u8). Throws Error(usage) if mask and labels differ in size or type.
Image superpixel_vote(const Image& mask, const Superpixels& superpixels);

// Graph-cut refinement of the vote mask (see TextureOptions for the energy), solved with
// boost::boykov_kolmogorov_max_flow. `reliability` is R,
// `vote` the u8 vote mask, `guide` the analysis image (f32 or u8, 1..4 channels; its colour
// differences drive the contrast-sensitive pairwise term), `step` the super-pixel step that sizes
// the free band. All of the analysis size. Returns u8 0/255.
Image graph_cut_refine(const Image& reliability, float threshold, const Image& vote, const Image& guide,
                       float step, const TextureOptions& options = {});

// Brings an analysis-size u8 mask to the size of `full` (the photo, any type, 1..4 channels) with a
// fast guided filter guided by luminance; `radius` in mask pixels. Returns u8 0/255 of full's size
// (a plain copy when the sizes already agree).
Image upsample_mask(const Image& mask, const Image& full, int radius = 4, float eps = 1e-3f);

}  // namespace retarget
