// The CLI's commands as plain functions over parsed options, so main.cpp only parses, maps errors
// to exit codes and handles SIGINT.
#pragma once

#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "retarget/pipeline.hpp"
#include "retarget/progress.hpp"

namespace retarget::cli {

// A size given as pixels ("640") or a percentage of the source ("50%", "12.5%").
struct SizeArg {
  bool percent = false;
  double value = 0.0;
};

// Parses "640" or "50%"; throws Error(usage) for anything else (negative, empty, "12px").
SizeArg parse_size(const std::string& text, const char* what);
// Resolves against the source dimension (rounded; range checks are the engine's).
int resolve_size(const std::optional<SizeArg>& arg, int source);

// Options shared by both commands: the input, its corrections and the analysis.
struct InputOptions {
  std::filesystem::path input;
  std::filesystem::path tmask, tmask_add, tmask_remove, protect, discard;  // PNG masks, non-zero = apply
  std::filesystem::path significance;  // replaces the computed significance
  std::filesystem::path strokes;       // an editor session whose strokes apply after the masks
  std::filesystem::path dump_dir, report;
  bool quiet = false;
  bool overwrite = false;
  double max_megapixels = 200.0;
};

struct RetargetOptions {
  InputOptions in;
  std::filesystem::path output;
  std::optional<SizeArg> width, height;
  std::string method = "synthesis";
  std::string backend = "auto";
  std::uint64_t seed = 1;  // the synthesis seed
  std::filesystem::path plan_out;
  int jpeg_quality = 95;
};

// `retarget IN -o OUT ...`: the whole pipeline. Throws retarget::Error.
void run_retarget(const RetargetOptions& options, const BackendFactory& backends, const JobControl& job);

// `retarget analyze IN --dump-dir DIR`: T-region detection and significance only, every map dumped.
void run_analyze(const InputOptions& options, const JobControl& job);

// Refuses a target the CLI cannot make from a src_w x src_h photo (outside 1..4x the source, or a
// crop that would enlarge) with Error(bad_input): for the CLI an impossible size is the input's fault.
void check_target_size(ResizeMethod method, int src_w, int src_h, int dst_w, int dst_h);

struct EvalOptions {
  std::vector<std::filesystem::path> photos;  // files and/or directories (their photos, not recursive)
  std::string methods = "scale,crop,seam,multiop,synthesis";
  std::string width, height;  // as the main command's --width/--height; at least one
  std::filesystem::path out_dir;
  int max_side = 0;  // > 0: photos with a longer side are downscaled to it first
  bool quiet = false;
  bool overwrite = false;
  double max_megapixels = 200.0;
};

// `retarget eval PHOTOS... --out-dir DIR`: every method on every photo through the Pipeline, scored
// by bidirectional similarity; writes DIR/<photo>_<method>.png, DIR/<photo>_sheet.png, results.md
// and results.csv. Returns the exit status: 0, or 3 when some photos could not be read (each is
// reported on stderr and skipped). Throws retarget::Error for everything else, leaving nothing behind.
int run_eval(const EvalOptions& options, const BackendFactory& backends, const JobControl& job);

}  // namespace retarget::cli
