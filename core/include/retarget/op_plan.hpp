// OpPlan: the record of a multi-operator resize (crop window, every seam path, scale sizes) that
// replays on any image of the source size — the photo, a mask, or a coordinate image, which
// yields the BackwardMap (output pixel -> source coordinate) that the synthesis needs.
#pragma once

#include <string>
#include <string_view>
#include <variant>
#include <vector>

#include "retarget/image.hpp"
#include "retarget/seam_carving.hpp"

namespace retarget {

enum class Axis { width, height };

// Keep the window (x, y, width, height) of the current image.
struct CropOp {
  int x = 0, y = 0, width = 0, height = 0;
};

// Remove or insert seams along one axis. For `axis == height` the seams are horizontal: they are
// stored as vertical seams of the transposed image (seam[x] = y).
// Removal: sequential seams (each in the coordinates left by the previous ones).
// Insertion: seams in the coordinates of the image before this op, disjoint in every row (not
// necessarily connected: see seams_in_source).
struct SeamOp {
  Axis axis = Axis::width;
  bool insert = false;
  std::vector<Seam> seams;
};

// Columns or rows [begin, end) of the image an op applies to.
struct Span {
  int begin = 0, end = 0;
  bool operator==(const Span&) const = default;
};

// Resample the current image to width x height (area averaging when shrinking, bilinear when
// enlarging; nearest for masks). The kept columns and rows (sorted, disjoint, in the coordinates
// of the image before the op) are copied unscaled: the rest of each axis is resampled to make up
// the difference, so a protected object inside them is translated, never squeezed. Without kept
// spans on an axis, all of it scales.
struct ScaleOp {
  int width = 0, height = 0;
  std::vector<Span> keep_columns{}, keep_rows{};
};

// Whether kept spans along an axis of `length` pixels leave a scale to `target` possible: they
// are no longer than the target, and they leave something to resample unless the length stays.
bool kept_spans_fit(const std::vector<Span>& spans, int length, int target);

using Op = std::variant<CropOp, SeamOp, ScaleOp>;

struct OpPlan {
  int source_width = 0, source_height = 0;
  int target_width = 0, target_height = 0;
  std::string method;   // "scale", "crop", "seam" or "multiop"
  std::vector<Op> ops;  // applied in order
  double cost = 0.0;    // F-MultiOp's cost of this plan (every method; see multiop.hpp), for reports
};

// Applies the plan to an image of the plan's source size (any channels/type).
// Throws Error(usage) if the size differs or the plan is inconsistent.
Image apply_plan(const OpPlan& plan, const Image& image, Resample mode = Resample::linear);

// The BackwardMap: a 2-channel f32 image of the target size holding, per output pixel, the source
// coordinate (x, y) it came from, in source pixels (the centre of source pixel (i,j) is (i,j)).
// Equals apply_plan(plan, coordinate image, Resample::linear).
Image backward_map(const OpPlan& plan);

// JSON (de)serialization. plan_from_json validates every field (sizes, seam lengths and
// continuity, crop inside the image) and throws Error(bad_input) with the reason.
std::string plan_to_json(const OpPlan& plan);
OpPlan plan_from_json(std::string_view json);

}  // namespace retarget
