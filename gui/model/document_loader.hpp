// Opening a photo (optionally with a session) off the UI thread: decoding a 45 MP JPEG and copying
// it into the engine take a second or more, and the UI never waits. The result replaces the open
// document only when everything loaded: a bad photo or session changes nothing.
#pragma once

#include <filesystem>
#include <functional>
#include <memory>
#include <optional>

#include "document.hpp"
#include "engine_session.hpp"
#include "proxy.hpp"
#include "retarget/pipeline_worker.hpp"
#include "retarget/session.hpp"

namespace studio {

struct LoadRequest {
  std::filesystem::path photo;
  std::optional<retarget::Session> session;           // apply after the photo loaded
  std::optional<std::filesystem::path> session_path;  // where it came from (Ctrl+S writes there)
  int proxy_max_side = kProxyMaxSide;                 // the engine works on a proxy above this
};

struct LoadedDocument {
  Document doc;
  std::unique_ptr<EngineSession> engine;
};

// Blocking; run it on a BackgroundTask. `wake` is handed to the PipelineWorker (called on its
// thread). Throws retarget::Error (bad_input for unreadable photos).
LoadedDocument load_document(LoadRequest request, std::function<void()> wake,
                             retarget::BackendFactory backends);

}  // namespace studio
