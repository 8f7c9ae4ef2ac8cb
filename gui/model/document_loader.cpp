// load_document: photo, engine worker and session, all or nothing (see document_loader.hpp).
#include "document_loader.hpp"

#include <utility>

namespace studio {

LoadedDocument load_document(LoadRequest request, std::function<void()> wake,
                             retarget::BackendFactory backends) {
  auto photo = std::make_shared<retarget::Photo>(retarget::load_photo(request.photo));
  LoadedDocument out;
  out.doc = make_document(request.photo, photo);
  if (request.session) {
    apply_session(out.doc, *request.session);
    out.doc.session_path = request.session_path;
  }
  // The worker gets its own copy: the editor keeps one for display and export, and neither side
  // ever sees the other's buffer change.
  auto worker = std::make_unique<retarget::PipelineWorker>(*photo, std::move(wake), std::move(backends));
  out.engine = std::make_unique<EngineSession>(std::move(worker));
  return out;
}

}  // namespace studio
