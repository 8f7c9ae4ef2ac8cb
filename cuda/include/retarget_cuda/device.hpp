// What the CUDA runtime can offer on this machine. No CUDA headers here: callers (the CLI, the
// engine's backend selection) include it without the toolkit.
#pragma once

#include <cstddef>
#include <string>

namespace retarget_cuda {

struct DeviceInfo {
  bool available = false;  // a device is usable by this build
  std::string name;        // e.g. "NVIDIA H100 80GB HBM3"; empty when unavailable
  int compute_major = 0, compute_minor = 0;
  std::size_t memory_bytes = 0;
  std::string
      reason;  // why not available, e.g. "CUDA driver version is insufficient for CUDA runtime version"
};

// Queries device 0. Never throws; a missing driver or device is reported in `reason`.
DeviceInfo probe_device();

}  // namespace retarget_cuda
