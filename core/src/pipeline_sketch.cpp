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

// A 0/255 mask area-reduced, then set where the covered share reaches `at_least` of 255: 1 for
// what must not be cut (set where any covered pixel was, as the coarse seams count a block), 128
// for the T-region, which only weighs what scaling distorts. Empty stays empty.
Image reduced_mask(const Image& mask, int w, int h, int at_least) {
  if (mask.empty()) return mask;
  cv::Mat out;
  cv::resize(detail::as_mat(mask), out, cv::Size(w, h), 0, 0, cv::INTER_AREA);
  return detail::to_image(out >= at_least);
}

// Labels (u16) reduced by taking the nearest: an object smaller than a reduced pixel may vanish,
// as it would from the sketch anyway.
Image nearest_resized(const Image& labels, int w, int h) {
  if (labels.empty() || (labels.width() == w && labels.height() == h)) return labels;
  cv::Mat out;
  cv::resize(detail::as_mat(labels), out, cv::Size(w, h), 0, 0, cv::INTER_NEAREST);
  return detail::to_image(out);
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
    in.guide = guide_source ? area_resized(*guide_source, sw, sh) : area_resized(*photo_f32_, sw, sh);
    if (results_.significance) {
      // Averaged, but protected (1) wherever any pixel it covers is.
      in.significance = area_resized(*results_.significance, sw, sh);
      const Image protect =
          reduced_mask(detail::to_image(detail::as_mat(*results_.significance) >= 1.0f), sw, sh, 1);
      detail::as_mat(in.significance).setTo(1.0f, detail::as_mat(protect));
    } else {
      in.significance = Image(sw, sh, 1, SampleType::f32);
    }
    in.texture = results_.tmask ? reduced_mask(*results_.tmask, sw, sh, 128) : Image();
    in.object_labels = nearest_resized(object_labels_, sw, sh);
    in.part_labels = nearest_resized(part_labels_, sw, sh);
    in.width = sw;
    in.height = sh;
    in.from_significance = results_.significance;
    in.from_smoothed = guide_source;
    in.from_tmask = results_.tmask;
  }
  job.check_cancel();

  // What the plan keeps whole depends on the target.
  const auto reduced = [](int t, int s, int ss) {
    return std::clamp(static_cast<int>(std::lround(static_cast<double>(t) * ss / s)), 1, 4 * ss);
  };
  const int stw = reduced(target_width(), w, sw), sth = reduced(target_height(), h, sh);
  Image whole, droppable;
  const Image rigid =
      plan_pieces(in.significance, in.object_labels, in.part_labels, m, stw, sth, whole, droppable);
  // Its seams follow those of the plan's search copy (corridors, SeamOptions::exact_max_side).
  MultiOpOptions options = options_.multiop;
  options.seams.exact_max_side = options.search_max_side;
  const OpPlan plan = plan_retarget(in.guide, in.significance, rigid, whole, droppable, in.texture, stw, sth,
                                    m, options, job);
  return apply_plan(plan, in.photo, Resample::linear);
}

}  // namespace retarget
