// Reads the back buffer (after the frame is drawn, before the swap) into an RGB image for
// --screenshot and the README pictures. GL thread only.
#pragma once

#include "retarget/image.hpp"

namespace studio {

retarget::Image read_framebuffer(int width, int height);

}  // namespace studio
