// Canvas quad (vertex stage): the unit square becomes the canvas rectangle of the framebuffer, and
// each corner carries its world coordinate (photo pixels) so the fragment stage works in photo
// space. The world coordinate is affine in screen position, so interpolating it is exact.
// The #version line is prepended by the program that compiles this file.

layout(location = 0) in vec2 a_corner;  // (0,0) top-left .. (1,1) bottom-right of the canvas

uniform vec4 u_ndc_rect;   // canvas in normalized device coordinates: x0, y0 (top), x1, y1 (bottom)
uniform vec4 u_world_rect; // world coordinates of the canvas's top-left (xy) and bottom-right (zw)

out vec2 v_world;

void main() {
  v_world = mix(u_world_rect.xy, u_world_rect.zw, a_corner);
  gl_Position = vec4(mix(u_ndc_rect.xy, u_ndc_rect.zw, a_corner), 0.0, 1.0);
}
