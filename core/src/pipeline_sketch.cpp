// Pipeline::sketch: the plan made and replayed on a reduced copy, for a size slider being dragged.
#include <algorithm>
#include <cmath>
#include <opencv2/imgproc.hpp>

#include "cv_bridge.hpp"
#include "image_resizing.hpp"
#include "retarget/pipeline.hpp"

namespace retarget {
namespace {

// Labels (u16) reduced by taking the nearest: an object smaller than a reduced pixel may vanish,
// as it would from the sketch anyway.
Image nearest_labels(const Image& labels, int w, int h) {
  return labels.empty() ? Image() : detail::resized(labels, w, h, cv::INTER_NEAREST);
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
    in.photo = detail::resized(px, sw, sh, cv::INTER_AREA);
    in.guide = detail::resized(guide_source ? *guide_source : *photo_f32_, sw, sh, cv::INTER_AREA);
    if (results_.significance) {
      // Averaged, but protected (1) wherever any pixel it covers is.
      in.significance = detail::resized(*results_.significance, sw, sh, cv::INTER_AREA);
      const Image protect =
          detail::reduced_mask(detail::to_image(detail::as_mat(*results_.significance) >= 1.0f), sw, sh, 1);
      detail::as_mat(in.significance).setTo(1.0f, detail::as_mat(protect));
    } else {
      in.significance = Image(sw, sh, 1, SampleType::f32);
    }
    in.texture = results_.tmask ? detail::reduced_mask(*results_.tmask, sw, sh, 128) : Image();
    in.object_labels = nearest_labels(object_labels_, sw, sh);
    in.part_labels = nearest_labels(part_labels_, sw, sh);
    in.width = sw;
    in.height = sh;
    in.from_significance = results_.significance;
    in.from_smoothed = guide_source;
    in.from_tmask = results_.tmask;
  }
  job.check_cancel();

  // What the plan keeps whole depends on the target.
  const int stw = detail::reduced_length(target_width(), w, sw),
            sth = detail::reduced_length(target_height(), h, sh);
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
