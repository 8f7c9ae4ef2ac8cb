// Merge of T- and NT-regions (paper 3.6): the boundary band by morphology, then the synthesis
// machinery on the band alone with the whole original as exemplar.
#include "retarget/merge.hpp"

#include <opencv2/imgproc.hpp>
#include <string>

#include "components.hpp"
#include "cv_bridge.hpp"
#include "retarget/error.hpp"

namespace retarget {

SynthesisOptions band_synthesis_options() {
  SynthesisOptions o;
  o.levels = 1;
  o.omega = {0.1f};
  o.max_iterations = {4};
  o.window_fraction = {0.2f};  // the finest level's schedule: full first search, then 20 %
  o.whole_image_threshold = 2.0f;
  // exhaustive_max_side keeps its default: a 2048-px photo's band would otherwise search the whole
  // 2048-px original for every band site (see merge.hpp). The band is thin, so wide refinement
  // windows cost little and win back much of what the exhaustive search finds.
  o.refine_radius = 64;
  o.refine_iterations = 4;
  o.refine_later_radius = 8;
  return o;
}

Image boundary_band(const Image& mask, int radius) {
  if (mask.empty() || mask.channels() != 1)
    throw Error(ErrorKind::usage, "merge mask must be a non-empty 1-channel image");
  if (radius < 0 || radius > 64)
    throw Error(ErrorKind::usage, "merge band radius " + std::to_string(radius) + " is out of range 0..64");
  const Image f = convert(mask, SampleType::f32);
  Image t(mask.width(), mask.height(), 1, SampleType::u8);
  for (int y = 0; y < mask.height(); ++y)
    for (int x = 0; x < mask.width(); ++x) t.row<std::uint8_t>(y)[x] = f.row<float>(y)[x] >= 0.5f ? 255 : 0;
  Image band(mask.width(), mask.height(), 1, SampleType::u8);
  if (radius == 0) return band;
  // OpenCV's default border values make the outside of the image neutral for both operations.
  const cv::Mat disc = detail::disc(radius);
  cv::Mat grown, shrunk;
  cv::dilate(detail::as_mat(t), grown, disc);
  cv::erode(detail::as_mat(t), shrunk, disc);
  cv::Mat b = detail::as_mat(band);
  cv::subtract(grown, shrunk, b);
  return band;
}

MergeResult merge(MergeInput input, const MergeOptions& options, SynthesisBackend& backend,
                  const JobControl& job, const PreviewSink& preview) {
  if (input.result.empty()) throw Error(ErrorKind::usage, "merge result image is empty");
  if (input.result_mask.width() != input.result.width() ||
      input.result_mask.height() != input.result.height())
    throw Error(ErrorKind::usage, "merge mask is " + std::to_string(input.result_mask.width()) + "x" +
                                      std::to_string(input.result_mask.height()) +
                                      "; expected the result's size " + std::to_string(input.result.width()) +
                                      "x" + std::to_string(input.result.height()));
  MergeResult out;
  out.band = boundary_band(input.result_mask, options.band_radius);
  if (!input.keep.empty()) {
    if (input.keep.width() != out.band.width() || input.keep.height() != out.band.height() ||
        input.keep.channels() != 1 || input.keep.type() != SampleType::u8)
      throw Error(ErrorKind::usage, "merge keep mask must be 1-channel u8 of the result's size");
    for (int y = 0; y < out.band.height(); ++y)
      for (int x = 0; x < out.band.width(); ++x)
        if (input.keep.row<std::uint8_t>(y)[x]) out.band.row<std::uint8_t>(y)[x] = 0;
  }
  SynthesisOptions so = options.synthesis;
  so.whole_image_threshold = 2.0f;  // the band is the point; never widen it to the whole image
  SynthesisInput in;
  in.exemplar = std::move(input.original);  // whole original, empty mask = all of it
  in.initial = std::move(input.result);
  in.initial_mask = out.band;
  in.backward_map = std::move(input.backward_map);
  in.initial_keep = std::move(input.keep);
  in.exemplar_keep = std::move(input.original_keep);
  // Same stop token; progress is reported as the "merge" stage.
  JobControl band_job{job.stop, {}};
  if (job.on_progress)
    band_job.on_progress = [&job](const Progress& p) {
      Progress q = p;
      q.stage = "merge";
      job.report(q);
    };
  out.synthesis = synthesize(in, so, backend, band_job, preview);
  out.output = std::move(out.synthesis.output);
  out.synthesis.output = Image();
  return out;
}

}  // namespace retarget
