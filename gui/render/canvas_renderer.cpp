// CanvasRenderer: quad, uniforms and texture units (see canvas_renderer.hpp).
#include "canvas_renderer.hpp"

#include <algorithm>
#include <cmath>

#include "retarget_shaders.hpp"  // generated from shaders/*.glsl

namespace studio {

CanvasRenderer::~CanvasRenderer() {
  if (vbo_) glDeleteBuffers(1, &vbo_);
  if (vao_) glDeleteVertexArrays(1, &vao_);
}

std::string CanvasRenderer::init() {
  const char* version = "#version 330 core\n";
  const char* modes[] = {"#define MODE 0\n", "#define MODE 1\n", "#define MODE 2\n", "#define MODE 3\n"};
  for (int m = 0; m < 4; ++m) {
    std::string err = programs_[m].build({version, shaders::canvas_vert},
                                         {version, modes[m], shaders::colormap, shaders::canvas_frag});
    if (!err.empty()) return err;
    glUseProgram(programs_[m].id());
    glUniform1i(programs_[m].uniform("u_image"), 0);
    glUniform1i(programs_[m].uniform("u_after"), 1);
    glUniform1i(programs_[m].uniform("u_tmask"), 2);
    glUniform1i(programs_[m].uniform("u_heat"), 3);
    glUniform1i(programs_[m].uniform("u_strokes"), 4);
  }
  glUseProgram(0);
  // A triangle strip over the unit square; the vertex shader maps it onto the canvas.
  const float corners[] = {0, 0, 1, 0, 0, 1, 1, 1};
  glGenVertexArrays(1, &vao_);
  glGenBuffers(1, &vbo_);
  glBindVertexArray(vao_);
  glBindBuffer(GL_ARRAY_BUFFER, vbo_);
  glBufferData(GL_ARRAY_BUFFER, sizeof corners, corners, GL_STATIC_DRAW);
  glEnableVertexAttribArray(0);
  glVertexAttribPointer(0, 2, GL_FLOAT, GL_FALSE, 2 * sizeof(float), nullptr);
  glBindVertexArray(0);
  return {};
}

void CanvasRenderer::draw(const CanvasFrame& f) {
  const ShaderProgram& program = programs_[static_cast<int>(f.mode)];
  if (f.canvas.w <= 0 || f.canvas.h <= 0 || !program.id()) return;
  const float zoom = f.transform.zoom();
  auto usable = [](const CanvasLayer& l) { return l.texture && l.texture->ready() && l.world.w > 0; };
  // Nearest sampling once a texel is larger than a canvas pixel, so the user sees real pixels.
  auto bind = [&](const CanvasLayer& l, int unit) {
    if (!usable(l)) return false;
    l.texture->bind(unit, zoom * l.world.w / l.texture->width());
    return true;
  };
  glUseProgram(program.id());
  const GLuint p = program.id();
  glUniform1i(glGetUniformLocation(p, "u_has_image"), bind(f.image, 0));
  glUniform1i(glGetUniformLocation(p, "u_has_after"), bind(f.after, 1));
  glUniform1i(glGetUniformLocation(p, "u_has_tmask"), bind(f.tmask, 2));
  glUniform1i(glGetUniformLocation(p, "u_has_heat"), bind(f.heat, 3));
  glUniform1i(glGetUniformLocation(p, "u_has_strokes"), bind(f.strokes, 4));
  glActiveTexture(GL_TEXTURE0);

  auto rect = [&](const char* name, const Rect& r) {
    glUniform4f(glGetUniformLocation(p, name), r.x, r.y, r.w, r.h);
  };
  rect("u_image_rect", f.image.world);
  rect("u_after_rect", f.after.world);
  rect("u_photo_rect", f.tmask.world.w > 0 ? f.tmask.world : f.strokes.world);
  glUniform1f(glGetUniformLocation(p, "u_opacity"), f.opacity);
  glUniform1f(glGetUniformLocation(p, "u_zoom"), zoom);
  glUniform1f(glGetUniformLocation(p, "u_split_x"), f.split_x);
  glUniform3fv(glGetUniformLocation(p, "u_background"), 1, f.background);
  glUniform2f(glGetUniformLocation(p, "u_brush_center"), f.brush_center.x, f.brush_center.y);
  glUniform1f(glGetUniformLocation(p, "u_brush_radius"), f.brush ? f.brush_radius : -1.0f);
  glUniform1f(glGetUniformLocation(p, "u_brush_hardness"), f.brush_hardness);

  // The quad covers only what has content: the images (and the brush ring) within the canvas. The
  // rest is the clear colour, which costs a software rasterizer nothing per pixel.
  Rect content = f.image.world;
  if (f.mode == CanvasFrame::Mode::split) content = united(content, f.after.world);
  if (f.brush) {
    const float r = f.brush_radius + 3.0f / zoom;
    content = united(content, {f.brush_center.x - r, f.brush_center.y - r, 2 * r, 2 * r});
  }
  const Vec2 c0 = f.transform.to_canvas({content.x, content.y});
  const Vec2 c1 = f.transform.to_canvas({content.x + content.w, content.y + content.h});
  const float qx0 = std::clamp(std::floor(c0.x), 0.0f, f.canvas.w),
              qy0 = std::clamp(std::floor(c0.y), 0.0f, f.canvas.h);
  const float qx1 = std::clamp(std::ceil(c1.x), 0.0f, f.canvas.w),
              qy1 = std::clamp(std::ceil(c1.y), 0.0f, f.canvas.h);
  if (qx1 <= qx0 || qy1 <= qy0) {
    glUseProgram(0);
    return;
  }
  // Quad corners: framebuffer pixels (top-left origin) -> NDC, and -> world through the view.
  const float fw = static_cast<float>(f.framebuffer_width), fh = static_cast<float>(f.framebuffer_height);
  const float x0 = f.canvas.x + qx0, y0 = f.canvas.y + qy0, x1 = f.canvas.x + qx1, y1 = f.canvas.y + qy1;
  glUniform4f(glGetUniformLocation(p, "u_ndc_rect"), 2 * x0 / fw - 1, 1 - 2 * y0 / fh, 2 * x1 / fw - 1,
              1 - 2 * y1 / fh);
  const Vec2 w0 = f.transform.to_world({qx0, qy0}), w1 = f.transform.to_world({qx1, qy1});
  glUniform4f(glGetUniformLocation(p, "u_world_rect"), w0.x, w0.y, w1.x, w1.y);

  glViewport(0, 0, f.framebuffer_width, f.framebuffer_height);
  glDisable(GL_BLEND);
  glDisable(GL_SCISSOR_TEST);
  glBindVertexArray(vao_);
  glDrawArrays(GL_TRIANGLE_STRIP, 0, 4);
  glBindVertexArray(0);
  glUseProgram(0);
}

}  // namespace studio
