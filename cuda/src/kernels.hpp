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
  // The same values as FP16, as words of two halves: exh0 word j = halves (2j, 2j+1), exh1 word j =
  // halves (2j+1, 2j+2), so that any two neighbouring halves are one aligned word of one of them.
  // Both end with kHalfPad padding halves of zeros.
  const std::uint32_t* exh0 = nullptr;
  const std::uint32_t* exh1 = nullptr;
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
// Two element types rank the candidates, with the same 11 significant bits: TF32 (m16n8k8, one
// feature per word) and FP16 (m16n8k16, two per word, twice the tensor-core rate).
constexpr int kHalfPad = 1024;  // halves of padding after exh0 / exh1 (tile rows read past the end)
#ifdef __CUDACC__
// Clamps a feature to FP16's finite range: a float photo far outside [0, 1] must not rank with
// infinities (the exact re-rank still decides).
__device__ __forceinline__ float half_range(float v) {
  return fminf(fmaxf(v, -65504.0f), 65504.0f);
}
#endif

// TF32: the patch dimension padded to a multiple of 8 features.
__host__ __device__ constexpr int tc_d8(int patch) {
  return (3 * patch * patch + 7) / 8 * 8;
}
// FP16: each patch row of 3·patch halves padded to an even count (pairs never straddle rows),
// then the whole to a multiple of 16 halves.
__host__ __device__ constexpr int tc_row_halves(int patch) {
  return 3 * patch + (3 * patch & 1);
}
__host__ __device__ constexpr int tc_k16(int patch) {
  return (patch * tc_row_halves(patch) + 15) / 16 * 16;
}
// Words of a query's main features (a multiple of 8 either way: one k step is 8 words), and the
// whole feature row with the kExtra TF32 words of the mean/spatial terms.
__host__ __device__ constexpr int tc_main_words(int patch, bool half) {
  return half ? tc_k16(patch) / 2 : tc_d8(patch);
}
__host__ __device__ constexpr int tc_ka(int patch, bool half) {
  return tc_main_words(patch, half) + kExtra;
}
std::size_t tc_shared_bytes(int patch, bool half);
// Whether this build has the tensor-core kernel for the device's compute capability.
bool tc_compiled_for(int cc_major, int cc_minor);
cudaError_t tc_configure(int patch, bool half,
                         std::size_t limit);  // limit: the device's opt-in shared memory
cudaError_t launch_prepare_half(const float* rgb, int pixels, float m0, float m1, float m2,
                                std::uint32_t* exh0, std::uint32_t* exh1, cudaStream_t stream);
cudaError_t launch_query_features(const LevelData& lv, const SearchData& sd, const std::int32_t* slot_query,
                                  int slots, bool half, std::uint32_t* feat, float* na, int4* slot_win,
                                  cudaStream_t stream);
cudaError_t launch_tc_search(const LevelData& lv, const SearchData& sd, bool half, const std::uint32_t* feat,
                             const float* na, const int4* slot_win, const int4* bbox, int tiles, int splits,
                             TopEntry* part, cudaStream_t stream);

// ---- E-step --------------------------------------------------------------------------------
cudaError_t launch_vote(const float4* ex4, int ew, int radius, float* out, int ow, int oh,
                        const std::uint8_t* mask, const VoteSite* sites, const std::int32_t* grid,
                        int grid_width, int grid_height, int spacing, cudaStream_t stream);

}  // namespace retarget_cuda::detail
