// A T-mask correction is local: erasing or painting texture in one place leaves the T-mask
// everywhere else as it was (the objects taken out of it come from the detection, not from the
// corrections, so an edit cannot make the detectors take another region out).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <cstring>
#include <string>
#include <vector>

#include "retarget/pipeline.hpp"
#include "retarget/strokes.hpp"
#include "support/samples.hpp"

using retarget::Image;
using retarget::Pipeline;
using retarget::Stage;
using retarget::Stroke;
using retarget::StrokeTool;

namespace {

// Pixels outside a disc (grown by two pixels for the brush's edge) that differ between two masks.
int changed_outside(const Image& before, const Image& after, float cx, float cy, float r) {
  int n = 0;
  for (int y = 0; y < before.height(); ++y)
    for (int x = 0; x < before.width(); ++x)
      if (std::hypot(x - cx, y - cy) > r + 2.0f &&
          (before.row<std::uint8_t>(y)[x] != 0) != (after.row<std::uint8_t>(y)[x] != 0))
        ++n;
  return n;
}

}  // namespace

TEST(TmaskEdits, ACorrectionChangesTheTMaskOnlyWhereItIsPainted) {
  for (const std::string name : {"cameraman.png", "dandelions.jpg", "coffee.jpg"}) {
    Pipeline p(retarget::test::sample_at_width(name, 500));
    p.set_method(retarget::ResizeMethod::synthesis);
    p.set_target(160, p.photo().pixels.height());
    p.run_until(Stage::significance, {});
    const Image before = *p.results().tmask;
    const int w = before.width(), h = before.height();
    for (const StrokeTool tool : {StrokeTool::tmask_remove, StrokeTool::tmask_add})
      for (const auto& [fx, fy] : {std::pair{0.5f, 0.7f}, std::pair{0.8f, 0.5f}, std::pair{0.5f, 0.3f}}) {
        const float r = 0.12f * h;
        p.set_strokes({Stroke{tool, r, 1.0f, {{fx * w, fy * h}}}});
        p.run_until(Stage::significance, {});
        EXPECT_EQ(changed_outside(before, *p.results().tmask, fx * w, fy * h, r), 0)
            << name << (tool == StrokeTool::tmask_remove ? ": erasing" : ": painting") << " at (" << fx
            << ", " << fy << ")";
      }
  }
}

// The detected objects are kept across corrections, but not across a new given T-mask or new
// options: after either, the pipeline finds the objects a fresh one finds.
TEST(TmaskEdits, ObjectsFollowAGivenTMaskAndTheOptions) {
  const retarget::Photo photo = retarget::test::sample_at_width("cameraman.png", 300);
  const int w = photo.pixels.width(), h = photo.pixels.height();
  Image lawn(w, h, 1, retarget::SampleType::u8);  // the lower half as texture
  for (int y = h / 2; y < h; ++y)
    for (int x = 0; x < w; ++x) lawn.row<std::uint8_t>(y)[x] = 255;
  const auto objects_of = [&](Pipeline& p) {
    p.run_until(Stage::significance, {});
    return *p.results().objects;
  };
  const auto fresh = [&](const retarget::PipelineEdits& edits, const retarget::PipelineOptions& options) {
    Pipeline p(photo);
    p.set_options(options);
    p.set_method(retarget::ResizeMethod::synthesis);
    p.set_target(w / 2, h);
    p.set_edits(edits);
    return objects_of(p);
  };
  Pipeline p(photo);
  p.set_method(retarget::ResizeMethod::synthesis);
  p.set_target(w / 2, h);
  const Image detected = objects_of(p);
  retarget::PipelineEdits given;
  given.tmask = lawn;
  p.set_edits(given);
  const Image with_lawn = objects_of(p);
  EXPECT_TRUE(with_lawn.size_bytes() == detected.size_bytes() &&
              std::memcmp(with_lawn.data(), fresh(given, {}).data(), with_lawn.size_bytes()) == 0)
      << "a given T-mask must replace the objects of the detected one";
  EXPECT_NE(std::memcmp(with_lawn.data(), detected.data(), detected.size_bytes()), 0)
      << "the given T-mask should change what is an object (else this test shows nothing)";
  retarget::PipelineOptions options;
  options.objects.min_saliency = 0.6f;
  p.set_options(options);
  const Image stricter = objects_of(p);
  EXPECT_EQ(std::memcmp(stricter.data(), fresh(given, options).data(), stricter.size_bytes()), 0)
      << "new options must make the detectors run again";
}
