// The engine's one door for the editor and the CLI: a Pipeline holds the stage results of one photo
// and recomputes only what an edit invalidated; a PipelineWorker runs it on a worker thread and
// hands progress, previews and results to the UI thread as events.
//
//   retarget::Pipeline p(retarget::load_photo("field.jpg"));
//   p.set_target(1200, 800);
//   p.run(job);                      // texture, significance, smoothing, plan, replay, synthesis, merge
//   p.set_target(1000, 800);
//   p.run(job);                      // plan and after only: the analysis is cached
//
// Which stage depends on what, and so what an edit recomputes: retarget/pipeline_stages.hpp. The
// worker thread that runs a Pipeline for the editor: retarget/pipeline_worker.hpp.
#pragma once

#include <array>
#include <cstdint>
#include <functional>
#include <future>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "retarget/distinctness.hpp"
#include "retarget/image.hpp"
#include "retarget/io.hpp"
#include "retarget/merge.hpp"
#include "retarget/multiop.hpp"
#include "retarget/objects.hpp"
#include "retarget/op_plan.hpp"
#include "retarget/pipeline_stages.hpp"
#include "retarget/progress.hpp"
#include "retarget/saliency.hpp"
#include "retarget/similarity.hpp"
#include "retarget/smoothing.hpp"
#include "retarget/strokes.hpp"
#include "retarget/synthesis.hpp"
#include "retarget/texture.hpp"
#include "retarget/thin_structures.hpp"

namespace retarget {

enum class BackendChoice { automatic, cpu, cuda };

const char* to_string(ResizeMethod m);
const char* to_string(BackendChoice b);
// Parse "scale" | "crop" | "seam" | "multiop" | "synthesis" and "auto" | "cpu" | "cuda";
// throw Error(usage) otherwise.
ResizeMethod parse_resize_method(const std::string& name);
BackendChoice parse_backend(const std::string& name);

// Options of every stage; the defaults are the paper's (see each stage's header).
struct PipelineOptions {
  TextureOptions texture;
  SaliencyOptions saliency;
  ObjectOptions objects;  // objects of the global saliency
  // Objects the saliency misses (inside textures, near the sides): distinct patches.
  DistinctnessOptions distinctness;
  DistinctObjectOptions distinct_objects;
  // Poles, stems, tripod legs: too thin for either object detector.
  ThinStructureOptions thin_structures;
  bool keep_objects = true;  // false: no object detection (only protected pixels are kept whole)
  // The smoothed photo only guides the plan, whose search runs on a 256-px copy anyway: above
  // 1024 px a reduced copy is smoothed (1.2 s -> 0.3 s at 2048 px on 2 cores).
  SmoothingOptions smoothing{.max_side = 1024, .reduced_output = true};
  // Keep the last image of every synthesis level (PipelineResults::levels: the editor's level
  // views, `retarget --dump-dir`). Off, the synthesis makes no copy of its output per iteration
  // for them (144 MB at 24 MP) unless run() is given a preview sink.
  bool keep_levels = true;
  MultiOpOptions multiop;
  SynthesisOptions synthesis;
  MergeOptions merge;
  // The synthesized result replaces the operator plan's only if its coherence with the photo
  // (similarity.hpp: how well every output patch matches a photo patch) is at most this multiple
  // of the plan's, or if it lowers the plan's worst patches (Coherence::worst) by more than that
  // factor. Where the plan cropped or carved a pure texture, its result is already whole
  // and the synthesis can only fragment and soften it. 0 = always take the synthesis.
  double synthesis_coherence_tolerance = 1.1;
};

// The user's corrections. Masks are photo-sized 1-channel u8 (non-zero = apply) or empty; strokes
// are applied after the masks, in order. `significance` replaces the computed significance map
// (photo-sized, 1-channel f32 in [0,1]) when not empty.
struct PipelineEdits {
  Image tmask;  // replaces the detected T-mask when not empty (0/255)
  Image tmask_add, tmask_remove, protect, discard;
  Image significance;
  std::vector<Stroke> strokes;
};

// Chooses the synthesis backend; the CLI and the editor install one that knows about CUDA.
// `note` receives a line for the user when the choice falls back ("no CUDA device: using the CPU").
// Throws Error(usage) when the choice cannot be honoured (cuda asked for, none available).
using BackendFactory = std::function<std::unique_ptr<SynthesisBackend>(BackendChoice, std::string& note)>;
BackendFactory cpu_only_backends();

// Shared, immutable stage results (cheap to copy, safe to hand to another thread).
struct PipelineResults {
  using ImagePtr = std::shared_ptr<const Image>;
  // analysis resolution (long side <= options.texture.analysis_max_side)
  ImagePtr reliability, tmask_raw, superpixel_labels, texture_saliency, global_saliency;
  // photo resolution
  ImagePtr tmask, significance;
  // The structure image: the photo's size up to options.smoothing.max_side, a reduced copy above
  ImagePtr smoothed;
  // Salient objects found (0/255): never T; the plan keeps them whole when they fit the target.
  ImagePtr objects;
  // Never synthesized (0/255): the protected pixels (significance exactly 1) and the objects.
  ImagePtr keep;
  // What the plan moved as rigid pieces (0/255): the protected pixels and the objects that fit.
  ImagePtr rigid;
  // target resolution
  std::shared_ptr<const OpPlan> plan;
  ImagePtr initial, tmask_out, keep_out, backward_map, before_merge, result;
  std::vector<ImagePtr> levels;  // the last iteration of each synthesis level, coarsest first
  std::shared_ptr<const SynthesisResult> synthesis;  // levels' reports (output moved out)
  std::vector<LevelReport> merge_levels;             // the band synthesis' levels (empty: no band)
  std::string global_method;                         // "manifold_ranking" or "hierarchical"
  std::string backend;                               // the synthesis backend that ran, e.g. "cpu"
  std::string note;                                  // a line for the user, e.g. a backend fallback
  BackendReport backend_report;                      // what the backend said about the synthesis
  // The merged synthesis and the plan's result, each by its coherence with the photo (zeros = not
  // compared); synthesis_discarded: the result is the plan's (synthesis_coherence_tolerance).
  Coherence plan_coherence, synthesis_coherence;
  bool synthesis_discarded = false;
  TextureTimings texture_ms;
};

struct StageStats {
  int runs = 0;        // how many times the stage was computed in this pipeline's life
  double last_ms = 0;  // wall time of the last run
  bool valid = false;  // its result is current
};

class Pipeline {
 public:
  // Throws Error(usage) for an empty photo.
  explicit Pipeline(Photo photo, BackendFactory backends = cpu_only_backends());

  const Photo& photo() const { return photo_; }
  // 0 = unchanged. Ranges are checked by run() (1..4x the source per axis).
  void set_target(int width, int height);
  void set_method(ResizeMethod method);
  void set_backend(BackendChoice backend);
  void set_seed(std::uint64_t seed);                 // SynthesisOptions::seed; invalidates the synthesis
  void set_options(const PipelineOptions& options);  // invalidates everything
  void set_edits(PipelineEdits edits);               // invalidates tmask or significance and after
  void set_strokes(std::vector<Stroke> strokes);     // the same for strokes only

  int target_width() const;
  int target_height() const;
  ResizeMethod method() const { return method_; }

  // Computes every invalid stage the method needs, in order. Blocking: call it from a worker.
  // Reports Progress and synthesis Previews; throws Error (usage/bad_input for impossible sizes
  // or mismatched masks, cancelled when job.stop is triggered — the stages finished so far stay
  // cached, the interrupted one is recomputed next time).
  void run(const JobControl& job, const PreviewSink& preview = {});
  // The same, stopping after stage `last` (e.g. Stage::significance for an analysis only).
  void run_until(Stage last, const JobControl& job, const PreviewSink& preview = {});

  // A quick look at the current target while a size slider is dragged: the plan of the method
  // (multi-operator for the synthesis) made and replayed on a copy of the photo whose longer side
  // is at most max_side, from the analysis (computed first where invalid, and cached as a run
  // caches it). The plan and the later stages' results stay as they were. Returns an image of the
  // photo's sample type and channels: the target at the copy's scale. Throws as run() does.
  Image sketch(int max_side, const JobControl& job);
  const PipelineResults& results() const { return results_; }
  const StageStats& stats(Stage s) const { return stats_[static_cast<int>(s)]; }

 private:
  // Marks every stage that reads `input` invalid, and the stages that read theirs.
  void invalidate(StageInput input);
  bool needs(Stage s) const;  // whether the method needs the stage's result
  void run_stage(Stage s, const JobControl& job, const PreviewSink& preview);
  // The work of a stage that reads no other stage's result (the table's `beside` stages), safe to
  // run on another thread; the returned function publishes its result on the caller's.
  std::function<void()> independent_work(Stage s, const JobControl& job);

  Photo photo_;
  std::shared_ptr<const Image> photo_f32_;  // RGB or grey f32 copy used by the stages
  BackendFactory backends_;
  PipelineOptions options_;
  PipelineEdits edits_;
  int target_width_ = 0, target_height_ = 0;
  ResizeMethod method_ = ResizeMethod::synthesis;
  BackendChoice backend_ = BackendChoice::automatic;
  // Made on first use and kept while the choice stands: a CUDA context is worth reusing.
  std::unique_ptr<SynthesisBackend> backend_instance_;
  std::string backend_note_;
  // A backend being made on another thread while the analysis runs: creating a CUDA context
  // takes 0.1-0.3 s, which would otherwise add to every first synthesis.
  struct MadeBackend {
    std::unique_ptr<SynthesisBackend> backend;
    std::string note;
  };
  std::future<MadeBackend> backend_pending_;
  Method plan_method() const;  // the plan's method for the resize method: multiop for the synthesis
  // The pieces the plan moves rigid (returned), keeps whole or may drop, for method m and a target,
  // from the significance and the object labels (this run's, or a sketch's reduced copies).
  Image plan_pieces(const Image& significance, const Image& object_labels, const Image& part_labels, Method m,
                    int tw, int th, Image& whole, Image& droppable) const;
  // The analysis at the sketch's size, kept while the results it was made from stand.
  struct SketchInputs {
    int width = 0, height = 0;
    std::shared_ptr<const Image> from_significance, from_smoothed, from_tmask;
    Image photo, guide, significance, texture, object_labels, part_labels;
  };
  SketchInputs sketch_inputs_;
  void start_backend();                  // begins making it, if nothing is made or being made
  void drop_pending_backend() noexcept;  // waits for a pending one and discards it
  SynthesisBackend& backend_instance();
  std::array<StageStats, kStageCount> stats_{};
  PipelineResults results_;
  TextureMaps texture_;  // kept whole for dumps
  Image tmask_edited_;   // the tmask stage's result: detection and the user's T corrections
  // The objects the detectors find, from the photo and the detected (or given) T-mask, not from
  // the user's corrections of it: a correction in one place cannot make the detectors take
  // another region out of the T-mask. Kept until the detection, a given T-mask or the options
  // change. `parts` are objects a later detector found on an earlier one (a ball on a saucer),
  // kept when the object they lie on is too large to keep.
  struct DetectedObjects {
    // At the analysis resolution (a 24 MP photo's labels would take 48 MB each); the run's
    // object_labels_ and part_labels_ are them at the photo's size.
    Image labels;                 // u16: 0 = none, k = the k-th object
    std::vector<float> strength;  // per object: orders them for the plan
    Image part_labels;            // u16
    std::vector<int> part_object;
    std::vector<float> part_strength;
  };
  std::optional<DetectedObjects> detected_objects_;
  // This run's objects: the detected ones less those the user's corrections overrule.
  Image object_labels_, part_labels_;
  // The patch distinctness at the analysis resolution. It depends on the photo and the options
  // alone, so edits of the masks reuse it; set_options clears it.
  Image distinctness_;
};

}  // namespace retarget
