// The editor's preview pipe: a photo larger than a screen is edited on a proxy of at most
// kProxyMaxSide pixels (analysis, plan and synthesis for the views), and only the export runs the
// full resolution. The proxy and the photo share their strokes and target size, scaled: what the
// views show is the export's result at a smaller size.
#pragma once

#include <vector>

#include "retarget/io.hpp"
#include "retarget/strokes.hpp"

namespace studio {

// 1.1 MP for a 3:2 photo: on a 2-core machine a stroke's result in about 2.3 s (texture
// detection cached; 2.8-3.0 s for the whole pipeline at 1280x853, 3.6 s at 1600x1067).
inline constexpr int kProxyMaxSide = 1280;

// A size slider's sketch (Pipeline::sketch) of the proxy: on a 2-core machine 26 ms a frame of a
// drag at 480 px, 35 ms at 640 px, 112 ms at the proxy's 1280 (build/tests/bench/bench_sketch),
// and 70-85 ms at 480 px in the editor beside a software renderer. So 480 px to start with; a
// machine that sketches a drag in under 25 ms on average gets sharper ones next time, up to the
// proxy's size, and one that takes over 60 ms goes back, never below kSketchMaxSide.
inline constexpr int kSketchMaxSide = 480;
int next_sketch_side(int side, double mean_ms, int max_side = kProxyMaxSide);

// Proxy pixels per photo pixel: 1 for a photo whose longer side is at most max_side.
double proxy_scale(int width, int height, int max_side = kProxyMaxSide);

// A length of the photo (a target width or height) at the proxy's scale, at least 1.
int to_proxy(int length, double scale);

// The photo at `scale` (area-averaged), with its metadata; a copy of the photo when scale is 1.
retarget::Photo make_proxy(const retarget::Photo& photo, double scale);

// Strokes in proxy pixels: points and radii scaled, pixel centres kept at integers.
std::vector<retarget::Stroke> to_proxy(std::vector<retarget::Stroke> strokes, double scale);

}  // namespace studio
