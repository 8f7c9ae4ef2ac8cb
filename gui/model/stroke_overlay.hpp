// The strokes as a picture for the canvas: an RGBA8 image at a reduced size whose channels are
// the coverage of the four tools (r = T add, g = T remove, b = protect, a = discard), with later
// strokes overriding earlier ones the way the engine applies them. It shows what was painted at
// once, before the engine has recomputed the T-mask and the significance.
//
// Cost grows with the stroke's bounding box times its points, so the App builds it on a
// background task from a copy of the strokes and uploads the finished image on the GL thread.
#pragma once

#include <vector>

#include "retarget/image.hpp"
#include "retarget/strokes.hpp"

namespace studio {

// Scale from photo pixels to overlay pixels: the overlay's long side is at most `max_side`.
float overlay_scale(int photo_width, int photo_height, int max_side);

// A photo-proportioned RGBA8 overlay of all strokes (empty list: all zero).
retarget::Image stroke_overlay(const std::vector<retarget::Stroke>& strokes, int photo_width,
                               int photo_height, int max_side = 1024);

// Paints one more stroke over an overlay made by stroke_overlay() for the same photo.
void paint_overlay(retarget::Image& overlay, const retarget::Stroke& stroke, float scale);

}  // namespace studio
