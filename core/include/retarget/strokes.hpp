// Brush strokes as data (the editor's mask corrections): a stroke is a record of tool, radius,
// hardness and points in photo pixels; it is rasterized on demand at whatever resolution a stage
// works at, so an edit made on a 24 MP photo costs the analysis only its 1024-px share.
#pragma once

#include <vector>

#include "retarget/image.hpp"

namespace retarget {

enum class StrokeTool {
  tmask_add,     // paint texture (T-region) into the mask
  tmask_remove,  // erase texture from the mask
  protect,       // significance -> 1: never carve or re-synthesize away
  discard,       // significance -> 0: remove first
};

struct StrokePoint {
  float x = 0, y = 0;  // photo pixels (full resolution), pixel centres at integers
  bool operator==(const StrokePoint&) const = default;
};

struct Stroke {
  StrokeTool tool = StrokeTool::tmask_add;
  float radius = 20.0f;   // photo pixels
  float hardness = 0.8f;  // 0..1: fraction of the radius painted at full strength, then a linear falloff
  std::vector<StrokePoint> points;                 // the brush path; one point is a dab
  bool operator==(const Stroke&) const = default;  // the same tool, brush and path, exactly
};

// Coverage of one stroke (0..1) at a mask pixel of a mask `scale` times the photo size: the brush
// profile at the distance to the nearest segment of the path.
float stroke_coverage(const Stroke& stroke, float mask_x, float mask_y, float scale);

// Applies strokes in order to a T-mask (1-channel u8, 0/255) and a significance map (1-channel f32,
// [0,1]), both of the same size, which may be smaller than the photo (scale = mask width / photo
// width). Later strokes win over earlier ones. T tools set or clear a pixel where coverage >= 0.5;
// protect/discard blend towards 1/0 by coverage (s + c(1 - s) and s(1 - c)), reaching exactly 1/0
// in the hard core of the brush. Either map may be empty (then it is skipped). Only pixels inside
// each stroke's bounding box are visited. Throws Error(usage) for mismatched sizes.
void apply_strokes(const std::vector<Stroke>& strokes, float scale, Image* tmask, Image* significance);

// Rasterizes strokes into a 1-channel u8 coverage mask (max over strokes, 0..255) of the given
// size, for the editor's overlay and for tests.
Image rasterize_strokes(const std::vector<Stroke>& strokes, int width, int height, float scale);

}  // namespace retarget
