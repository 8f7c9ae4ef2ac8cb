// Structure smoothing (paper 3.4): RTV structure extraction (Xu, Yan, Xia, Jia, "Structure
// Extraction from Texture via Relative Total Variation", SIGGRAPH Asia 2012). It flattens fine
// texture while keeping the main edges, so that F-MultiOp plans its seams and crops on the scene's
// structure instead of on the large gradients of grass, leaves or gravel.
//
//   retarget::Image s = retarget::smooth_structure(photo.pixels);            // f32, same channels
//   retarget::Image t = retarget::smooth_structure(big, {.max_side = 1024});  // faster, approximate
#pragma once

#include "retarget/image.hpp"
#include "retarget/progress.hpp"

namespace retarget {

struct SmoothingOptions {
  // λ of the RTV objective: how strongly texture is flattened. Meaningful range about (0, 0.05].
  // As in the authors' reference code, the solved system uses λ/2 (see smoothing.cpp).
  float lambda = 0.01f;
  // σ of the Gaussian window of the inherent variation, in pixels of the input: about the largest
  // texture element to remove. Halved after every outer iteration, never below 0.5 px.
  float sigma = 3.0f;
  // ε_s, the floor of the gradient magnitude in the reweighting: larger keeps edges less sharp.
  float sharpness = 0.02f;
  // Outer (reweighting) iterations, each one sparse linear solve per colour channel; 0 returns the
  // input as float. The paper and the reference use 3-4.
  int iterations = 4;
  // Relative residual ||b - A x|| / ||b|| at which each conjugate-gradient solve stops (the
  // reference code's 0.1). Smaller is more exact and slower; 1e-6 is as good as a direct solve.
  float cg_tolerance = 0.1f;
  // 0: smooth at full size. Otherwise, when the longer side exceeds max_side, smooth a reduced copy
  // (long side = max_side, σ scaled with it) and upsample the result bilinearly to the input size.
  // Good enough to drive F-MultiOp planning; not a substitute for full-size output.
  int max_side = 0;
  // With max_side: return the reduced copy's smoothing itself, not upsampled (the caller upsamples
  // what it needs: a 24 MP photo's upsampled RGB f32 is 288 MB).
  bool reduced_output = false;
};

// Smooths a photo (1-4 channels, u8, u16 or f32; f32 is clamped to [0,1]). Returns an f32 image of
// the same size and channels with values in [0,1]. The reweighting uses all colour channels jointly
// (grey or RGB); an alpha channel is carried over unchanged and does not influence the result.
// Reports Progress{"smoothing", 0, iteration, 0, fraction} after each outer iteration and checks
// for cancellation between and inside the linear solves.
// Deterministic: the same input and options give the same bits whatever the thread count.
// Cost: linear in pixels, about 18 floats (72 bytes) of scratch per RGB pixel, 8 per grey pixel;
// see tests/bench/bench_smoothing.cpp for timings (a 2048-px photo is worth a max_side).
// Throws Error(usage) for an empty image or an option out of range, Error(bad_input) for a float
// image with NaN or infinite samples or too large to allocate, Error(cancelled) when job.stop is
// triggered.
Image smooth_structure(const Image& photo, const SmoothingOptions& options = {}, const JobControl& job = {});

}  // namespace retarget
