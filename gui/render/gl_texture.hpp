// A canvas texture fed from an engine image (shared, immutable). Large images are streamed in
// bands of rows over several frames (glTexSubImage2D within a per-frame byte budget) into a back
// texture that replaces the front one when complete, so a 45 MP photo or a new result never
// stalls a frame and never shows half-uploaded. Small images (previews) finish in one step.
//
// GL thread only: every call, including the destructor, must run with the context current.
#pragma once

#include <epoxy/gl.h>

#include <cstddef>
#include <memory>

#include "retarget/image.hpp"

namespace studio {

class GlTexture {
 public:
  GlTexture() = default;
  ~GlTexture();
  GlTexture(const GlTexture&) = delete;
  GlTexture& operator=(const GlTexture&) = delete;

  // Starts showing `image` (no-op when it is the current source). Null clears the texture.
  // `mipmaps`: build a mip chain after the upload (for photos seen zoomed out).
  void set(std::shared_ptr<const retarget::Image> image, bool mipmaps = false);
  // Uploads pending rows within `budget` bytes (at least one row); returns the bytes uploaded.
  std::size_t upload_step(std::size_t budget);

  bool ready() const { return front_.id != 0 && !cleared_; }  // something complete to draw
  bool pending() const { return src_ && !uploaded_; }         // an upload is in progress
  const retarget::Image* source() const { return src_.get(); }
  int width() const { return front_.w; }
  int height() const { return front_.h; }
  // Binds to `unit`. `texel_scale` = canvas pixels per texel: above 1 the texture is sampled
  // nearest (the user sees real pixels), below 1 through its mip chain when it has one, and in
  // between plainly linear (no level-of-detail work for a software rasterizer).
  void bind(int unit, float texel_scale) const;

 private:
  struct Tex {
    GLuint id = 0;
    int w = 0, h = 0;
    GLint internal = 0;
    bool mipmaps = false;
  };
  void release(Tex& t);

  std::shared_ptr<const retarget::Image> src_;
  Tex front_, back_;
  int rows_done_ = 0;
  bool uploaded_ = false, cleared_ = false, mipmaps_ = false;
};

}  // namespace studio
