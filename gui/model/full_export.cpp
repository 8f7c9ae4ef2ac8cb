// export_full_resolution: the document's job on the full photo, then the atomic save.
#include "full_export.hpp"

#include <cstdio>

#include "proxy.hpp"
#include "retarget/error.hpp"

namespace studio {

void ExportProgress::set(const retarget::Progress& p) {
  const std::lock_guard<std::mutex> lock(mutex_);
  stage_ = p.stage;
  fraction_ = p.fraction;
}

std::string ExportProgress::text() const {
  const std::lock_guard<std::mutex> lock(mutex_);
  if (stage_.empty()) return {};
  char buf[64];
  std::snprintf(buf, sizeof buf, "%s %.0f%%", stage_.c_str(), fraction_ * 100);
  return buf;
}

namespace {

// The export's key and strokes on a pipeline of the photo at `scale` (1: the photo itself).
void set_job(retarget::Pipeline& pipeline, const FullExport& job, double scale) {
  pipeline.set_target(to_proxy(job.key.target_width, scale), to_proxy(job.key.target_height, scale));
  pipeline.set_method(job.key.method);
  pipeline.set_backend(job.key.backend);
  pipeline.set_seed(job.key.seed);
  pipeline.set_strokes(to_proxy(job.strokes, scale));
}

// The plan the editor's engine makes for the key on the proxy: the same photo reduced, target and
// strokes scaled, default options (both are deterministic).
std::shared_ptr<const retarget::OpPlan> proxy_plan(const FullExport& job, std::stop_token stop,
                                                   ExportProgress& progress) {
  retarget::Pipeline pipeline(make_proxy(*job.photo, job.proxy_scale), job.backends);
  set_job(pipeline, job, job.proxy_scale);
  pipeline.run_until(retarget::Stage::plan, {stop, [&progress](const retarget::Progress& p) {
                                               retarget::Progress q = p;
                                               q.stage = "the preview's " + p.stage;
                                               progress.set(q);
                                             }});
  return pipeline.results().plan;
}

}  // namespace

std::string export_full_resolution(const FullExport& job, std::stop_token stop, ExportProgress& progress) {
  try {
    std::shared_ptr<const retarget::OpPlan> guide = job.plan;
    if (!guide && job.proxy_scale < 1.0) guide = proxy_plan(job, stop, progress);
    retarget::Pipeline pipeline(*job.photo, job.backends);
    retarget::PipelineOptions options;
    options.keep_levels = false;  // nothing shows this run's levels
    options.multiop.guide = guide;
    pipeline.set_options(options);
    set_job(pipeline, job, 1.0);
    pipeline.run({stop, [&progress](const retarget::Progress& p) { progress.set(p); }});
    retarget::SaveOptions opt;
    opt.jpeg_quality = job.quality;
    opt.overwrite = job.overwrite;
    retarget::save_photo(job.path, retarget::result_photo(*job.photo, *pipeline.results().result), opt);
    return {};
  } catch (const retarget::Error& e) {
    return e.kind() == retarget::ErrorKind::cancelled ? "cancelled" : e.what();
  } catch (const std::exception& e) {
    return e.what();
  }
}

}  // namespace studio
