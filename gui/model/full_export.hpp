// The export of a document edited on a proxy (proxy.hpp): the whole pipeline again at the photo's
// full resolution, on its own thread, with progress for the status bar and a stop for Esc; the
// editor stays usable meanwhile. The result is saved as the CLI saves it (ICC and EXIF carried).
#pragma once

#include <filesystem>
#include <memory>
#include <mutex>
#include <stop_token>
#include <string>
#include <vector>

#include "engine_session.hpp"
#include "retarget/io.hpp"
#include "retarget/pipeline.hpp"
#include "retarget/strokes.hpp"

namespace studio {

struct FullExport {
  std::shared_ptr<const retarget::Photo> photo;  // the document's, full resolution
  JobKey key;                                    // in the photo's pixels
  std::vector<retarget::Stroke> strokes;         // in the photo's pixels
  // The proxy's plan for this key (null: none current): the export takes its operators, scaled,
  // so that it is the preview at full size (MultiOpOptions::guide).
  std::shared_ptr<const retarget::OpPlan> plan;
  retarget::BackendFactory backends;
  std::filesystem::path path;
  int quality = 95;
  bool overwrite = false;
  // The proxy's scale (proxy.hpp). Without a current plan (an export asked for before the preview
  // of the key came) the export makes the proxy's plan first, so that it still shows what the
  // preview will show.
  double proxy_scale = 1.0;
};

// What the export is doing, shared between its thread and the UI.
class ExportProgress {
 public:
  void set(const retarget::Progress& p);
  // "plan 40%" and the like; empty before the first report.
  std::string text() const;

 private:
  mutable std::mutex mutex_;
  std::string stage_;
  double fraction_ = 0;
};

// Blocking (run it on a BackgroundTask). Returns an empty string on success, else the engine's or
// the writer's one-line message; a stop leaves no file and returns "cancelled".
std::string export_full_resolution(const FullExport& job, std::stop_token stop, ExportProgress& progress);

}  // namespace studio
