// The pipeline's stages and their dependency table: which stages' results each stage reads, which
// inputs it reads, which resize methods need it and whether it runs beside the others. The
// Pipeline's caching follows this table alone: changing an input invalidates every stage that
// reads it and, transitively, every stage that reads theirs.
//
//   texture      <- photo, options
//   tmask        <- texture; T edits (T-mask, T-add/remove masks, T strokes)
//   significance <- tmask; photo, options, significance edits, whether the method analyses
//   smoothing    <- photo, options                          (beside the analysis, own thread)
//   plan         <- significance, smoothing; options, method, target size
//   replay       <- plan, significance; photo
//   synthesis    <- replay, significance; photo, options, backend, seed
//   merge        <- synthesis, replay, significance; photo, options, backend
#pragma once

#include <array>
#include <initializer_list>

namespace retarget {

enum class ResizeMethod { scale, crop, seam, multiop, synthesis };

enum class Stage { texture, tmask, significance, smoothing, plan, replay, synthesis, merge };
constexpr int kStageCount = 8;
const char* to_string(Stage s);

// What a caller of the Pipeline changes.
enum class StageInput {
  photo,               // the pixels (fixed for a Pipeline's life)
  options,             // PipelineOptions: each stage reads its own part
  t_edits,             // the T-mask, its add/remove masks and the T-mask strokes
  significance_edits,  // protect/discard masks and strokes, the significance map
  analysis,            // whether the method analyses the photo (all but scale, which keeps only
                       // the protected pixels in its significance)
  method,              // the resize method
  target_size,
  backend,  // the synthesis backend choice
  seed,     // the synthesis seed
};

// A set of stages, inputs or methods as bits of their enum values.
template <class E>
constexpr unsigned bit_set_of(std::initializer_list<E> items) {
  unsigned bits = 0;
  for (E e : items) bits |= 1u << static_cast<unsigned>(e);
  return bits;
}
template <class E>
constexpr bool in_bit_set(unsigned set, E e) {
  return (set >> static_cast<unsigned>(e)) & 1u;
}

struct StageRule {
  Stage stage;
  unsigned reads_stages;  // bit_set_of<Stage>: whose results it reads
  unsigned reads_inputs;  // bit_set_of<StageInput>
  unsigned methods;       // bit_set_of<ResizeMethod>: the methods that need it
  // Runs on its own thread from the start of a run, beside the stages before it (it reads no
  // stage's result); its progress is not reported and its time is its own.
  bool beside = false;
};

namespace stage_table {
inline constexpr unsigned kAllMethods =
    bit_set_of({ResizeMethod::scale, ResizeMethod::crop, ResizeMethod::seam, ResizeMethod::multiop,
                ResizeMethod::synthesis});
// Scaling runs no analysis; its significance holds the protected pixels only.
inline constexpr unsigned kAnalysing = kAllMethods & ~bit_set_of({ResizeMethod::scale});
// The smoothed photo guides the multi-operator plan only.
inline constexpr unsigned kMultiOp = bit_set_of({ResizeMethod::multiop, ResizeMethod::synthesis});
inline constexpr unsigned kSynthesizing = bit_set_of({ResizeMethod::synthesis});
}  // namespace stage_table

// In the order the stages run (each after the stages it reads).
inline constexpr std::array<StageRule, kStageCount> kStageRules = [] {
  using S = Stage;
  using I = StageInput;
  using namespace stage_table;
  return std::array<StageRule, kStageCount>{{
      {S::texture, 0, bit_set_of({I::photo, I::options}), kAnalysing},
      {S::tmask, bit_set_of({S::texture}), bit_set_of({I::t_edits}), kAnalysing},
      {S::significance, bit_set_of({S::tmask}),
       bit_set_of({I::photo, I::options, I::significance_edits, I::analysis}), kAllMethods},
      {S::smoothing, 0, bit_set_of({I::photo, I::options}), kMultiOp, true},
      {S::plan, bit_set_of({S::significance, S::smoothing}),
       bit_set_of({I::options, I::method, I::target_size}), kAllMethods},
      {S::replay, bit_set_of({S::plan, S::significance}), bit_set_of({I::photo}), kAllMethods},
      {S::synthesis, bit_set_of({S::replay, S::significance}),
       bit_set_of({I::photo, I::options, I::backend, I::seed}), kSynthesizing},
      {S::merge, bit_set_of({S::synthesis, S::replay, S::significance}),
       bit_set_of({I::photo, I::options, I::backend}), kSynthesizing},
  }};
}();

constexpr const StageRule& rule(Stage s) {
  return kStageRules[static_cast<int>(s)];
}

// The stages that changing `input` invalidates: those that read it and everything that reads
// their results, transitively.
constexpr unsigned invalidated_by(StageInput input) {
  unsigned out = 0;
  for (const StageRule& r : kStageRules)  // in run order, so a stage's readers come after it
    if (in_bit_set(r.reads_inputs, input) || (r.reads_stages & out))
      out |= 1u << static_cast<unsigned>(r.stage);
  return out;
}

// The table lists the stages in the order they run, each after the stages it reads; a stage that
// runs beside the others reads none.
constexpr bool stage_table_is_ordered() {
  for (int i = 0; i < kStageCount; ++i) {
    const StageRule& r = kStageRules[i];
    if (static_cast<int>(r.stage) != i || (r.reads_stages >> i) != 0) return false;
    if (r.beside && r.reads_stages != 0) return false;
  }
  return true;
}
static_assert(stage_table_is_ordered());

}  // namespace retarget
