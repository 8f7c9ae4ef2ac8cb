// The significance map: per-pixel importance in [0,1] that the resizing operators must keep. The
// pipeline's map comes from the saliency stage (saliency.hpp); the gradient magnitude here is the
// plain map for tools and tests that run an operator without it.
//
// Reserved values: exactly 1 means "protect" (never carve there), exactly 0 means "discard"
// (carve there first). Automatic maps therefore stay inside [1/255, 254/255].
#pragma once

#include "retarget/image.hpp"

namespace retarget {

// Gradient-magnitude significance of a photo (any channel count, u8/u16/f32): Sobel on luminance,
// divided by its 99th percentile, clamped into [1/255, 254/255]. Returns a 1-channel f32 image of
// the photo's size. Throws Error(usage) for an empty image.
Image gradient_significance(const Image& photo);

// Converts an 8-bit map as read by load_map (0..255) to a significance image (f32, 0..1 exactly,
// so 0 and 255 keep their discard/protect meaning). Throws Error(usage) if it is not 1-channel u8.
Image significance_from_map(const Image& map8);

}  // namespace retarget
