// Whether a plan moved a region of an RGB u8 photo into its result as one piece, pixel for pixel:
// translated, not cut, carved, squeezed or re-synthesized; and a pipeline run that says how it
// treated such a region.
#pragma once

#include <cstdint>
#include <cstring>
#include <string>

#include "retarget/op_plan.hpp"
#include "retarget/pipeline.hpp"
#include "support/images.hpp"

namespace retarget::test {

// An empty string when the pixels of `mask` (u8, the photo's size) appear in `result` exactly,
// shifted by one offset; otherwise what went wrong.
inline std::string moved_whole(const Image& photo, const Image& mask, const OpPlan& plan,
                               const Image& result) {
  const Image moved = apply_plan(plan, mask, Resample::nearest);
  long n = 0, m = 0, sx = 0, sy = 0, mx = 0, my = 0;
  for (int y = 0; y < mask.height(); ++y)
    for (int x = 0; x < mask.width(); ++x)
      if (mask.row<std::uint8_t>(y)[x]) sx += x, sy += y, ++n;
  for (int y = 0; y < moved.height(); ++y)
    for (int x = 0; x < moved.width(); ++x)
      if (moved.row<std::uint8_t>(y)[x]) mx += x, my += y, ++m;
  if (n == 0 || m != n)
    return "the region was cut, carved or squeezed (" + std::to_string(n) + " -> " + std::to_string(m) +
           " px)";
  const long dx = (mx - sx) / n, dy = (my - sy) / n;
  int wrong = 0;
  for (int y = 0; y < mask.height(); ++y)
    for (int x = 0; x < mask.width(); ++x)
      if (mask.row<std::uint8_t>(y)[x]) {
        const long ox = x + dx, oy = y + dy;
        wrong += ox < 0 || oy < 0 || ox >= result.width() || oy >= result.height() ||
                 std::memcmp(photo.row<std::uint8_t>(y) + 3 * x,
                             result.row<std::uint8_t>(static_cast<int>(oy)) + 3 * ox, 3) != 0;
      }
  if (wrong)
    return std::to_string(wrong) + " pixels not translated by (" + std::to_string(dx) + ", " +
           std::to_string(dy) + ")";
  return {};
}

// How a pipeline run of `method` to tw x th treated a region (`mask`) of an RGB u8 photo.
struct RegionThroughPipeline {
  bool complete = false;         // the run gave objects, rigid pieces, a plan and a result
  double as_object = 0.0;        // share of the region among the detected objects
  double as_rigid = 0.0;         // share kept rigid by the plan
  std::string moved = "no run";  // moved_whole's verdict: empty when moved pixel for pixel
};

inline RegionThroughPipeline through_pipeline(const Image& pixels, const Image& mask, ResizeMethod method,
                                              int tw, int th) {
  Photo photo;
  photo.pixels = pixels;
  Pipeline p(photo);
  p.set_method(method);
  p.set_target(tw, th);
  p.run({});
  const PipelineResults& r = p.results();
  RegionThroughPipeline out;
  out.complete = r.objects && r.rigid && r.result && r.plan;
  if (!out.complete) return out;
  out.as_object = coverage(*r.objects, mask);
  out.as_rigid = coverage(*r.rigid, mask);
  out.moved = moved_whole(pixels, mask, *r.plan, *r.result);
  return out;
}

}  // namespace retarget::test
