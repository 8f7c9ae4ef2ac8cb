// Pictures of intermediate maps for dumps, reports and screenshots: every map becomes an 8-bit
// image of the photo's size that a person can look at.
#pragma once

#include <string>
#include <vector>

#include "retarget/image.hpp"
#include "retarget/seam_carving.hpp"

namespace retarget {

// Rescales a 1-channel map so that its 1st..99th percentiles span 0..1 (robust to outliers such
// as the heavy tail of the reliability). `log_scale` maps log(1 + v) instead (for R).
Image normalized_for_display(const Image& map, bool log_scale = false);

// Resizes any image to width x height (area when shrinking, bilinear or nearest when enlarging).
Image resize_image(const Image& image, int width, int height, Resample mode);

// The photo (as 8-bit RGB, at the labels' size) with super-pixel boundaries drawn in yellow.
// `labels` is 1-channel u16; the photo is resized to its size first.
Image draw_superpixel_boundaries(const Image& photo, const Image& labels);

// One picture of a contact sheet and the lines of text printed under it.
struct SheetTile {
  Image image;                     // any channels and sample type
  std::vector<std::string> label;  // one entry per line (ASCII)
};
constexpr int kContactSheetGap = 8;  // pixels between tiles

// Puts the tiles side by side on white, each resized to `height` with its aspect kept, with their
// labels in a band below; the text shrinks to fit a narrow tile. Returns 8-bit RGB, exactly
// Σ tile widths + kContactSheetGap·(n−1) wide (`retarget eval` writes one per photo).
// Throws Error(usage) for no tiles, an empty tile or height < 1.
Image draw_contact_sheet(const std::vector<SheetTile>& tiles, int height);

}  // namespace retarget
