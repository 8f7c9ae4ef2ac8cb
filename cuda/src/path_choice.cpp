#include "path_choice.hpp"

#include "kernels.hpp"

namespace retarget_cuda::detail {

bool tensor_path_for(const DeviceLimits& device, int patch_size, SearchPath path, bool& half,
                     std::string* why_not) {
  auto kib = [](std::size_t bytes) { return std::to_string((bytes + 1023) / 1024) + " KB"; };
  // FP16 ranks at twice TF32's rate, but its tiles are larger: `automatic` takes TF32 where only
  // its tiles fit (the A100's 5x5).
  bool f16 = path != SearchPath::tensor_tf32;
  if (path == SearchPath::automatic && patch_size <= kMaxTcPatch &&
      tc_shared_bytes(patch_size, true) > device.smem_optin)
    f16 = false;
  std::string why;
  if (path == SearchPath::exact_simt)
    why = "the exact path was asked for";
  else if (!device.tc_built)
    why = "this build has no tensor-core kernel for compute capability " + std::to_string(device.cc_major) +
          "." + std::to_string(device.cc_minor) + " (it needs 8.0 or newer)";
  else if (patch_size > kMaxTcPatch)
    why = std::to_string(patch_size) + "x" + std::to_string(patch_size) +
          " patches exceed the tensor-core tiles' " + std::to_string(kMaxTcPatch) + "x" +
          std::to_string(kMaxTcPatch);
  else if (const std::size_t need = tc_shared_bytes(patch_size, f16); need > device.smem_optin)
    why = "its tiles need " + kib(need) + " of shared memory per block, the device allows " +
          kib(device.smem_optin);
  if (why_not) *why_not = why;
  half = why.empty() && f16;
  return why.empty();
}

}  // namespace retarget_cuda::detail
