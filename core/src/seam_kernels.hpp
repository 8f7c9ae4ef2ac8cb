// The pieces of forward-energy seam carving shared by the exact seam finder (seam_carving.cpp)
// and the coarse-to-fine one for large images (seam_refinement.cpp), so that both score a seam
// with the same arithmetic.
#pragma once

#include <vector>

#include "retarget/image.hpp"
#include "retarget/progress.hpp"
#include "retarget/seam_carving.hpp"

namespace retarget::detail {

// One run of the forward-energy recurrence for n pixels of a row. `r` and `u` are the intensities
// of this row and the row above, `p` the pixel costs, `mp` the row above of M; all point at the
// first pixel of the run and are readable one element before and after it (the padding).
void forward_run(const float* r, const float* u, const float* p, const double* mp, double* out, int n);

// The predecessor offset (-1, 0, 1) that forward_run chose for pixel x (same arithmetic, same ties).
int predecessor(const float* r, const float* u, const double* mp, int x);

// The costs that stand for protected (big) and rigid pixels in an image of `height` rows (see
// seam_carving.cpp's comment on precision), and a pixel's cost from its significance.
struct ReservedCosts {
  float big = 0.0f, rigid = 0.0f;
};
ReservedCosts reserved_costs(int height, float weight);
float pixel_cost(float significance, const ReservedCosts& reserved, float weight);

// The intensities of row y in [0,1] (Rec. 601 luminance for colour, the grey channel otherwise,
// alpha ignored; NaN counts as 0).
void intensity_row(const Image& image, int y, float* out);

// find_seams for an image whose larger side exceeds options.exact_max_side: the seams of a copy of
// that size, each followed at full resolution within a few pixels of where it lies.
std::vector<Seam> coarse_to_fine_seams(const Image& image, const Image& significance, int count,
                                       const SeamOptions& options, const JobControl& job);

// `count` seams of `image` following given seams of a reduced copy of it (sequential, on a copy
// `coarse_width` wide and as many rows as the seams have): a plan made for the copy, carried to
// the full resolution with the corridors of coarse_to_fine_seams. Throws Error(usage) when the
// seams cannot come from a reduced copy.
std::vector<Seam> guided_seams(const Image& image, const Image& significance, int count,
                               const std::vector<Seam>& coarse_sequential, int coarse_width,
                               const SeamOptions& options, const JobControl& job);

}  // namespace retarget::detail
