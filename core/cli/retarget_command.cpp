// `retarget IN -o OUT` and `retarget analyze IN`: thin layers over the Pipeline. Every output
// (photo, plan, report, dumps) is written only after all computation succeeded, each atomically,
// so an error or Ctrl-C leaves nothing behind.
#include <sys/resource.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <nlohmann/json.hpp>
#include <regex>
#include <vector>

#include "commands.hpp"
#include "progress_bar.hpp"
#include "retarget/atomic_file.hpp"
#include "retarget/error.hpp"
#include "retarget/io.hpp"
#include "retarget/op_plan.hpp"
#include "retarget/plan_overlay.hpp"
#include "retarget/session.hpp"
#include "retarget/significance.hpp"
#include "retarget/visualize.hpp"

namespace retarget::cli {

SizeArg parse_size(const std::string& text, const char* what) {
  static const std::regex pattern(R"(^([0-9]+(\.[0-9]+)?)(%?)$)");
  std::smatch m;
  if (!std::regex_match(text, m, pattern))
    throw Error(ErrorKind::usage, std::string(what) + " \"" + text +
                                      "\" is not a size: give pixels (e.g. 640) or a percentage (e.g. 50%)");
  SizeArg arg;
  arg.percent = m[3].length() == 1;
  arg.value = std::stod(m[1].str());
  if (!arg.percent && m[2].length() > 0)
    throw Error(ErrorKind::usage, std::string(what) + " \"" + text + "\" must be a whole number of pixels");
  return arg;
}

int resolve_size(const std::optional<SizeArg>& arg, int source) {
  if (!arg) return source;
  const double px = arg->percent ? source * arg->value / 100.0 : arg->value;
  return static_cast<int>(std::min(std::lround(px), 1L << 30));
}

namespace {

LoadOptions load_options_for(const InputOptions& in) {
  if (!(in.max_megapixels > 0)) throw Error(ErrorKind::usage, "--max-megapixels must be positive");
  LoadOptions o;
  o.max_pixels = static_cast<std::uint64_t>(in.max_megapixels * 1e6);
  return o;
}

// Refuse before doing any work, not after a long computation.
void refuse_existing(const std::filesystem::path& p, bool overwrite) {
  std::error_code ec;
  if (!p.empty() && !overwrite && std::filesystem::exists(p, ec))
    throw Error(ErrorKind::usage, p.string() + " exists (use --overwrite to replace it)");
}

// Loads the user's masks (photo-sized, any format, non-zero = apply) into pipeline edits.
PipelineEdits load_edits(const InputOptions& in, const LoadOptions& lo, int width, int height) {
  PipelineEdits e;
  auto mask = [&](const std::filesystem::path& p, Image& into) {
    if (p.empty()) return;
    into = load_map(p, lo);
    if (into.width() != width || into.height() != height)
      throw Error(ErrorKind::bad_input, p.string() + " is " + std::to_string(into.width()) + "x" +
                                            std::to_string(into.height()) + ", the photo is " +
                                            std::to_string(width) + "x" + std::to_string(height));
  };
  mask(in.tmask, e.tmask);
  mask(in.tmask_add, e.tmask_add);
  mask(in.tmask_remove, e.tmask_remove);
  mask(in.protect, e.protect);
  mask(in.discard, e.discard);
  Image sig;
  mask(in.significance, sig);
  if (!sig.empty()) e.significance = significance_from_map(sig);
  // The editor saves strokes in photo pixels, so they apply to the photo as they are.
  if (!in.strokes.empty()) e.strokes = load_session(in.strokes).strokes;
  return e;
}

double round3(double v) {
  return std::round(v * 1000.0) / 1000.0;
}

// The process's peak resident memory so far (ru_maxrss is in KiB on Linux), in MiB.
double peak_rss_mib() {
  rusage usage{};
  if (getrusage(RUSAGE_SELF, &usage) != 0) return 0.0;
  return round3(static_cast<double>(usage.ru_maxrss) / 1024.0);
}

nlohmann::json stage_report(const Pipeline& p) {
  nlohmann::json stages = nlohmann::json::array();
  for (int i = 0; i < kStageCount; ++i) {
    const Stage s = static_cast<Stage>(i);
    const StageStats& st = p.stats(s);
    if (st.runs == 0) continue;
    stages.push_back({{"stage", to_string(s)}, {"ms", round3(st.last_ms)}});
  }
  return stages;
}

nlohmann::json texture_report(const TextureTimings& t) {
  return {{"prepare", round3(t.prepare)},     {"reliability", round3(t.reliability)},
          {"threshold", round3(t.threshold)}, {"slic", round3(t.slic)},
          {"vote", round3(t.vote)},           {"graphcut", round3(t.graphcut)},
          {"upsample", round3(t.upsample)},   {"total", round3(t.total)}};
}

// A map of any size as an 8-bit image of the photo's size.
Image at_photo_size(const Image& map, const Photo& photo, Resample mode) {
  return resize_image(map, photo.pixels.width(), photo.pixels.height(), mode);
}

void dump_analysis(const std::filesystem::path& dir, const Pipeline& p) {
  const PipelineResults& r = p.results();
  const Photo& photo = p.photo();
  if (r.reliability)
    save_png(dir / "reliability.png",
             at_photo_size(normalized_for_display(*r.reliability, true), photo, Resample::linear));
  if (r.tmask_raw) save_png(dir / "tmask_raw.png", at_photo_size(*r.tmask_raw, photo, Resample::nearest));
  if (r.superpixel_labels) {
    const Image labels =
        resize_image(*r.superpixel_labels, photo.pixels.width(), photo.pixels.height(), Resample::nearest);
    save_png(dir / "superpixels.png", draw_superpixel_boundaries(photo.pixels, labels));
  }
  if (r.tmask) save_png(dir / "tmask.png", *r.tmask);
  if (r.texture_saliency)
    save_png(dir / "texture_saliency.png", at_photo_size(*r.texture_saliency, photo, Resample::linear));
  if (r.global_saliency)
    save_png(dir / "saliency.png", at_photo_size(*r.global_saliency, photo, Resample::linear));
  if (r.significance) save_png(dir / "significance.png", *r.significance);
  if (r.objects) save_png(dir / "objects.png", *r.objects);
  if (r.keep) save_png(dir / "keep.png", *r.keep);
}

void make_dir(const std::filesystem::path& dir) {
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec) throw Error(ErrorKind::io, dir.string() + ": cannot create directory (" + ec.message() + ")");
}

// Per synthesis level, what the backend measured (kernel times for CUDA; empty for the CPU).
nlohmann::json backend_levels_report(const BackendReport& b) {
  nlohmann::json levels = nlohmann::json::array();
  for (const BackendLevelReport& l : b.levels)
    levels.push_back({{"exemplar", {l.exemplar_width, l.exemplar_height}},
                      {"path", l.path},
                      {"search_device_ms", round3(l.search_device_ms)},
                      {"search_ms", round3(l.search_ms)},
                      {"vote_ms", round3(l.vote_ms)},
                      {"setup_ms", round3(l.setup_ms)},
                      {"search_tflops", round3(l.search_tflops)}});
  return levels;
}

}  // namespace

void check_target_size(ResizeMethod method, int src_w, int src_h, int dst_w, int dst_h) {
  // An impossible size is the input's fault for the CLI (exit 3), so ask for it as such.
  if (dst_w < 1 || dst_h < 1 || dst_w > 4 * src_w || dst_h > 4 * src_h)
    throw Error(ErrorKind::bad_input, "target size " + std::to_string(dst_w) + "x" + std::to_string(dst_h) +
                                          " is out of range 1..4x the source (" + std::to_string(src_w) +
                                          "x" + std::to_string(src_h) + ")");
  if (method == ResizeMethod::crop && (dst_w > src_w || dst_h > src_h))
    throw Error(ErrorKind::bad_input, "crop cannot enlarge (" + std::to_string(src_w) + "x" +
                                          std::to_string(src_h) + " to " + std::to_string(dst_w) + "x" +
                                          std::to_string(dst_h) + ")");
}

void run_retarget(const RetargetOptions& opt, const BackendFactory& backends, const JobControl& outer) {
  ProgressBar bar(opt.in.quiet);
  JobControl job = outer;
  job.on_progress = [&bar](const Progress& p) { bar.update(p); };

  const ResizeMethod method = parse_resize_method(opt.method);
  const BackendChoice backend = parse_backend(opt.backend);
  format_from_extension(opt.output);  // fails early (usage) on an unknown output extension
  if (opt.jpeg_quality < 1 || opt.jpeg_quality > 100)
    throw Error(ErrorKind::usage,
                "JPEG quality " + std::to_string(opt.jpeg_quality) + " is out of range 1..100");
  const LoadOptions lo = load_options_for(opt.in);
  for (const auto* out : {&opt.output, &opt.plan_out, &opt.in.report})
    refuse_existing(*out, opt.in.overwrite);
  std::error_code ec;
  if (!opt.in.overwrite && std::filesystem::exists(opt.output, ec) &&
      std::filesystem::equivalent(opt.in.input, opt.output, ec))
    throw Error(ErrorKind::usage, "the output is the input file (use --overwrite to replace it)");

  const auto t0 = std::chrono::steady_clock::now();
  job.report({"load", 0, 0, 0.0, 0.0});
  Photo photo = load_photo(opt.in.input, lo);
  const double load_ms =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  const int src_w = photo.pixels.width(), src_h = photo.pixels.height();
  const int dst_w = resolve_size(opt.width, src_w), dst_h = resolve_size(opt.height, src_h);
  PipelineEdits edits = load_edits(opt.in, lo, src_w, src_h);

  Pipeline pipeline(std::move(photo), backends);
  if (opt.in.dump_dir.empty()) {  // the level images are only written by --dump-dir
    PipelineOptions options;
    options.keep_levels = false;
    pipeline.set_options(options);
  }
  pipeline.set_edits(std::move(edits));
  pipeline.set_method(method);
  pipeline.set_backend(backend);
  pipeline.set_seed(opt.seed);
  check_target_size(method, src_w, src_h, dst_w, dst_h);
  pipeline.set_target(dst_w, dst_h);
  pipeline.run(job, {});
  const PipelineResults& r = pipeline.results();
  if (!r.note.empty() && !opt.in.quiet) {
    bar.finish();
    std::fprintf(stderr, "retarget: %s\n", r.note.c_str());
  }

  const Photo result = result_photo(pipeline.photo(), *r.result);

  // Everything is computed: write the outputs, the photo first. If a later write fails, the files
  // this run created are removed again, so a failed run leaves nothing half done.
  SaveOptions save_options;
  save_options.jpeg_quality = opt.jpeg_quality;
  save_options.overwrite = opt.in.overwrite;
  std::vector<std::filesystem::path> created;
  auto write = [&](const std::filesystem::path& p, auto&& writer) {
    const bool existed = std::filesystem::exists(p, ec);
    writer();
    if (!existed) created.push_back(p);
  };
  try {
    job.report({"save", 0, 0, 0.0, 0.0});
    const auto ts = std::chrono::steady_clock::now();
    write(opt.output, [&] { save_photo(opt.output, result, save_options); });
    const double save_ms =
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - ts).count();
    if (!opt.plan_out.empty())
      write(opt.plan_out,
            [&] { write_file_atomically(opt.plan_out, plan_to_json(*r.plan), opt.in.overwrite); });
    if (!opt.in.dump_dir.empty()) {
      const auto& dir = opt.in.dump_dir;
      make_dir(dir);
      dump_analysis(dir, pipeline);
      if (r.significance) save_png(dir / "seams.png", draw_plan(*r.plan, pipeline.photo().pixels));
      if (r.smoothed) save_png(dir / "smoothed.png", *r.smoothed);
      save_png(dir / "multiop.png", *r.initial);
      if (r.tmask_out) save_png(dir / "tmask_out.png", *r.tmask_out);
      if (r.rigid) save_png(dir / "rigid.png", *r.rigid);
      if (r.keep_out) save_png(dir / "keep_out.png", *r.keep_out);
      for (std::size_t i = 0; i < r.levels.size(); ++i)
        if (r.levels[i]) save_png(dir / ("level" + std::to_string(i + 1) + ".png"), *r.levels[i]);
      if (r.before_merge) save_png(dir / "before_merge.png", *r.before_merge);
      save_png(dir / "result.png", *r.result);
    }
    bar.finish();
    if (!opt.in.report.empty()) {
      nlohmann::json stages = stage_report(pipeline);
      stages.insert(stages.begin(), nlohmann::json{{"stage", "load"}, {"ms", round3(load_ms)}});
      stages.push_back({{"stage", "save"}, {"ms", round3(save_ms)}});
      const auto level_reports = [](const std::vector<LevelReport>& from) {
        nlohmann::json levels = nlohmann::json::array();
        for (const LevelReport& l : from)
          levels.push_back({{"level", l.level + 1},
                            {"width", l.width},
                            {"height", l.height},
                            {"sites", l.sites},
                            {"iterations", l.iterations},
                            {"energies", l.energy},
                            {"max_reuse", l.max_reuse},
                            {"omega", l.omega},
                            {"refinement", l.refinement},
                            {"iteration_ms", l.iteration_ms},
                            {"ms", round3(l.ms)}});
        return levels;
      };
      const nlohmann::json levels =
          r.synthesis ? level_reports(r.synthesis->levels) : nlohmann::json::array();
      nlohmann::json report = {
          {"version", RETARGET_VERSION},
          {"input",
           {{"path", opt.in.input.string()},
            {"width", src_w},
            {"height", src_h},
            {"channels", pipeline.photo().pixels.channels()},
            {"format", to_string(pipeline.photo().format)}}},
          {"output",
           {{"path", opt.output.string()},
            {"width", result.pixels.width()},
            {"height", result.pixels.height()}}},
          {"method", to_string(method)},
          {"seed", opt.seed},
          {"plan", {{"method", r.plan->method}, {"cost", r.plan->cost}, {"operations", r.plan->ops.size()}}},
          {"significance", opt.in.significance.empty() ? "saliency" : opt.in.significance.string()},
          {"global_saliency", r.global_method},
          {"backend", r.backend.empty() ? nlohmann::json(nullptr) : nlohmann::json(r.backend)},
          {"backend_device", r.backend_report.device},
          {"backend_notice", r.backend_report.notice},
          {"backend_levels", backend_levels_report(r.backend_report)},
          {"stages", stages},
          {"texture_ms", texture_report(r.texture_ms)},
          {"synthesis_levels", levels},
          {"merge_levels", level_reports(r.merge_levels)},
          {"coherence",
           {{"plan", {{"mean", r.plan_coherence.mean}, {"worst", r.plan_coherence.worst}}},
            {"synthesis", {{"mean", r.synthesis_coherence.mean}, {"worst", r.synthesis_coherence.worst}}},
            {"synthesis_discarded", r.synthesis_discarded}}},
          {"peak_rss_mib", peak_rss_mib()}};
      write(opt.in.report,
            [&] { write_file_atomically(opt.in.report, report.dump(2) + "\n", opt.in.overwrite); });
    }
  } catch (...) {
    for (const auto& p : created) std::filesystem::remove(p, ec);
    throw;
  }
  if (!opt.in.quiet)
    std::fprintf(stderr, "retarget: wrote %s (%dx%d -> %dx%d, %s)\n", opt.output.string().c_str(), src_w,
                 src_h, result.pixels.width(), result.pixels.height(), to_string(method));
}

void run_analyze(const InputOptions& opt, const JobControl& outer) {
  ProgressBar bar(opt.quiet);
  JobControl job = outer;
  job.on_progress = [&bar](const Progress& p) { bar.update(p); };
  if (opt.dump_dir.empty()) throw Error(ErrorKind::usage, "analyze needs --dump-dir");
  const LoadOptions lo = load_options_for(opt);
  refuse_existing(opt.report, opt.overwrite);

  const auto t0 = std::chrono::steady_clock::now();
  Photo photo = load_photo(opt.input, lo);
  const double load_ms =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  const int w = photo.pixels.width(), h = photo.pixels.height();
  PipelineEdits edits = load_edits(opt, lo, w, h);
  Pipeline pipeline(std::move(photo));
  pipeline.set_edits(std::move(edits));
  pipeline.set_method(ResizeMethod::multiop);
  // Analysis only: texture, T-mask and significance; the plan is not needed.
  pipeline.set_target(w, h);
  pipeline.run_until(Stage::significance, job);
  bar.finish();
  make_dir(opt.dump_dir);
  dump_analysis(opt.dump_dir, pipeline);
  if (!opt.report.empty()) {
    nlohmann::json stages = stage_report(pipeline);
    stages.insert(stages.begin(), nlohmann::json{{"stage", "load"}, {"ms", round3(load_ms)}});
    const nlohmann::json report = {{"version", RETARGET_VERSION},
                                   {"input", {{"path", opt.input.string()}, {"width", w}, {"height", h}}},
                                   {"global_saliency", pipeline.results().global_method},
                                   {"stages", stages},
                                   {"texture_ms", texture_report(pipeline.results().texture_ms)},
                                   {"peak_rss_mib", peak_rss_mib()}};
    write_file_atomically(opt.report, report.dump(2) + "\n", opt.overwrite);
  }
  if (!opt.quiet)
    std::fprintf(stderr, "retarget: analysis of %s written to %s\n", opt.input.string().c_str(),
                 opt.dump_dir.string().c_str());
}

}  // namespace retarget::cli
