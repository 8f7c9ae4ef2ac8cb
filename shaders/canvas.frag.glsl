// Canvas compositing (fragment stage): the photo or a result image, the T-mask tint with its
// outline, the significance heat map, the painted strokes, the before/after split and the brush
// cursor ring, all from one full-canvas quad. Positions are world coordinates (photo pixels);
// target-sized images have their own world rectangles, centred on the photo.
// Prepended by the program: the #version line, "#define MODE <n>" and colormap.glsl.
//
// One program per MODE rather than a runtime switch: a software rasterizer (llvmpipe, the CI
// machines) runs both sides of every branch under a mask, so each mode pays only for its own
// code this way.

in vec2 v_world;
out vec4 o_colour;

// MODE 0: u_image alone (original, initial, live, result)
// MODE 1: photo + T-mask tint
// MODE 2: photo (grey) + significance heat map
// MODE 3: u_image left of the divider, u_after right of it
uniform sampler2D u_image;    // unit 0
uniform sampler2D u_after;    // unit 1 (split)
uniform sampler2D u_tmask;    // unit 2 (1 channel, 0/1)
uniform sampler2D u_heat;     // unit 3 (1 channel, 0..1)
uniform sampler2D u_strokes;  // unit 4 (r: T add, g: T remove, b: protect, a: discard coverage)
uniform vec4 u_image_rect;    // world x, y, w, h of each image
uniform vec4 u_after_rect;
uniform vec4 u_photo_rect;    // of the mask, heat and stroke layers
uniform bool u_has_image, u_has_after, u_has_tmask, u_has_heat, u_has_strokes;
uniform float u_opacity;      // tint / heat strength
uniform float u_zoom;         // canvas pixels per world pixel
uniform float u_split_x;      // world x of the divider
uniform vec3 u_background;
uniform vec2 u_brush_center;  // world
uniform float u_brush_radius; // world; <= 0 hides the cursor
uniform float u_brush_hardness;

const vec3 kTintT = vec3(1.0, 0.55, 0.1);       // texture (T-region): warm orange
const vec3 kTintRemove = vec3(0.2, 0.55, 1.0);  // erased texture
const vec3 kTintProtect = vec3(0.15, 0.9, 0.3);
const vec3 kTintDiscard = vec3(1.0, 0.15, 0.2);

bool inside(vec4 rect, vec2 p) { return all(greaterThanEqual(p, rect.xy)) && all(lessThan(p, rect.xy + rect.zw)); }
vec2 uv_of(vec4 rect, vec2 p) { return (p - rect.xy) / rect.zw; }

// Transparent photo pixels over a checkerboard of 8 canvas pixels, as image editors show them.
vec3 over_checker(vec4 c) {
  vec2 cell = floor(v_world * u_zoom / 8.0);
  float k = mod(cell.x + cell.y, 2.0) < 1.0 ? 0.42 : 0.58;
  return mix(vec3(k), c.rgb, c.a);
}

// The photo/result colour at this fragment, or the background outside the image. Branches are
// on uniforms or on whole regions, so a software rasterizer (llvmpipe in CI) skips the work of
// the paths not taken.
vec3 sample_image(sampler2D tex, vec4 rect, bool has) {
  if (!has || !inside(rect, v_world)) return u_background;
  vec4 t = texture(tex, uv_of(rect, v_world));
  return t.a < 1.0 ? over_checker(t) : t.rgb;
}

void main() {
#if MODE == 3
  vec3 c = v_world.x < u_split_x ? sample_image(u_image, u_image_rect, u_has_image)
                                 : sample_image(u_after, u_after_rect, u_has_after);
  // The divider: a 2-pixel light line with dark edges, visible on any photo.
  float d = abs(v_world.x - u_split_x) * u_zoom;
  c = mix(c, vec3(0.05), 1.0 - smoothstep(1.5, 2.5, d));
  c = mix(c, vec3(0.95), 1.0 - smoothstep(0.5, 1.5, d));
#else
  vec3 c = sample_image(u_image, u_image_rect, u_has_image);
  vec2 puv = uv_of(u_photo_rect, v_world);
  float on_photo = inside(u_photo_rect, v_world) ? 1.0 : 0.0;
#if MODE == 1
  if (u_has_tmask) {
    float t = texture(u_tmask, puv).r;
    c = mix(c, kTintT, step(0.5, t) * u_opacity * 0.8 * on_photo);
    // Outline the T-region's boundary: where the mask changes within this pixel's footprint.
    float edge = clamp(fwidth(t) * 2.0, 0.0, 1.0);
    c = mix(c, vec3(1.0, 0.85, 0.3), edge * 0.9 * on_photo);
  }
#elif MODE == 2
  if (u_has_heat) {
    float s = texture(u_heat, puv).r;
    float grey = dot(c, vec3(0.299, 0.587, 0.114));
    c = mix(c, mix(vec3(grey), viridis(s), u_opacity * 0.5 + 0.5), on_photo);
  }
#endif
  if (u_has_strokes) {
    vec4 k = texture(u_strokes, puv) * (0.45 * on_photo);
    c = mix(c, kTintT, k.r);
    c = mix(c, kTintRemove, k.g);
    c = mix(c, kTintProtect, k.b);
    c = mix(c, kTintDiscard, k.a);
  }
#endif

  if (u_brush_radius > 0.0) {
    // Cursor ring in canvas pixels: dark outside, light inside, so it reads on any background; a
    // faint inner ring marks the hard core (hardness x radius).
    float d = distance(v_world, u_brush_center) * u_zoom;
    float r = u_brush_radius * u_zoom;
    c = mix(c, vec3(0.0), 1.0 - smoothstep(0.5, 1.5, abs(d - r - 1.0)));
    c = mix(c, vec3(1.0), 1.0 - smoothstep(0.5, 1.5, abs(d - r)));
    float core = step(3.0, r * u_brush_hardness) * step(u_brush_hardness, 0.99);
    c = mix(c, vec3(1.0), core * 0.5 * (1.0 - smoothstep(0.3, 1.0, abs(d - r * u_brush_hardness))));
  }
  o_colour = vec4(c, 1.0);
}
