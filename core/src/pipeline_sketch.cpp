// Pipeline::sketch: the plan made and replayed on a reduced copy, for a size slider being dragged.
#include <algorithm>
#include <cmath>
#include <opencv2/imgproc.hpp>

#include "cv_bridge.hpp"
#include "retarget/pipeline.hpp"

namespace retarget {
namespace {

Image area_resized(const Image& src, int w, int h) {
  if (src.width() == w && src.height() == h) return src;
  cv::Mat out;
  cv::resize(detail::as_mat(src), out, cv::Size(w, h), 0, 0, cv::INTER_AREA);
  return detail::to_image(out);
}

// A 0/255 mask reduced so that a pixel is set where any pixel it covers was (as the coarse seams
// count a block: what must not be cut stays uncut at the smaller size); empty stays empty.
Image any_reduced(const Image& mask, int w, int h) {
  if (mask.empty()) return mask;
  cv::Mat out;
  cv::resize(detail::as_mat(mask), out, cv::Size(w, h), 0, 0, cv::INTER_AREA);
  return detail::to_image(out != 0);
}

// Half or more set: the T-region only weighs what scaling distorts.
Image majority_reduced(const Image& mask, int w, int h) {
  if (mask.empty()) return mask;
  cv::Mat out;
  cv::resize(detail::as_mat(mask), out, cv::Size(w, h), 0, 0, cv::INTER_AREA);
  return detail::to_image(out >= 128);
}

}  // namespace

Image Pipeline::sketch(int max_side, const JobControl& job) {
  if (max_side < 16) throw Error(ErrorKind::usage, "a sketch needs a size of at least 16 pixels");
  const Image& px = photo_.pixels;
  const int w = px.width(), h = px.height();
  check_target_size(target_width(), target_height(), w, h);
  run_until(Stage::smoothing, job);
  const Method m = plan_method();
  const double f = std::min(1.0, static_cast<double>(max_side) / std::max(w, h));
  const int sw = std::max(1, static_cast<int>(std::lround(w * f))),
            sh = std::max(1, static_cast<int>(std::lround(h * f)));

  // The reduced analysis does not depend on the target: made once per analysis.
  SketchInputs& in = sketch_inputs_;
  const auto guide_source = needs(Stage::smoothing) ? results_.smoothed : nullptr;
  if (in.width != sw || in.height != sh || in.from_significance != results_.significance ||
      in.from_smoothed != guide_source || in.from_tmask != results_.tmask) {
    in = {};
    in.photo = area_resized(px, sw, sh);
    in.photo_f32 = area_resized(photo_f32_, sw, sh);
    in.guide = guide_source ? area_resized(*guide_source, sw, sh) : in.photo_f32;
    in.significance = results_.significance ? area_resized(*results_.significance, sw, sh)
                                            : Image(sw, sh, 1, SampleType::f32);
    in.texture = results_.tmask ? majority_reduced(*results_.tmask, sw, sh) : Image();
    in.width = sw;
    in.height = sh;
    in.from_significance = results_.significance;
    in.from_smoothed = guide_source;
    in.from_tmask = results_.tmask;
  }
  job.check_cancel();

  // What the plan keeps whole depends on the target: found at the photo's size, then reduced.
  const int tw = target_width(), th = target_height();
  Image whole, droppable;
  const Image flat = results_.significance ? Image() : Image(w, h, 1, SampleType::f32);
  const Image rigid = any_reduced(
      plan_pieces(results_.significance ? *results_.significance : flat, m, tw, th, whole, droppable), sw,
      sh);
  whole = any_reduced(whole, sw, sh);
  droppable = majority_reduced(droppable, sw, sh);
  const auto reduced = [](int t, int s, int ss) {
    return std::clamp(static_cast<int>(std::lround(static_cast<double>(t) * ss / s)), 1, 4 * ss);
  };
  const OpPlan plan = plan_retarget(in.guide, in.significance, rigid, whole, droppable, in.texture,
                                    reduced(tw, w, sw), reduced(th, h, sh), m, options_.multiop, job);
  return apply_plan(plan, in.photo, Resample::linear);
}

}  // namespace retarget
