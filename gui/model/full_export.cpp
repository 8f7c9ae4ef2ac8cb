// export_full_resolution: the document's job on the full photo, then the atomic save.
#include "full_export.hpp"

#include <cstdio>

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

std::string export_full_resolution(const FullExport& job, std::stop_token stop, ExportProgress& progress) {
  try {
    retarget::Pipeline pipeline(*job.photo, job.backends);
    retarget::PipelineOptions options;
    options.keep_levels = false;  // nothing shows this run's levels
    options.multiop.guide = job.plan;
    pipeline.set_options(options);
    pipeline.set_target(job.key.target_width, job.key.target_height);
    pipeline.set_method(job.key.method);
    pipeline.set_backend(job.key.backend);
    pipeline.set_seed(job.key.seed);
    pipeline.set_strokes(job.strokes);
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
