// Draws the canvas: one quad covering the canvas rectangle, composited by shaders/canvas.frag.glsl
// from the textures of the current view. Knows nothing about documents or the engine; the App
// fills a CanvasFrame each frame. GL thread only.
#pragma once

#include <epoxy/gl.h>

#include <string>

#include "gl_texture.hpp"
#include "shader_program.hpp"
#include "view_transform.hpp"

namespace studio {

struct CanvasLayer {
  const GlTexture* texture = nullptr;  // null or not ready: not drawn
  Rect world;                          // where it lies, in world coordinates
};

struct CanvasFrame {
  enum class Mode { image = 0, tmask = 1, heat = 2, split = 3 };
  Mode mode = Mode::image;
  Rect canvas;  // in framebuffer pixels, origin top-left
  int framebuffer_width = 0, framebuffer_height = 0;
  ViewTransform transform;           // in framebuffer pixels (the App scales ImGui's logical units)
  CanvasLayer image, after;          // after: the split's right-hand side
  CanvasLayer tmask, heat, strokes;  // photo-sized overlays (world = the photo's rectangle)
  float opacity = 0.5f;
  float split_x = 0;  // world x of the divider
  float background[3] = {0.11f, 0.11f, 0.12f};
  bool brush = false;  // draw the cursor ring
  Vec2 brush_center;   // world
  float brush_radius = 0, brush_hardness = 1;
};

class CanvasRenderer {
 public:
  CanvasRenderer() = default;
  ~CanvasRenderer();
  CanvasRenderer(const CanvasRenderer&) = delete;
  CanvasRenderer& operator=(const CanvasRenderer&) = delete;

  std::string init();  // compiles the shaders; an error message or empty
  void draw(const CanvasFrame& frame);

 private:
  ShaderProgram programs_[4];  // one per CanvasFrame::Mode (see canvas.frag.glsl)
  GLuint vao_ = 0, vbo_ = 0;
};

}  // namespace studio
