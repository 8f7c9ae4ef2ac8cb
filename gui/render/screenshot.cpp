// read_framebuffer: glReadPixels is bottom-up, images are top-down (see screenshot.hpp).
#include "screenshot.hpp"

#include <epoxy/gl.h>

#include <cstring>
#include <vector>

namespace studio {

retarget::Image read_framebuffer(int width, int height) {
  retarget::Image img(width, height, 3, retarget::SampleType::u8);
  std::vector<std::byte> buf(img.size_bytes());
  glPixelStorei(GL_PACK_ALIGNMENT, 1);
  glReadBuffer(GL_BACK);
  glReadPixels(0, 0, width, height, GL_RGB, GL_UNSIGNED_BYTE, buf.data());
  for (int y = 0; y < height; ++y)
    std::memcpy(img.row<std::byte>(y), buf.data() + (height - 1 - y) * img.stride(), img.stride());
  return img;
}

}  // namespace studio
