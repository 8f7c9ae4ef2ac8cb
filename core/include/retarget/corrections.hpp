// User corrections as data: the editor's four brushes rasterized to masks, applied to the T-mask
// (before the saliency) and to the significance map (after it), so that a session can be replayed.
//
//   retarget::Corrections c;
//   c.protect = face_mask;                                     // u8, non-zero = apply
//   retarget::Image t = retarget::apply_tmask_corrections(tmask, c);
//   retarget::apply_significance_corrections(significance, c);  // face -> exactly 1
#pragma once

#include "retarget/image.hpp"

namespace retarget {

// Each mask is 1-channel u8 (non-zero = the brush covers the pixel) or empty (no such stroke).
// A mask of another size than the map it is applied to is resized by nearest neighbour, sampling
// the mask pixel under each target pixel's centre: strokes are painted at photo resolution while
// the maps live at analysis resolution, and nearest keeps a mask binary.
struct Corrections {
  Image tmask_add;     // force T (to be re-synthesized)
  Image tmask_remove;  // force NT (kept as it is, resized by the operators)
  Image protect;       // significance exactly 1: the operators never carve there
  Image discard;       // significance exactly 0: carved first
};

// Returns the corrected T-mask (1-channel u8, 0 or 255 where a brush applies, unchanged elsewhere):
// add -> 255, remove -> 0. Where both cover a pixel, remove wins: keeping pixels as they are is
// the safe side (a wrongly kept pixel is only resized, a wrongly synthesized one is invented).
// Throws Error(usage) if tmask is not a non-empty 1-channel u8 image or a mask is not 1-channel u8.
Image apply_tmask_corrections(const Image& tmask, const Corrections& corrections);

// Sets significance (1-channel f32) to exactly 1.0 under `protect` and exactly 0.0 under `discard`,
// leaving every other pixel bit-for-bit unchanged. Where both cover a pixel, protect wins: losing
// content cannot be undone by the later stages, keeping it can (the user erases the stroke).
// Throws Error(usage) if significance is not a non-empty 1-channel f32 image or a mask is not
// 1-channel u8.
void apply_significance_corrections(Image& significance, const Corrections& corrections);

}  // namespace retarget
