// Document: session conversion and bookkeeping (see document.hpp).
#include "document.hpp"

#include <algorithm>
#include <span>
#include <utility>

namespace studio {

DocumentParams Document::params() const {
  return {target.width_px(), target.height_px(), method, backend, seed};
}

void Document::mark_saved() {
  history.mark_saved();
  saved_params = params();
}

JobKey Document::job_key() const {
  return {target.width_px(), target.height_px(), method, backend, history.state_id(), seed};
}

std::filesystem::path Document::default_session_path() const {
  return session_path ? *session_path : retarget::session_path_for(photo_path);
}

std::filesystem::path Document::default_export_path() const {
  std::filesystem::path ext = photo_path.extension();
  if (ext.empty()) ext = ".png";
  return photo_path.parent_path() / (photo_path.stem().string() + "-retargeted" + ext.string());
}

Document make_document(std::filesystem::path photo_path, std::shared_ptr<const retarget::Photo> photo) {
  Document doc;
  doc.photo_path = std::move(photo_path);
  doc.target.set_source(photo->pixels.width(), photo->pixels.height());
  doc.photo = std::move(photo);
  doc.mark_saved();
  return doc;
}

retarget::Session to_session(const Document& doc) {
  retarget::Session s;
  s.photo = doc.photo_path;
  s.strokes = doc.history.applied_copy();
  // 0 means "unchanged" in a session; keep files minimal and stable when nothing is resized.
  s.target_width = doc.target.width_px() == doc.photo_width() ? 0 : doc.target.width_px();
  s.target_height = doc.target.height_px() == doc.photo_height() ? 0 : doc.target.height_px();
  if (s.target_width != 0 || s.target_height != 0) {
    s.target_width = doc.target.width_px();
    s.target_height = doc.target.height_px();
  }
  s.method = retarget::to_string(doc.method);
  s.backend = retarget::to_string(doc.backend);
  s.seed = doc.seed;
  return s;
}

namespace {

// The session's target size and parameters, parsed first: a bad name throws before anything changed.
struct SessionParams {
  retarget::ResizeMethod method;
  retarget::BackendChoice backend;
};
SessionParams parse_params(const retarget::Session& s) {
  return {retarget::parse_resize_method(s.method), retarget::parse_backend(s.backend)};
}
void set_params(Document& doc, const retarget::Session& s, const SessionParams& p) {
  const int w = s.target_width > 0 ? s.target_width : doc.photo_width();
  const int h = s.target_height > 0 ? s.target_height : doc.photo_height();
  doc.target.set_pixels(w, h);
  doc.method = p.method;
  doc.backend = p.backend;
  doc.seed = s.seed;
}

}  // namespace

void apply_session(Document& doc, const retarget::Session& s) {
  const SessionParams p = parse_params(s);
  doc.history.reset(s.strokes);
  set_params(doc, s, p);
  doc.mark_saved();
}

void restore_session(Document& doc, const retarget::Session& s) {
  const SessionParams p = parse_params(s);
  const std::span<const retarget::Stroke> loaded = doc.history.applied();
  const bool on_top =
      s.strokes.size() >= loaded.size() && std::equal(loaded.begin(), loaded.end(), s.strokes.begin());
  if (on_top) {
    for (std::size_t i = loaded.size(); i < s.strokes.size(); ++i) doc.history.push(s.strokes[i]);
  } else {
    doc.history.reset(s.strokes);
    doc.history.mark_unsaved();
  }
  set_params(doc, s, p);
}

}  // namespace studio
