#include "engine_backends.hpp"

#include "retarget/error.hpp"

#ifdef RETARGET_HAVE_CUDA
#include "retarget_cuda/backend.hpp"
#endif

namespace studio {

BackendOffer installed_backends() {
  BackendOffer offer;
#ifdef RETARGET_HAVE_CUDA
  offer.factory = retarget_cuda::backend_factory();
  try {
    std::string note;
    offer.cuda_available = offer.factory(retarget::BackendChoice::cuda, note) != nullptr;
  } catch (const retarget::Error& e) {
    offer.cuda_note = e.what();
  }
#else
  offer.factory = retarget::cpu_only_backends();
  offer.cuda_note = "This build has no CUDA synthesis backend (the engine offers the CPU backend only).";
#endif
  return offer;
}

}  // namespace studio
