// Which M-step path a level takes on a device: the tensor-core ranking (FP16 or TF32) or the exact
// CUDA-core kernel alone. Plain host code on the device's limits, so the CPU tests can check the
// choice for devices this project has no access to (Turing, Ampere and Ada cards).
#pragma once

#include <cstddef>
#include <string>

#include "retarget_cuda/synthesis.hpp"

namespace retarget_cuda::detail {

struct DeviceLimits {
  int cc_major = 0, cc_minor = 0;
  bool tc_built = false;       // the build has the tensor-core kernel for this compute capability
  std::size_t smem_optin = 0;  // shared memory a block may opt in to (cudaDeviceProp)
};

// True when levels with this patch size rank on the tensor cores (half: in FP16, else TF32;
// `automatic` prefers FP16 and takes TF32 where only its smaller tiles fit);
// false with the reason in *why_not when the exact kernel must do all the work.
bool tensor_path_for(const DeviceLimits& device, int patch_size, SearchPath path, bool& half,
                     std::string* why_not);

}  // namespace retarget_cuda::detail
