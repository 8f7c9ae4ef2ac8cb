// F-MultiOp (Dong, Bao, Zhang, Paul, JCST 2012; docs/ARCHITECTURE.md stage 5): chooses how much of a resize
// each operator (crop, seam carving, homogeneous scaling) takes by minimizing a cost that mixes the
// significance the operators remove or distort and the change of the dominant colours, and
// returns the chosen sequence as an OpPlan.
//
// The cost of a plan, evaluated on a working copy (long side <= search_max_side):
//   D_dcd(source, result) + energy_weight * (L_crop + L_seam + L_scale), summed over the axes,
// where the L are fractions of the significance mass: outside the crop window, on the removed
// (or duplicated) seam pixels, and scale_distortion * |1 - scale factor| of the mass being scaled
// (texture_scale_distortion for the T-region's mass, when plan_retarget is given it);
// D_dcd is the distance of dominant-colour percentages (a k-means palette in CIELAB of
// `dominant_colours` colours; 0..sqrt(2)). Removing an unimportant region that covers a fraction b
// of the image changes the percentages by about (1 - b) per unit of width removed, while scaling
// costs scale_distortion * energy_weight per unit: with energy_weight = 1 F-MultiOp would crop or
// carve a flat region only when it covers more than about half of the image and otherwise scale
// (it chose pure scaling on all six photos we tried). The default of 8 was chosen on photos of
// ../shared/data (dandelions, chelsea, meadow, dogs, squirrel, stream at 50% width): there it
// carves 30-150 seams through low-significance texture and lowers both the coherence and the
// completeness distances of the result (similarity.hpp) on every photo against energy_weight = 1;
// 16 chose the same plans on five of the six.
// The search splits each axis' change between the operators on a grid of search_steps steps
// (width first, then height on the result; see multiop.cpp), then builds the plan at full
// resolution: crop window, seams found on the full-resolution image, one final ScaleOp.
#pragma once

#include <memory>

#include "retarget/image.hpp"
#include "retarget/op_plan.hpp"
#include "retarget/progress.hpp"
#include "retarget/seam_carving.hpp"

namespace retarget {

enum class Method { scale, crop, seam, multiop };

struct MultiOpOptions {
  SeamOptions seams;
  int search_steps = 8;           // the amounts are searched in steps of 1/search_steps of the change
  int search_max_side = 256;      // the search evaluates candidates on a copy at most this large
  double energy_weight = 8.0;     // weight of the significance term against the colour term
  double scale_distortion = 0.5;  // significance lost per pixel of scaling, relative to removal
  // The same in the T-region (plan_retarget's `texture`), where a squeezed texel shows and a
  // squeezed sky does not. At 1.0 the lattices of tests/bench/texel_aspect.py keep their texels'
  // aspect (median 0.99 at 50% width, 0.67 at 0.5), and blind reviewers judging both builds
  // preferred them equally often.
  double texture_scale_distortion = 1.0;
  // When the plan enlarges an axis, the significance of the pixels outside the T-region (in 0..1,
  // exclusive) rises by this much, up to 254/255: an inserted seam duplicates what it passes, and
  // only in texture does the synthesis re-create it, so seams should pass there and not double a
  // wheel or stretch a face. Blind reviewers judging 16 photos at 150% width with and without it
  // preferred it on 59% / 55% of the changed sheets; the same raise when shrinking lost (29-38%).
  double enlarging_structure_significance = 0.15;
  int dominant_colours = 8;  // size of the dominant colour descriptor's palette
  // A plan made for a reduced copy of the same photo and target (the editor's proxy): when set,
  // the plan takes its operators, scaled (columns cropped and where, seams per axis), instead of
  // searching, so that the full-resolution result is the proxy's at a larger size. The seams are
  // found again at this resolution; the kept regions' rules still hold.
  std::shared_ptr<const OpPlan> guide;
};

// Throws Error(usage) for a target outside 1..4x the source (width x height) on either axis.
void check_target_size(int target_width, int target_height, int width, int height);

// Plans a resize of `image` (with its 1-channel f32 `significance` of the same size; the image may
// also be a reduced copy, as the structure smoothing of a large photo gives, upsampled where the
// full-size plan needs its intensities) to
// target_width x target_height with one method. Both axes may change; each may shrink or enlarge
// (enlarging seams insert at most 2x per step, larger factors take several steps).
// Every method stores the cost above of its plan in plan.cost; for Method::multiop it is never
// above that of the single-operator plans. Deterministic. Reports Progress{stage "plan"}.
// Throws Error(usage) for a target outside 1..4x the source on either axis or a method that cannot
// reach it (crop cannot enlarge) or options out of range; Error(cancelled) when job.stop is
// triggered.
OpPlan plan_retarget(const Image& image, const Image& significance, int target_width, int target_height,
                     Method method, const MultiOpOptions& options = {}, const JobControl& job = {});

// The same, keeping the regions of `keep` (1-channel u8 of the image's size, non-zero = keep;
// may be empty) whole: each connected region moves as one rigid piece, pixel for pixel. No seam
// enters a region (see rigid_regions), the crop window holds all of them whenever the kept span
// fits in it (otherwise the crop is reduced and scaling takes the rest), and the final scale
// copies every column and row that holds a kept pixel unscaled (ScaleOp's kept spans). A seam
// crosses a region only where no seam can avoid it (the region spans the image). The regions of
// `whole` (same format, may be empty) are kept from seams and the crop in the same way but may
// be scaled: squeezed perhaps, never cut off or carved. Throws Error(usage), besides the reasons above, when
// the kept columns or rows alone exceed the target.
OpPlan plan_retarget(const Image& image, const Image& significance, const Image& keep, const Image& whole,
                     int target_width, int target_height, Method method, const MultiOpOptions& options = {},
                     const JobControl& job = {});

// The same, where the crop may leave out whole (but never cut) every connected region of keep and
// whole that lies entirely in `droppable` (same format, may be empty): objects a photographer
// would rather crop off than squeeze the photo for. Their pixels still count as kept mass, so the
// crop leaves one out only where that costs less than scaling. Scaling the pixels of `texture`
// (the T-region, same format, may be empty) costs texture_scale_distortion instead of
// scale_distortion, and when an axis grows the other pixels' significance rises by
// enlarging_structure_significance.
OpPlan plan_retarget(const Image& image, const Image& significance, const Image& keep, const Image& whole,
                     const Image& droppable, const Image& texture, int target_width, int target_height,
                     Method method, const MultiOpOptions& options = {}, const JobControl& job = {});

// What a seam may not take so that every connected region of `keep` (non-zero pixels) moves as
// one piece: the region grown by a pixel (which closes the diagonal gaps a seam could slip
// through), filled between its first and last pixel in every row and in every column. A seam
// that never enters it passes each region on the same side in all of the region's rows.
// Returns a 0/255 u8 mask of keep's size (empty for an empty keep).
Image rigid_regions(const Image& keep);

const char* to_string(Method method);

}  // namespace retarget
