// The exact kernels of the CUDA synthesis backend: level preparation, the brute-force M-step on the
// CUDA cores, the exact re-rank of tensor-core winners, and the E-step average.
//
// Every cost and every average is computed with the CPU reference's operations in its order
// (synthesis_cpu.cpp: per-channel sums of squared differences over the part's rows, the reuse
// penalty, the spatial term; double sums over the grid in row-major order), with explicit
// round-to-nearest intrinsics so that nvcc cannot contract them into FMAs. Costs are then equal bit
// for bit to the CPU's, and so is the arg-min under the shared tie rule: the winner is the
// smallest (cost, index) pair, which a 64-bit atomicMin on (cost bits << 32 | index) finds in any
// order because non-negative floats order like their bit patterns.
#include <cuda_fp16.h>

#include <cfloat>

#include "kernels.hpp"

namespace retarget_cuda::detail {
namespace {

constexpr int kSimtThreads = 128;
constexpr unsigned long long kNoMatch = ~0ull;

__device__ __forceinline__ unsigned long long pack(float cost, int index) {
  return (static_cast<unsigned long long>(__float_as_uint(cost)) << 32) | static_cast<unsigned int>(index);
}

__device__ __forceinline__ unsigned long long umin64(unsigned long long a, unsigned long long b) {
  return a < b ? a : b;
}

// detail::spatial_term of core: n·(dx² + dy²) + spread.
__device__ __forceinline__ float spatial_exact(const Site& s, float qx, float qy) {
  const float dx = __fsub_rn(qx, s.cx), dy = __fsub_rn(qy, s.cy);
  const float n = static_cast<float>((s.x1 - s.x0 + 1) * (s.y1 - s.y0 + 1));
  return __fadd_rn(__fmul_rn(n, __fadd_rn(__fmul_rn(dx, dx), __fmul_rn(dy, dy))), s.spread);
}

// μ = 1 + β·max(0, t_q − [q == previous]).
__device__ __forceinline__ float penalty_exact(const SearchData& sd, int q, int prev) {
  const int c = sd.counts[q] - (q == prev ? 1 : 0);
  return __fadd_rn(1.0f, __fmul_rn(sd.beta, static_cast<float>(c > 0 ? c : 0)));
}

__device__ __forceinline__ float cost_exact(const SearchData& sd, const LevelData& lv, const Query& qr,
                                            float ssd, int qx, int qy, int q) {
  const float base = __fmul_rn(sd.omega, spatial_exact(qr.site, lv.xs[qx], lv.ys[qy]));
  return __fmul_rn(penalty_exact(sd, q, qr.prev), __fadd_rn(ssd, base));
}

__device__ __forceinline__ void accumulate(float* acc, float r, float g, float b, float4 e) {
  const float d0 = __fsub_rn(r, e.x), d1 = __fsub_rn(g, e.y), d2 = __fsub_rn(b, e.z);
  acc[0] = __fadd_rn(acc[0], __fmul_rn(d0, d0));
  acc[1] = __fadd_rn(acc[1], __fmul_rn(d1, d1));
  acc[2] = __fadd_rn(acc[2], __fmul_rn(d2, d2));
}

// The CPU sums four lanes (R, G, B, and an X lane that stays 0) as (a0 + a1) + (a2 + a3).
__device__ __forceinline__ float lanes_sum(const float* acc) {
  return __fadd_rn(__fadd_rn(acc[0], acc[1]), __fadd_rn(acc[2], 0.0f));
}

// The site's part of the output into shared memory (rows x cols RGB).
__device__ void load_part(const Site& s, const float* out, int ow, float* f) {
  const int cols = s.x1 - s.x0 + 1, rows = s.y1 - s.y0 + 1;
  for (int i = threadIdx.x; i < rows * cols; i += blockDim.x) {
    const int dy = i / cols, dx = i - dy * cols;
    const float* o = out + (static_cast<size_t>(s.y + s.y0 + dy) * ow + s.x + s.x0 + dx) * 3;
    f[3 * i] = o[0];
    f[3 * i + 1] = o[1];
    f[3 * i + 2] = o[2];
  }
}

__device__ __forceinline__ unsigned long long warp_min(unsigned long long v) {
  for (int o = 16; o > 0; o >>= 1) v = umin64(v, __shfl_xor_sync(0xffffffffu, v, o));
  return v;
}

// Block-wide minimum, then one atomic per block. Every thread of the block must call it.
__device__ void block_min_to(unsigned long long v, unsigned long long* dst) {
  __shared__ unsigned long long red[32];
  v = warp_min(v);
  const int w = threadIdx.x >> 5, l = threadIdx.x & 31;
  if (l == 0) red[w] = v;
  __syncthreads();
  if (w == 0) {
    v = l < static_cast<int>(blockDim.x >> 5) ? red[l] : kNoMatch;
    v = warp_min(v);
    if (l == 0 && v != kNoMatch) atomicMin(dst, v);
  }
}

__device__ __forceinline__ unsigned int tf32_bits(float x) {
#if defined(__CUDA_ARCH__) && __CUDA_ARCH__ >= 800
  unsigned int r;
  asm("cvt.rna.tf32.f32 %0, %1;\n" : "=r"(r) : "f"(x));
  return r;
#else
  return __float_as_uint(x);
#endif
}

__global__ void prepare_exemplar(const float* rgb, int pixels, float m0, float m1, float m2, float4* ex4,
                                 std::uint32_t* exb, bool tf32) {
  const int i = blockIdx.x * blockDim.x + threadIdx.x;
  if (i >= pixels) return;
  const float r = rgb[3 * i], g = rgb[3 * i + 1], b = rgb[3 * i + 2];
  ex4[i] = make_float4(r, g, b, 0.0f);
  if (tf32) {
    exb[3 * i] = tf32_bits(r - m0);
    exb[3 * i + 1] = tf32_bits(g - m1);
    exb[3 * i + 2] = tf32_bits(b - m2);
  }
}

// The FP16 copies of (colour − level mean) for the tensor-core ranking: H0 = the values, H1 = the
// same one half earlier (H1[k] = H0[k + 1]); see LevelData::exh0.
__global__ void prepare_half(const float* rgb, int pixels, float m0, float m1, float m2, __half* h0,
                             __half* h1) {
  const int i = blockIdx.x * blockDim.x + threadIdx.x;
  if (i >= pixels) return;
  const float v[3] = {rgb[3 * i] - m0, rgb[3 * i + 1] - m1, rgb[3 * i + 2] - m2};
  for (int c = 0; c < 3; ++c) {
    const __half x = __float2half_rn(half_range(v[c]));
    h0[3 * i + c] = x;
    if (3 * i + c > 0) h1[3 * i + c - 1] = x;
  }
}

// Per centre whose patch fits: the patch mean of (colour − level mean) per channel and its squared
// norm (the constant terms of the expanded distance). Other centres get zeros (never ranked).
__global__ void prepare_candidates(const float4* ex4, int ew, int eh, int patch, float m0, float m1, float m2,
                                   float4* cand) {
  const int x = blockIdx.x * blockDim.x + threadIdx.x, y = blockIdx.y;
  if (x >= ew) return;
  const int r = patch / 2;
  float4 c = make_float4(0.0f, 0.0f, 0.0f, 0.0f);
  if (x >= r && x < ew - r && y >= r && y < eh - r) {
    float s0 = 0.0f, s1 = 0.0f, s2 = 0.0f, sq = 0.0f;
    for (int dy = -r; dy <= r; ++dy)
      for (int dx = -r; dx <= r; ++dx) {
        const float4 e = ex4[static_cast<size_t>(y + dy) * ew + x + dx];
        const float a = e.x - m0, b = e.y - m1, d = e.z - m2;
        s0 += a;
        s1 += b;
        s2 += d;
        sq += a * a + b * b + d * d;
      }
    const float inv = 1.0f / static_cast<float>(patch * patch);
    c = make_float4(s0 * inv, s1 * inv, s2 * inv, sq);
  }
  cand[static_cast<size_t>(y) * ew + x] = c;
}

// One block per (site, band of window rows). Each thread takes runs of four neighbouring
// candidates of a row and slides along the part's rows, so every exemplar pixel it loads serves
// four candidates; the site's part sits in shared memory and is read as a broadcast.
__global__ void __launch_bounds__(kSimtThreads) simt_search(LevelData lv, SearchData sd, const int4* items) {
  __shared__ float f[kMaxPart * 3];
  __shared__ int stop;
  const int4 it = items[blockIdx.x];
  const Query qr = sd.queries[it.x];
  if (threadIdx.x == 0) stop = sd.stop ? *sd.stop : 0;
  load_part(qr.site, sd.out, sd.ow, f);
  __syncthreads();
  if (stop) return;
  const Site& s = qr.site;
  const Window& w = qr.win;
  const int cols = s.x1 - s.x0 + 1, rows = s.y1 - s.y0 + 1;
  const int runs = (w.x1 - w.x0 + 4) / 4;
  const int total = (it.z - it.y + 1) * runs;
  const int last = lv.ew - 1;
  unsigned long long best = kNoMatch;
  int visited = 0;
  for (int run = threadIdx.x; run < total; run += blockDim.x) {
    // A band can hold a whole window: poll the stop flag (mapped host memory) every 16 runs.
    if ((++visited & 15) == 0 && sd.stop && *sd.stop) break;
    const int qy = it.y + run / runs, qx0 = w.x0 + (run % runs) * 4;
    float acc[4][3] = {};
    const int px0 = qx0 + s.x0;
    for (int dy = 0; dy < rows; ++dy) {
      const float4* row = lv.ex4 + static_cast<size_t>(qy + s.y0 + dy) * lv.ew;
      float4 e0 = row[min(px0, last)], e1 = row[min(px0 + 1, last)], e2 = row[min(px0 + 2, last)];
      const float* fr = f + dy * cols * 3;
      for (int dx = 0; dx < cols; ++dx) {
        const float4 e3 = row[min(px0 + dx + 3, last)];
        const float r = fr[3 * dx], g = fr[3 * dx + 1], b = fr[3 * dx + 2];
        accumulate(acc[0], r, g, b, e0);
        accumulate(acc[1], r, g, b, e1);
        accumulate(acc[2], r, g, b, e2);
        accumulate(acc[3], r, g, b, e3);
        e0 = e1;
        e1 = e2;
        e2 = e3;
      }
    }
#pragma unroll
    for (int c = 0; c < 4; ++c) {
      const int qx = qx0 + c;
      if (qx <= w.x1) {
        const int q = qy * lv.ew + qx;
        if (qr.any || lv.valid[q] || q == qr.prev)
          best = umin64(best, pack(cost_exact(sd, lv, qr, lanes_sum(acc[c]), qx, qy, q), q));
      }
    }
  }
  block_min_to(best, sd.best + it.x);
}

// One block per tensor-core slot: the exact cost of every approximate winner the search blocks
// kept for it, and of its previous match (which the ranking saw with the wrong penalty).
__global__ void __launch_bounds__(kSimtThreads)
    rerank(LevelData lv, SearchData sd, const std::int32_t* slot_query, const TopEntry* part, int splits) {
  __shared__ float f[kMaxPart * 3];
  const int slot = blockIdx.x;
  const int qi = slot_query[slot];
  if (qi < 0) return;
  const Query qr = sd.queries[qi];
  load_part(qr.site, sd.out, sd.ow, f);
  __syncthreads();
  const Site& s = qr.site;
  const int cols = s.x1 - s.x0 + 1, rows = s.y1 - s.y0 + 1;
  const int tile = slot / kTileM, row = slot % kTileM;
  const int entries = splits * kTopK;
  unsigned long long best = kNoMatch;
  for (int j = threadIdx.x; j <= entries; j += blockDim.x) {
    int q = qr.prev;
    if (j < entries)
      q = part[(static_cast<size_t>(tile * splits + j / kTopK) * kTileM + row) * kTopK + j % kTopK].index;
    if (q < 0) continue;
    const int qx = q % lv.ew, qy = q / lv.ew;
    if (qx < qr.win.x0 || qx > qr.win.x1 || qy < qr.win.y0 || qy > qr.win.y1) continue;
    float acc[3] = {0.0f, 0.0f, 0.0f};
    for (int dy = 0; dy < rows; ++dy) {
      const float4* e = lv.ex4 + static_cast<size_t>(qy + s.y0 + dy) * lv.ew + qx + s.x0;
      const float* fr = f + dy * cols * 3;
      for (int dx = 0; dx < cols; ++dx) accumulate(acc, fr[3 * dx], fr[3 * dx + 1], fr[3 * dx + 2], e[dx]);
    }
    best = umin64(best, pack(cost_exact(sd, lv, qr, lanes_sum(acc), qx, qy, q), q));
  }
  block_min_to(best, sd.best + qi);
}

__global__ void finalize(const unsigned long long* best, Match* out, int count) {
  const int i = blockIdx.x * blockDim.x + threadIdx.x;
  if (i >= count) return;
  const unsigned long long v = best[i];
  Match m;
  m.index = v == kNoMatch ? -1 : static_cast<std::int32_t>(v & 0xffffffffu);
  m.cost = v == kNoMatch ? 0.0f : __uint_as_float(static_cast<unsigned int>(v >> 32));
  out[i] = m;
}

// The E-step of the CPU reference, per output pixel: double sums over the covering grid cells in
// row-major order.
__global__ void vote(const float4* ex4, int ew, int radius, float* out, int ow, int oh,
                     const std::uint8_t* mask, const VoteSite* sites, const std::int32_t* grid, int gw,
                     int gh, int sp) {
  const int x = blockIdx.x * blockDim.x + threadIdx.x, y = blockIdx.y;
  if (x >= ow || y >= oh || !mask[static_cast<size_t>(y) * ow + x]) return;
  const int r = radius;
  // As the CPU's: a cell's patch sits within r of the cell, so cells up to 2r away may cover the
  // pixel, and the patch's own extent decides.
  const int gy0 = y - 2 * r <= 0 ? 0 : (y - 2 * r + sp - 1) / sp, gy1 = min(gh - 1, (y + 2 * r) / sp);
  const int gx0 = x - 2 * r <= 0 ? 0 : (x - 2 * r + sp - 1) / sp, gx1 = min(gw - 1, (x + 2 * r) / sp);
  double s0 = 0.0, s1 = 0.0, s2 = 0.0, ws = 0.0;
  for (int gy = gy0; gy <= gy1; ++gy)
    for (int gx = gx0; gx <= gx1; ++gx) {
      const int si = grid[gy * gw + gx];
      if (si < 0) continue;
      const VoteSite v = sites[si];
      if (x < v.x + v.x0 || x > v.x + v.x1 || y < v.y + v.y0 || y > v.y + v.y1) continue;
      const int ex = v.q % ew + (x - v.x), ey = v.q / ew + (y - v.y);
      const float4 e = ex4[static_cast<size_t>(ey) * ew + ex];
      const double wt = v.weight;
      s0 = __dadd_rn(s0, __dmul_rn(wt, static_cast<double>(e.x)));
      s1 = __dadd_rn(s1, __dmul_rn(wt, static_cast<double>(e.y)));
      s2 = __dadd_rn(s2, __dmul_rn(wt, static_cast<double>(e.z)));
      ws = __dadd_rn(ws, wt);
    }
  if (ws > 0.0) {
    float* o = out + (static_cast<size_t>(y) * ow + x) * 3;
    o[0] = __double2float_rn(__ddiv_rn(s0, ws));
    o[1] = __double2float_rn(__ddiv_rn(s1, ws));
    o[2] = __double2float_rn(__ddiv_rn(s2, ws));
  }
}

}  // namespace

cudaError_t launch_prepare_half(const float* rgb, int pixels, float m0, float m1, float m2,
                                std::uint32_t* exh0, std::uint32_t* exh1, cudaStream_t stream) {
  if (pixels <= 0) return cudaSuccess;
  const std::size_t bytes = (3ull * pixels + kHalfPad) * 2;
  cudaError_t e = cudaMemsetAsync(exh0, 0, bytes, stream);
  if (e == cudaSuccess) e = cudaMemsetAsync(exh1, 0, bytes, stream);
  if (e != cudaSuccess) return e;
  prepare_half<<<(pixels + 255) / 256, 256, 0, stream>>>(
      rgb, pixels, m0, m1, m2, reinterpret_cast<__half*>(exh0), reinterpret_cast<__half*>(exh1));
  return cudaGetLastError();
}

cudaError_t launch_prepare_exemplar(const float* rgb, int pixels, float m0, float m1, float m2, float4* ex4,
                                    std::uint32_t* exb, bool tf32, cudaStream_t stream) {
  if (pixels <= 0) return cudaSuccess;
  prepare_exemplar<<<(pixels + 255) / 256, 256, 0, stream>>>(rgb, pixels, m0, m1, m2, ex4, exb, tf32);
  return cudaGetLastError();
}

cudaError_t launch_prepare_candidates(const float4* ex4, int ew, int eh, int patch, float m0, float m1,
                                      float m2, float4* cand, cudaStream_t stream) {
  prepare_candidates<<<dim3((ew + 127) / 128, eh), 128, 0, stream>>>(ex4, ew, eh, patch, m0, m1, m2, cand);
  return cudaGetLastError();
}

cudaError_t launch_simt_search(const LevelData& lv, const SearchData& sd, const int4* items, int count,
                               cudaStream_t stream) {
  if (count <= 0) return cudaSuccess;
  simt_search<<<count, kSimtThreads, 0, stream>>>(lv, sd, items);
  return cudaGetLastError();
}

cudaError_t launch_rerank(const LevelData& lv, const SearchData& sd, const std::int32_t* slot_query,
                          int slots, const TopEntry* part, int splits, cudaStream_t stream) {
  if (slots <= 0) return cudaSuccess;
  rerank<<<slots, kSimtThreads, 0, stream>>>(lv, sd, slot_query, part, splits);
  return cudaGetLastError();
}

cudaError_t launch_finalize(const unsigned long long* best, Match* out, int count, cudaStream_t stream) {
  if (count <= 0) return cudaSuccess;
  finalize<<<(count + 255) / 256, 256, 0, stream>>>(best, out, count);
  return cudaGetLastError();
}

cudaError_t launch_vote(const float4* ex4, int ew, int radius, float* out, int ow, int oh,
                        const std::uint8_t* mask, const VoteSite* sites, const std::int32_t* grid,
                        int grid_width, int grid_height, int spacing, cudaStream_t stream) {
  vote<<<dim3((ow + 127) / 128, oh), 128, 0, stream>>>(ex4, ew, radius, out, ow, oh, mask, sites, grid,
                                                       grid_width, grid_height, spacing);
  return cudaGetLastError();
}

}  // namespace retarget_cuda::detail
