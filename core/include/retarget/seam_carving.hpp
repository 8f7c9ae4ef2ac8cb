// Seam carving with forward energy (Rubinstein, Shamir, Avidan 2008) on a significance map:
// the seam-removal and seam-insertion operator of F-MultiOp. Works on vertical seams (changing
// the width); callers transpose for horizontal ones.
#pragma once

#include <vector>

#include "retarget/image.hpp"
#include "retarget/progress.hpp"

namespace retarget {

// A vertical seam: seam[y] is the x of the pixel it passes in row y; |seam[y] - seam[y-1]| <= 1.
using Seam = std::vector<int>;

// How replayed pixels are produced: `linear` averages (photos, coordinate images), `nearest`
// copies a neighbour (masks, labels) so no new values appear.
enum class Resample { linear, nearest };

// Significance of a pixel that no seam may cross while any path avoids it (see find_seams).
constexpr float kRigidSignificance = 2.0f;

struct SeamOptions {
  // Cost of a pixel = significance_weight * significance + forward-energy cost of the edges the
  // removal creates (intensities in [0,1]). 1 and 0 in the map are hard protect/discard.
  float significance_weight = 4.0f;
  bool forward_energy = true;
  // Images whose larger side exceeds this (0: none) find their seams on a copy of this size, and
  // each seam is then followed at full resolution within a corridor of its footprint widened by
  // the scale factor plus one pixel on each side. The exact search costs the seam count times the
  // area, which at 24 MP took 20 s; the corridors cost the seam count times the height.
  int exact_max_side = 1536;
};

// Finds `count` seams removed one after another from an image of width W (0 <= count <= W; with
// count == W the last seam is the one column left, which a 2x insertion step needs); seam i
// is in the coordinates of the image left after removing seams 0..i-1. `image` gives the
// intensities for forward energy (any channel count), `significance` is 1-channel f32 of the same
// size. Protected pixels (significance >= 1) are crossed only when no seam can avoid them;
// discarded ones (<= 0) are taken first. Rigid pixels (>= kRigidSignificance) are crossed only
// when no seam can avoid them at any cost: a seam crosses any number of protected pixels first (a
// kept piece beside a protected band that spans the photo stays whole). An image larger than
// options.exact_max_side gets the coarse-to-fine seams described there: each is a minimum seam
// within its corridor. Reports Progress{stage "seams"} and honours cancellation. Throws Error(usage) for
// mismatched sizes or count out of range.
std::vector<Seam> find_seams(const Image& image, const Image& significance, int count,
                             const SeamOptions& options = {}, const JobControl& job = {});

// Removes sequential seams (as returned by find_seams) from any image of the same size. Throws
// Error(usage) for seams of the wrong length, outside the image, not connected, or as many as the
// width (nothing would be left).
Image remove_seams(const Image& image, const std::vector<Seam>& sequential);

// remove_seams for seams already mapped to source coordinates (seams_in_source), so that several
// images carved by the same seams map them once. Throws Error(usage) for seams of the wrong
// length, as many as the width, or leaving the image or meeting in a row.
Image remove_source_seams(const Image& image, const std::vector<Seam>& source);

// Maps sequential seams back to the coordinates of the image they were found on: the result is
// `count` seams of that image, pairwise disjoint in every row. Used for insertion.
std::vector<Seam> seams_in_source(const std::vector<Seam>& sequential, int width);

// Inserts one new column next to every pixel of the (source-coordinate, disjoint) seams: the new
// pixel is the average of the seam pixel and its right neighbour (linear; at the last column it
// duplicates) or a copy of the seam pixel (nearest). The width grows by seams.size(), which must
// not exceed the width (at most 2x). Source seams need not be connected (mapping sequential seams
// back can split them); they must lie inside the image and not overlap, else Error(usage).
Image insert_seams(const Image& image, const std::vector<Seam>& source_seams, Resample mode);

}  // namespace retarget
