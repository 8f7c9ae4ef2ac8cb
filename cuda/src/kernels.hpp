// Private to cuda/: the device-side records and the kernel launchers shared by the host
// orchestration (context.cpp) and the kernels (search_exact.cu, search_tc.cu). Launchers take plain
// device pointers and a stream and return the launch's cudaError_t; nothing here allocates.
#pragma once

#include <cuda_runtime.h>

#include <cstddef>
#include <cstdint>

#include "retarget_cuda/types.hpp"

namespace retarget_cuda::detail {

constexpr int kMaxPatch = 15;  // core's validate() allows patch sizes 3..15
constexpr int kMaxPart = kMaxPatch * kMaxPatch;
constexpr int kTileM = 128;     // queries per tensor-core block
constexpr int kTileN = 256;     // candidates (one exemplar row segment) per step
constexpr int kTopK = 8;        // approximate winners a block keeps per query
constexpr int kExtra = 16;      // k-slots of the split-precision mean/spatial terms
constexpr int kMaxTcPatch = 7;  // larger patches do not fit the shared-memory tiles

// One site of a search call as the kernels see it.
struct Query {
  Site site;
  Window win;
  std::int32_t prev;  // -1 for none; inside `win` or -1 (the host checks)
  std::int32_t any;   // no valid candidate in the window and no previous match: all are allowed
};

// A level's exemplar on the device.
struct LevelData {
  const float4* ex4 = nullptr;         // RGB0 per pixel, the values the CPU reference uses
  const std::uint32_t* exb = nullptr;  // TF32 bits of (colour - mean), RGB interleaved
  const float4* cand = nullptr;  // per full-patch centre: patch mean of (colour - mean), Σ(colour - mean)²
  const std::uint8_t* valid = nullptr;
  const float* xs = nullptr;  // normalized coordinate of each column / row
  const float* ys = nullptr;
  int ew = 0, eh = 0, patch = 0;
  float m0 = 0.0f, m1 = 0.0f, m2 = 0.0f;  // level mean colour (subtracted in exb and cand)
  float xc = 0.0f, yc = 0.0f;             // centre of the coordinate range (keeps expanded terms small)
};

// One search call on the device.
struct SearchData {
  const Query* queries = nullptr;
  const std::int32_t* counts = nullptr;
  const float* out = nullptr;  // the output, RGB tight rows of ow pixels
  int ow = 0, oh = 0;
  float omega = 0.0f, beta = 0.0f;
  unsigned long long* best = nullptr;  // per query: (cost bits << 32 | index), atomically minimized
  const volatile int* stop = nullptr;  // nonzero: finish early (results discarded)
};

struct TopEntry {
  float cost;
  std::int32_t index;
};

// Per site of a vote: centre, matched exemplar centre and weight.
struct VoteSite {
  std::int32_t x, y, q;
  float weight;
  std::int32_t x0, x1, y0, y1;  // the patch's extent around (x, y), as in Site
};

// ---- level preparation ---------------------------------------------------------------------
cudaError_t launch_prepare_exemplar(const float* rgb, int pixels, float m0, float m1, float m2, float4* ex4,
                                    std::uint32_t* exb, bool tf32, cudaStream_t stream);
cudaError_t launch_prepare_candidates(const float4* ex4, int ew, int eh, int patch, float m0, float m1,
                                      float m2, float4* cand, cudaStream_t stream);

// ---- exact search (any site, any device) ------------------------------------------------------
// items: per block (query, first window row, last window row, unused).
cudaError_t launch_simt_search(const LevelData& lv, const SearchData& sd, const int4* items, int count,
                               cudaStream_t stream);
// Exact re-rank of the tensor-core winners (and the previous match) of every slot.
cudaError_t launch_rerank(const LevelData& lv, const SearchData& sd, const std::int32_t* slot_query,
                          int slots, const TopEntry* part, int splits, cudaStream_t stream);
cudaError_t launch_finalize(const unsigned long long* best, Match* out, int count, cudaStream_t stream);

// ---- tensor-core ranking -------------------------------------------------------------------
// Padded patch dimension (multiple of 8) and row length of a query's feature vector.
__host__ __device__ constexpr int tc_d8(int patch) {
  return (3 * patch * patch + 7) / 8 * 8;
}
__host__ __device__ constexpr int tc_ka(int patch) {
  return tc_d8(patch) + kExtra;
}
std::size_t tc_shared_bytes(int patch);
// Whether this build has the tensor-core kernel for the device's compute capability.
bool tc_compiled_for(int cc_major, int cc_minor);
cudaError_t tc_configure(int patch);
cudaError_t launch_query_features(const LevelData& lv, const SearchData& sd, const std::int32_t* slot_query,
                                  int slots, std::uint32_t* feat, float* na, int4* slot_win,
                                  cudaStream_t stream);
cudaError_t launch_tc_search(const LevelData& lv, const SearchData& sd, const std::uint32_t* feat,
                             const float* na, const int4* slot_win, const int4* bbox, int tiles, int splits,
                             TopEntry* part, cudaStream_t stream);

// ---- E-step --------------------------------------------------------------------------------
cudaError_t launch_vote(const float4* ex4, int ew, int radius, float* out, int ow, int oh,
                        const std::uint8_t* mask, const VoteSite* sites, const std::int32_t* grid,
                        int grid_width, int grid_height, int spacing, cudaStream_t stream);

}  // namespace retarget_cuda::detail
