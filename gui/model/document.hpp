// The open document: the photo, its strokes (with history), the target size and the resize
// parameters — everything a session sidecar stores — plus where it came from and whether it has
// unsaved changes. Conversions to and from retarget::Session live here so that a session round trip
// through the editor's state is unit-tested without a window.
#pragma once

#include <cstdint>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>

#include "engine_session.hpp"
#include "history.hpp"
#include "retarget/io.hpp"
#include "retarget/pipeline.hpp"
#include "retarget/session.hpp"
#include "target_size.hpp"

namespace studio {

struct DocumentParams {
  int target_width = 0, target_height = 0;
  retarget::ResizeMethod method = retarget::ResizeMethod::synthesis;
  retarget::BackendChoice backend = retarget::BackendChoice::automatic;
  std::uint64_t seed = 1;
  bool operator==(const DocumentParams&) const = default;
};

struct Document {
  std::filesystem::path photo_path;
  std::shared_ptr<const retarget::Photo> photo;       // shared with the exporter; never mutated
  std::optional<std::filesystem::path> session_path;  // where Ctrl+S writes; nullopt = not saved yet
  StrokeHistory history;
  TargetSize target;
  retarget::ResizeMethod method = retarget::ResizeMethod::synthesis;
  retarget::BackendChoice backend = retarget::BackendChoice::automatic;
  std::uint64_t seed = 1;

  int photo_width() const { return target.source_width(); }
  int photo_height() const { return target.source_height(); }
  DocumentParams params() const;
  // Strokes or parameters differ from the last save (or load).
  bool modified() const { return history.modified() || params() != saved_params; }
  void mark_saved();
  // What the engine should compute for the document as it is now.
  JobKey job_key() const;
  // Ctrl+S: the session file, else the photo's conventional sidecar "<photo>.retarget.json".
  std::filesystem::path default_session_path() const;
  // Export dialog: "<folder>/<stem>-retargeted<ext>" next to the photo.
  std::filesystem::path default_export_path() const;

  DocumentParams saved_params;
};

// A fresh document for a loaded photo (target 100%, no strokes).
Document make_document(std::filesystem::path photo_path, std::shared_ptr<const retarget::Photo> photo);

// The session the document would save (photo path as opened; save_session makes it relative).
retarget::Session to_session(const Document& doc);
// Applies a session to a document whose photo is already loaded: strokes become the (undoable)
// history, the target is taken in pixels (0 = the photo's size), method/backend/seed as stored.
// Validation happened in retarget::load_session; the caller applies only a session that loaded.
void apply_session(Document& doc, const retarget::Session& session);
// Applies a recovered session (recovery.hpp) to the document as loaded, which stays the saved
// state: when the recovered strokes begin with the loaded ones, the rest become undoable steps on
// top of them; otherwise they replace the history. Either way the document is modified until saved.
void restore_session(Document& doc, const retarget::Session& session);

}  // namespace studio
