// The CUDA synthesis backend as the engine sees it: a retarget::SynthesisBackend over the
// primitives of synthesis.hpp, and the BackendFactory the CLI and the editor install.
//
//   retarget::Pipeline p(photo, retarget_cuda::backend_factory());   // --backend auto|cpu|cuda
//   retarget::cli::run_retarget(opt, retarget_cuda::backend_factory(), job);
//
// The backend gives up the GPU without failing the job when the device runs out of memory: the
// CPU reference takes over the rest of the level (and of every later level that is not smaller),
// and a one-line message goes to BackendOptions::on_message (default: standard error).
#pragma once

#include <cstddef>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "retarget/pipeline.hpp"
#include "retarget/synthesis.hpp"
#include "retarget_cuda/synthesis.hpp"

namespace retarget_cuda {

struct BackendOptions {
  int device = 0;
  SearchPath path = SearchPath::automatic;
  std::size_t memory_limit = 0;  // see ContextOptions (tests force the out-of-memory fallback with it)
  bool cpu_fallback = true;      // on out-of-memory hand over to the CPU; false: throw Error(internal)
  std::function<void(const std::string&)> on_message;  // fallback notices; empty = standard error
  // Levels that this device could search only with the exact CUDA-core kernel (no tensor-core
  // path for the patch size: compute capability below 8.0, or tiles larger than the shared memory
  // of Ampere and Ada consumer cards) run on the CPU reference instead, whose pruned exact search
  // is several times faster than that brute force (cuda/DESIGN.md). backend_factory sets it for
  // `auto`; an explicit `cuda` keeps every level on the device.
  bool cpu_without_tensor_path = false;
};

// The CUDA backend (name() "cuda"), or nullptr with the reason in *why_not (e.g. "CUDA driver
// version is insufficient for CUDA runtime version") when no usable device is present. Never
// throws for a missing device.
std::unique_ptr<retarget::SynthesisBackend> make_cuda_backend(std::string* why_not = nullptr,
                                                              const BackendOptions& options = {});

// The engine's backend selection: cpu -> the CPU reference; cuda -> the CUDA backend, or
// Error(usage) "the CUDA backend is not available: <reason>"; automatic -> CUDA when available
// (with cpu_without_tensor_path, unless options.path names a path), else the CPU with
// note = "no CUDA device (<reason>): using the CPU".
retarget::BackendFactory backend_factory(BackendOptions options = {});

// What a CUDA backend did, per level (begin_level opens a new entry).
struct LevelStats {
  int exemplar_width = 0, exemplar_height = 0;
  // "tensor_f16", "tensor_tf32", "exact_simt" or "cpu" (after an out-of-memory fallback, or with
  // cpu_without_tensor_path where the device has no tensor-core path)
  std::string path;
  Stats counters;  // the context's counters for this level
};
struct BackendStats {
  std::string device;  // e.g. "NVIDIA H100 80GB HBM3"
  std::vector<LevelStats> levels;
  std::string fallback;  // the out-of-memory or no-tensor-path notice, empty if the GPU did all the work
};
// The statistics of a backend made by make_cuda_backend, else nullptr.
const BackendStats* backend_stats(const retarget::SynthesisBackend& backend);

}  // namespace retarget_cuda
