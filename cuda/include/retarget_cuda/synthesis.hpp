// The CUDA synthesis primitives over plain buffers: the exact nearest-neighbour search of the
// M-step and the weighted average of the E-step (see core's retarget/synthesis.hpp for the
// metric; these structs mirror its PatchSite / SearchWindow / Match field for field). No CUDA,
// OpenCV or core headers here, so callers compile without the toolkit.
//
//   std::unique_ptr<retarget_cuda::Context> ctx;
//   retarget_cuda::Status s = retarget_cuda::Context::create({}, ctx);   // own stream, device 0
//   if (s.ok()) s = ctx->begin_level(level, stop);
//   if (s.ok()) s = ctx->nearest_neighbours(search, matches, stop);
//
// A Context is one synthesis job: it owns a stream and grow-only device and pinned-host pools
// that are reused by every level and iteration; all work is queued on that stream and the host
// waits on it only where it needs a result (the matches, the voted output). It is not thread-safe:
// one caller at a time. Every call returns a Status instead of throwing; after a cuda_error the
// context should be dropped.
#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>
#include <stop_token>
#include <string>

#include "retarget_cuda/types.hpp"

struct CUstream_st;  // cudaStream_t is CUstream_st*, declared without the CUDA headers

namespace retarget_cuda {

using Stream = CUstream_st*;

enum class StatusCode {
  ok,
  no_device,         // no usable device or driver
  out_of_memory,     // a device or pinned allocation failed; the context freed its pools
  invalid_argument,  // buffers disagree in size, a site or window does not fit, ...
  cancelled,         // the stop token was triggered; the call's results are not valid
  cuda_error,        // any other CUDA failure (the message names the call)
};

struct Status {
  StatusCode code = StatusCode::ok;
  std::string message;  // empty when ok
  bool ok() const { return code == StatusCode::ok; }
};

// One pyramid level's exemplar (retarget::ExemplarLevel): the views need to live only during the call.
struct LevelDesc {
  RgbView colour;
  MaskView candidates;  // nonzero where a patch centred there may be matched
  float origin_x = 0.0f, origin_y = 0.0f, step_x = 0.0f, step_y = 0.0f;
  int patch_size = 7;
};

// The M-step over `count` sites (retarget::SearchRequest).
struct SearchDesc {
  RgbView output;
  const Site* sites = nullptr;
  const Window* windows = nullptr;
  const std::int32_t* previous = nullptr;
  std::size_t count = 0;
  const std::int32_t* counts = nullptr;  // exemplar width x height entries
  float omega = 0.0f, beta = 0.0f;
};

// The E-step (retarget::VoteRequest); `output` is updated in place.
struct VoteDesc {
  RgbViewMut output;
  MaskView mask;
  const Site* sites = nullptr;
  const Match* matches = nullptr;
  const float* weights = nullptr;
  std::size_t count = 0;
  const std::int32_t* site_grid = nullptr;
  int grid_width = 0, grid_height = 0, spacing = 1;
};

// Which kernels run the M-step.
//  exact_simt:   FP32 on the CUDA cores, every candidate of the window in the CPU reference's
//                order of operations (bit-identical costs).
//  tensor_tf32:  sites whose patch lies wholly inside the output are ranked by a TF32 tensor-core
//                distance (mma.sync) over the window, and the best few of each are re-ranked
//                exactly as above; border sites and windows with no valid candidate use exact_simt.
//                Needs compute capability 8.0 and patches up to 7x7 (shared memory).
//  tensor_f16:   the same with FP16 features (m16n8k16): the same 11 significant bits as TF32 at
//                twice the tensor-core rate; the exact re-rank still decides.
//  automatic:    tensor_f16 where it can run, else exact_simt.
enum class SearchPath { automatic, exact_simt, tensor_tf32, tensor_f16 };

struct ContextOptions {
  int device = 0;
  SearchPath path = SearchPath::automatic;
  Stream stream = nullptr;  // null: the context creates (and destroys) its own non-blocking stream
  // Device bytes the context may hold in its pools (0 = as many as the device gives); a request
  // beyond it fails with out_of_memory, like a full device (tests use it to exercise fallbacks).
  std::size_t memory_limit = 0;
};

// Counters since the last reset_stats(), for benchmarks and reports.
struct Stats {
  double search_gpu_ms = 0;   // device time of the M-step kernels (events around them)
  double search_wall_ms = 0;  // host time inside nearest_neighbours
  double vote_wall_ms = 0;    // host time inside vote (kernel, copy back, host copy)
  double level_wall_ms = 0;   // host time inside begin_level
  double search_flops = 0;    // 2 * sum over sites of |window| * 3 * part pixels
  std::int64_t sites_tensor = 0, sites_simt = 0, calls = 0;
};

class Context {
 public:
  // Fails with no_device when no device or driver is usable, out_of_memory, or cuda_error.
  static Status create(const ContextOptions& options, std::unique_ptr<Context>& out);
  ~Context();
  Context(const Context&) = delete;
  Context& operator=(const Context&) = delete;

  Status begin_level(const LevelDesc& level, std::stop_token stop = {});
  // matches: `count` entries, written only when the call succeeds.
  Status nearest_neighbours(const SearchDesc& search, Match* matches, std::stop_token stop = {});
  Status vote(const VoteDesc& vote, std::stop_token stop = {});

  // Frees the pools (the next call allocates again).
  void release();
  // Whether levels with this patch size rank on the tensor cores on this device (with this
  // context's path option); else the exact kernel does all the work, and *why_not says why.
  bool tensor_path(int patch_size, std::string* why_not = nullptr) const;
  // "tensor_f16", "tensor_tf32" or "exact_simt": the M-step's path for interior sites at this level.
  const char* path_name() const;
  const std::string& device_name() const;
  const Stats& stats() const;
  void reset_stats();

 private:
  struct Impl;
  explicit Context(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

}  // namespace retarget_cuda
