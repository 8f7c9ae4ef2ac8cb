// The few EXIF edits the engine needs, on the raw EXIF block of a Photo (via libexif, LGPL).
#pragma once

#include <cstdint>
#include <vector>

namespace retarget {

// The EXIF orientation tag (1..8), or 1 when the block is empty, unreadable or has none.
int exif_orientation(const std::vector<std::uint8_t>& exif);

// Returns a copy of the block with Orientation = 1 and PixelXDimension/PixelYDimension set to the
// given size (the tags are updated where present). An empty or unparsable block comes back empty
// rather than carrying bytes we could not check.
std::vector<std::uint8_t> exif_for_output(const std::vector<std::uint8_t>& exif, int width, int height);

}  // namespace retarget
