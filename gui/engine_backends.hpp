// The synthesis backends this build of the editor offers, behind the pipeline's BackendFactory
// (the only way the editor reaches a backend).
#pragma once

#include <string>

#include "retarget/pipeline.hpp"

namespace studio {

struct BackendOffer {
  retarget::BackendFactory factory;
  bool cuda_available = false;
  std::string cuda_note;  // why CUDA is not offered, for the backend menu
};

// Probes once (creating a CUDA backend costs a context); call at start-up.
BackendOffer installed_backends();

}  // namespace studio
