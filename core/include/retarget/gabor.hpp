// The Gabor filter bank of the texture saliency (paper 3.3, after Manjunath & Ma's 4 scales x 6
// orientations): complex Gabor responses of a grey image and their per-super-pixel statistics (the
// 48-D texture feature G_i: mean and spread of every response magnitude over a patch).
//
//   const retarget::GaborBank bank = retarget::make_gabor_bank();            // 4 x 6 filters
//   retarget::GaborResponses r = retarget::gabor_filter(grey, bank);          // 24 maps
//   retarget::PatchFeatures g = retarget::gabor_patch_features(r, superpixels, tmask);
#pragma once

#include <cstddef>
#include <vector>

#include "retarget/image.hpp"
#include "retarget/progress.hpp"
#include "retarget/slic.hpp"

namespace retarget {

// A bank of complex Gabor filters h(x) = g_sigma(|x|) * exp(i 2 pi f (x cos theta + y sin theta))
// with an isotropic Gaussian envelope. Frequencies are in cycles per pixel of the image that is
// filtered (the analysis image), octave spaced from the highest: f_k = max_frequency / 2^k.
// Orientations are the direction of the wave vector, theta_o = o * pi / orientations, so theta = 0
// responds to vertical stripes (intensity varying along x) and theta = pi/2 to horizontal ones
// (y grows downwards, so theta = pi/4 is a wave running towards the bottom right).
struct GaborBank {
  std::vector<float> frequencies;   // cycles/pixel, highest first
  std::vector<float> orientations;  // radians in [0, pi)
  float bandwidth_octaves = 1.0f;   // half-peak radial bandwidth; sets the envelope's sigma

  int size() const { return static_cast<int>(frequencies.size() * orientations.size()); }
  // Index of filter (frequency k, orientation o) in gabor_responses' result: k * orientations + o.
  int index(int frequency, int orientation) const {
    return frequency * static_cast<int>(orientations.size()) + orientation;
  }
  // The envelope's standard deviation in pixels for frequency index k.
  float sigma(int frequency) const;
};

// Builds the bank. The defaults are the paper's 4 frequencies x 6 orientations, with the highest
// frequency at 0.25 cycles/pixel (wavelengths 4, 8, 16, 32 px) and a one-octave bandwidth, so
// neighbouring filters overlap at about 60% of their peak in frequency and angle.
// Throws Error(usage) for frequencies outside 1..8, orientations outside 1..16, max_frequency
// outside (0, 0.4] or bandwidth_octaves outside [0.5, 3].
GaborBank make_gabor_bank(int frequencies = 4, int orientations = 6, float max_frequency = 0.25f,
                          float bandwidth_octaves = 1.0f);

// Response magnitudes |grey * h| of every filter of the bank. Frequency k is computed on level k
// of an octave pyramid with the same small separable kernels (an isotropic complex Gabor is
// separable in x and y), about 4/3 of the cost of filtering once at full size, and is kept at
// that level's resolution: level-k sample (i, j) lies on full-resolution pixel (i 2^k, j 2^k).
// Storing the low frequencies small saves three quarters of the memory (and of the page faults
// that dominate on a 1 MP image); sample_row() interpolates them back on the fly.
// Scale: a sinusoid of amplitude a at a filter's frequency and orientation gives a magnitude of
// about a in its own filter, so for grey in [0,1] values stay in [0,1]. The filters are zero-mean.
struct GaborResponses {
  int width = 0, height = 0;  // the filtered image's size
  std::vector<Image> maps;    // bank.size() 1-channel f32 maps in bank.index() order
  std::vector<int> octave;    // per map: its pyramid level k

  int size() const { return static_cast<int>(maps.size()); }
  // Writes row y (0..height-1) of map i at full resolution (width values) into out, bilinearly
  // interpolated from its level, replicating the last samples at the right and bottom edges.
  void sample_row(int i, int y, float* out) const;
  // Map i at full resolution.
  Image full_size(int i) const;
};

// Filters a grey image with the bank. Compute this once per photo and reuse it for every
// super-pixel scale. Throws Error(usage) unless grey is a non-empty 1-channel f32 image or if the
// bank's frequencies are not octave spaced; Error(cancelled) when job.stop is triggered.
GaborResponses gabor_filter(const Image& grey, const GaborBank& bank, const JobControl& job = {});

// The same magnitudes, all at grey's size, in bank.index() order (for display and tests).
std::vector<Image> gabor_responses(const Image& grey, const GaborBank& bank, const JobControl& job = {});

// Per-patch statistics of the response magnitudes: for every super-pixel i, the mean of each of
// the n maps followed by their (population) standard deviations, 2n values (48 for the default
// bank). The paper says "average and variance"; the 48-D feature of Manjunath & Ma, whose 4 x 6
// bank this is, uses the standard deviation, and so do we: it has the magnitudes' units, so after
// the saliency's min-max normalization a few patches with a bright edge (whose variance is an
// order of magnitude above the rest) do not squeeze every other patch into the bottom of the range.
struct PatchFeatures {
  int count = 0;              // patches
  int dims = 0;               // values per patch
  std::vector<float> values;  // count * dims, patch-major
  std::vector<int> pixels;    // pixels that contributed to each patch (0: no statistics, all zero)

  const float* operator[](int i) const { return values.data() + static_cast<std::size_t>(i) * dims; }
  float* operator[](int i) { return values.data() + static_cast<std::size_t>(i) * dims; }
};

// Means and standard deviations of the full-resolution magnitudes over each super-pixel of `sp`. When
// `mask` (1-channel u8 of the same size) is given, only its non-zero pixels count, so a patch that
// straddles the T-region is described by its texture part alone.
// Throws Error(usage) for empty responses or sizes that differ from the labels or the mask.
PatchFeatures gabor_patch_features(const GaborResponses& responses, const Superpixels& sp,
                                   const Image& mask = {});

// The same for several segmentations at once (one result per entry, in order), interpolating each
// response row only once: use this for the saliency's three scales.
std::vector<PatchFeatures> gabor_patch_features(const GaborResponses& responses,
                                                const std::vector<const Superpixels*>& scales,
                                                const Image& mask = {});

}  // namespace retarget
