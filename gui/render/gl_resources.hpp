// The GL objects of the editor: the canvas program and one texture per layer. Created after the
// context and destroyed before it (App owns it through a unique_ptr reset in shutdown()).
#pragma once

#include "canvas_renderer.hpp"
#include "gl_texture.hpp"

namespace studio {

struct GlResources {
  CanvasRenderer canvas;
  GlTexture photo;    // the photo (mipmapped: usually seen zoomed out)
  GlTexture tmask;    // T-mask, photo size
  GlTexture heat;     // significance, photo size
  GlTexture initial;  // multi-operator result, target size
  GlTexture preview;  // the synthesis's current level (replaced every iteration)
  GlTexture result;   // final result, target size
  GlTexture sketch;   // a size slider's multi-operator sketch, reduced (drawn at the target's size)
  GlTexture strokes;  // painted strokes, RGBA coverage (see stroke_overlay.hpp)
};

}  // namespace studio
