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
  // The worker gets its own copy, or a proxy of a photo larger than a screen: the editor keeps the
  // photo for display and export, and neither side ever sees the other's buffer change.
  const double scale = proxy_scale(photo->pixels.width(), photo->pixels.height(), request.proxy_max_side);
  auto worker = std::make_unique<retarget::PipelineWorker>(make_proxy(*photo, scale), std::move(wake),
                                                           std::move(backends));
  out.engine = std::make_unique<EngineSession>(std::move(worker), scale);
  return out;
}

}  // namespace studio
