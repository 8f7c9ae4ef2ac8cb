// The tensor-core ranking of the M-step (compute capability 8.0+): for 128 sites at a time, the
// TF32 or FP16 distance to every candidate of their windows' union, keeping each site's best few
// for the exact re-rank (search_exact.cu). It never decides a match itself, so its rounding can
// only cost a miss when the true winner falls out of every block's kept set. FP16 has TF32's 11
// significant bits (the values are colour differences in [-1, 1], far from FP16's limits) and
// twice its tensor-core rate; its patch rows are padded to whole pairs of halves.
//
// The distance is expanded as cost/μ = na + nc − 2·(ã·b' + u·v):
//   b' = exemplar − level mean, as TF32, read straight from an exemplar row tile in shared memory
//        (the patch of candidate n at k = (dy, dx, c) is tile[dy][3(n + dx) + c], so one tile of
//        patch-height rows serves 256 neighbouring candidates — no materialized patch matrix);
//   ã  = the site's patch minus its own mean colour: centring the query keeps the TF32 products
//        as small as the local contrast (which is where near-ties are), and since Σã = 0 per
//        channel, ã·b' = ã·(b' − mean b');
//   u·v = n·mean(a')·mean(b') + ω·n·(c·x̂_q): the mean and spatial cross terms, five products in
//        split precision (hi·hi + hi·lo + lo·hi, three TF32 slots each), nearly FP32-exact;
//   na, nc = the remaining per-site and per-candidate constants, in FP32.
// The query side carries the −2 (exact), so the tensor cores deliver −2·(ã·b' + u·v) whole.
// Each warp computes a 64x64 block with mma.sync (m16n8k8 TF32 or m16n8k16 FP16) and keeps, per
// thread and site, its two best (cost, index) pairs; at the end the block keeps the best kTopK of
// each site.
#include <cuda_fp16.h>
#include <math_constants.h>

#include <algorithm>
#include <cfloat>
#include <climits>
#include <type_traits>

#include "kernels.hpp"

namespace retarget_cuda::detail {
namespace {

constexpr int kThreads = 256;
constexpr int kFixedPatch = 7;  // the default patch size gets its own, fully unrolled kernel
static_assert(kFixedPatch == kMaxTcPatch, "the generic kernel serves the patches below kFixedPatch");
// The extra B slots: candidate n at column n + 4·(n / 32) of rows kLdx ≡ 1 (mod 32) words apart,
// so that a fragment load (candidates 8g + j or 4g + j' of a warp, slots tq) hits 32 banks.
constexpr int kLdx = kTileN + 4 * (kTileN / 32) + 1;
static_assert(kLdx % 32 == 1, "the extra slots' rows must start one bank apart");
[[maybe_unused]] __host__ __device__ constexpr int extra_col(int n) {
  return n + 4 * (n >> 5);
}
// The (μ·nc, μ) pairs: candidate n at n + n/8, so that the four tq of an epilogue load (16 or 8
// candidates apart) fall on distinct banks.
constexpr int kNcStride = kTileN + kTileN / 8;
[[maybe_unused]] __host__ __device__ constexpr int ncmu_col(int n) {
  return n + (n >> 3);
}
// The low bits of a ranking key that hold its column within the thread's share (key_col < 64).
[[maybe_unused]] constexpr int kColumnBits = 63;

// Which of its warp's 64 candidates lane g supplies to B fragment j. Neighbouring lanes' patches
// start 12 words apart (FP16: 8 candidates of 1.5 words; TF32: 4 of 3), which puts the eight g
// on eight distinct multiples of 4 banks, and the four tq on the residues in between.
template <bool kHalf>
__host__ __device__ constexpr int cand_of(int g, int j) {
  return kHalf ? 8 * g + j : 32 * (j >> 2) + 4 * g + (j & 3);
}
// Word offset of cand_of(g, j)'s patch start beyond the lane's 12g (FP16: within the copy that
// fragment j reads: the shifted one for odd j, whose start halves are odd).
template <bool kHalf>
__host__ __device__ constexpr int cand_word(int j) {
  return kHalf ? (3 * j - (j & 1)) / 2 : 96 * (j >> 2) + 3 * (j & 3);
}
// Accumulator column e of fragment j is B column 2tq + e: candidate col_base(tq) + key_col(j, e).
template <bool kHalf>
__host__ __device__ constexpr int col_base(int tq) {
  return kHalf ? 16 * tq : 8 * tq;
}
template <bool kHalf>
__host__ __device__ constexpr int key_col(int j, int e) {
  return cand_of<kHalf>(e, j);
}

// One row segment's per-candidate inputs, copied (cp.async) one segment ahead with its B tile so
// that their global-memory latency is hidden behind the previous segment's work. Thread t copies
// and later reads candidate t's own entries. The valid flag comes as the aligned word holding it.
static_assert(kThreads == kTileN && kTileM <= kThreads,
              "one thread per candidate of a segment (and per site for the window bounds)");
// FP16 tile rows read past the last exemplar pixel by at most one row stride (plus the shifted
// copy's half); exh0 / exh1 end with kHalfPad zero halves for that.
static_assert(2 * ((3 * (kTileN + kMaxTcPatch - 1) + 3) / 2 + 3) + 2 <= kHalfPad, "FP16 row over-read");
struct CandStage {
  float4 cand[kTileN];
  std::int32_t counts[kTileN];
  float xs[kTileN];
  std::uint32_t valid[kTileN];
  float ys[kTileN];  // the segment's row, one copy per thread (each waits for its own copies only)
};

// sF's word offset of feature word k0 + t (t < 8) for the fixed patch, computed: k0 is a
// compile-time constant in the unrolled k loop, so this is a compare and two adds instead of a
// shared-memory load that the fragment loads would have to wait for.
template <int kPatch, bool kHalf>
__device__ __forceinline__ int fixed_offset(int k0, int t, int rs) {
  constexpr int rw = kHalf ? tc_row_halves(kPatch) / 2 : 3 * kPatch, real = kPatch * rw;
  static_assert(rw >= 8, "a fragment's eight words cross at most one patch row");
  const int k = k0 + t, row = k0 / rw + (t >= rw - k0 % rw ? 1 : 0), off = k + row * (rs - rw);
  return k0 + 8 <= real || k < real ? off : (k & 3);
}

// Row-segment buffers in flight: FP16 keeps three, so that one barrier per segment suffices (the
// buffer being filled was read two segments ago); TF32's tiles leave room for two only.
__host__ __device__ constexpr int tc_buffers(bool half) {
  return half ? 3 : 2;
}

// Shared-memory layout, the same on host and device.
struct TcLayout {
  int lda, rs, wpix;  // A row stride (words), B tile row stride (words), pixels per B tile row
  int copy_words;     // one copy of a B tile (FP16 keeps two: aligned and shifted by one half)
  int buf_words;      // one of the tc_buffers B buffers
  size_t b_off, bx_off, ncmu_off, lohi_off, na_off, win_off, f_off, st_off, total;
};

__host__ __device__ inline size_t align16(size_t v) {
  return (v + 15) / 16 * 16;
}

__host__ __device__ inline TcLayout tc_layout(int patch, bool half) {
  TcLayout L{};
  L.lda = tc_ka(patch, half) + 4;  // ≡ 4 (mod 8) words: the 8x4 fragment reads hit 32 distinct banks
  L.wpix = kTileN + patch - 1;
  // FP16 rows hold at least one half more than the tile's 3·wpix, so that the last candidate's
  // padding pair stays inside the row; every FP16 word is loaded (finite) and meets a zero in A.
  // TF32 rows leave their last rs − 3·wpix words unwritten; no fragment reads them (the padding
  // words of the k loop read words k mod 4 of the first row).
  // A row stride ≡ the words of a patch row (mod 4) gives the four words of a fragment load
  // (k0 + tq) four distinct residues mod 4, which with the candidates' 12g word offsets
  // (cand_word) makes every B fragment load conflict-free.
  const int min_rs = half ? (3 * L.wpix + 3) / 2 : 3 * L.wpix;
  const int row_words = half ? tc_row_halves(patch) / 2 : 3 * patch;
  L.rs = min_rs + ((row_words - min_rs) % 4 + 4) % 4;
  L.copy_words = patch * L.rs;
  L.buf_words = half ? 2 * L.copy_words : L.copy_words;
  const size_t a_bytes = static_cast<size_t>(kTileM) * L.lda * 4;
  const size_t nb = tc_buffers(half);
  const size_t b_bytes = nb * L.buf_words * 4;
  L.b_off = align16(a_bytes);
  // The final merge reuses A and B: 32 entries for each of the kTileM sites.
  const size_t ab = L.b_off + align16(b_bytes);
  const size_t merge = static_cast<size_t>(kTileM) * 32 * sizeof(TopEntry);
  L.bx_off = align16(ab > merge ? ab : merge);
  L.ncmu_off = L.bx_off + align16(nb * kExtra * kLdx * 4);
  L.lohi_off = L.ncmu_off + align16(nb * kNcStride * sizeof(float2));
  L.na_off = L.lohi_off + align16(nb * kTileM * sizeof(int2));
  L.win_off = L.na_off + align16(kTileM * 4);
  L.f_off = L.win_off + align16(kTileM * sizeof(int4));
  L.st_off = L.f_off + align16(static_cast<size_t>(tc_main_words(patch, half)) * 4);
  L.total = L.st_off + nb * sizeof(CandStage);
  return L;
}

struct TcArgs {
  const std::uint32_t* feat;
  const float* na;
  const int4* slot_win;
  const int4* bbox;
  LevelData lv;
  const std::int32_t* counts;
  float omega_n;  // ω·n
  float beta;
  int splits;
  TopEntry* part;
  const volatile int* stop;
};

#if defined(__CUDA_ARCH__) && __CUDA_ARCH__ >= 800

__device__ __forceinline__ unsigned int smem_addr(const void* p) {
  return static_cast<unsigned int>(__cvta_generic_to_shared(p));
}
__device__ __forceinline__ void cp_async4(void* dst, const void* src) {
  asm volatile("cp.async.ca.shared.global [%0], [%1], 4;\n" ::"r"(smem_addr(dst)), "l"(src));
}
__device__ __forceinline__ void cp_async16(void* dst, const void* src) {
  asm volatile("cp.async.cg.shared.global [%0], [%1], 16;\n" ::"r"(smem_addr(dst)), "l"(src));
}
__device__ __forceinline__ void cp_async_commit() {
  asm volatile("cp.async.commit_group;\n" ::);
}
template <int N>
__device__ __forceinline__ void cp_async_wait() {
  asm volatile("cp.async.wait_group %0;\n" ::"n"(N));
}
// The four A fragment words of a 16x8-word block (rows g and g + 8, words tq and tq + 4) in one
// instruction: lane l names row l % 16 of the block at word 4·(l / 16), as four 8x8 b16 matrices.
__device__ __forceinline__ void ldmatrix_x4(unsigned& a0, unsigned& a1, unsigned& a2, unsigned& a3,
                                            const void* p) {
  asm volatile("ldmatrix.sync.aligned.m8n8.x4.shared.b16 {%0,%1,%2,%3}, [%4];\n"
               : "=r"(a0), "=r"(a1), "=r"(a2), "=r"(a3)
               : "r"(smem_addr(p)));
}
__device__ __forceinline__ unsigned int tf32(float x) {
  unsigned int r;
  asm("cvt.rna.tf32.f32 %0, %1;\n" : "=r"(r) : "f"(x));
  return r;
}
__device__ __forceinline__ void mma(float* c, unsigned a0, unsigned a1, unsigned a2, unsigned a3, unsigned b0,
                                    unsigned b1) {
  asm("mma.sync.aligned.m16n8k8.row.col.f32.tf32.tf32.f32 {%0,%1,%2,%3}, {%4,%5,%6,%7}, {%8,%9}, "
      "{%0,%1,%2,%3};\n"
      : "+f"(c[0]), "+f"(c[1]), "+f"(c[2]), "+f"(c[3])
      : "r"(a0), "r"(a1), "r"(a2), "r"(a3), "r"(b0), "r"(b1));
}
// The FP16 step over the same 8 words: m16n8k16, whose fragments are the TF32 ones with two
// halves per word (and the same accumulator layout).
__device__ __forceinline__ void mma_f16(float* c, unsigned a0, unsigned a1, unsigned a2, unsigned a3,
                                        unsigned b0, unsigned b1) {
  asm("mma.sync.aligned.m16n8k16.row.col.f32.f16.f16.f32 {%0,%1,%2,%3}, {%4,%5,%6,%7}, {%8,%9}, "
      "{%0,%1,%2,%3};\n"
      : "+f"(c[0]), "+f"(c[1]), "+f"(c[2]), "+f"(c[3])
      : "r"(a0), "r"(a1), "r"(a2), "r"(a3), "r"(b0), "r"(b1));
}

#endif

// One block per (tile of 128 slots, split); the split takes every splits-th row segment of the
// tile's union window. Row segments come through cp.async, tc_buffers at a time. kPatch > 0 fixes the
// patch size at compile time (the default 7): the k loop then unrolls whole and the compiler can
// load the next fragments while the tensor cores work; 0 reads it from the level. kHalf: FP16
// features (m16n8k16) instead of TF32.
template <int kPatch, bool kHalf>
__global__ void __launch_bounds__(kThreads, 1) tc_search(TcArgs p) {
#if defined(__CUDA_ARCH__) && __CUDA_ARCH__ >= 800
  extern __shared__ __align__(16) unsigned char smem[];
  const LevelData& lv = p.lv;
  const int P = kPatch > 0 ? kPatch : lv.patch, r = P / 2;
  const int mw = tc_main_words(P, kHalf), ka = tc_ka(P, kHalf);
  const TcLayout L = tc_layout(P, kHalf);
  std::uint32_t* sA = reinterpret_cast<std::uint32_t*>(smem);
  std::uint32_t* sB = reinterpret_cast<std::uint32_t*>(smem + L.b_off);
  std::uint32_t* sBx = reinterpret_cast<std::uint32_t*>(smem + L.bx_off);
  float2* sNcMu = reinterpret_cast<float2*>(smem + L.ncmu_off);
  int2* sLoHi = reinterpret_cast<int2*>(smem + L.lohi_off);
  float* sNa = reinterpret_cast<float*>(smem + L.na_off);
  int4* sWin = reinterpret_cast<int4*>(smem + L.win_off);
  int* sF = reinterpret_cast<int*>(smem + L.f_off);
  CandStage* sSt = reinterpret_cast<CandStage*>(smem + L.st_off);
  __shared__ int sStop;

  const int tid = threadIdx.x, lane = tid & 31, warp = tid >> 5;
  const int g = lane >> 2, tq = lane & 3, wm = warp >> 2, wn = warp & 3;
  const int tile = blockIdx.x, split = blockIdx.y;
  const int4 bb = p.bbox[tile];
  const int segs = (bb.z - bb.x + kTileN) / kTileN;
  const int items = (bb.w - bb.y + 1) * segs;

  // The tile's queries stay resident for the whole search.
  {
    const std::uint32_t* gA = p.feat + static_cast<size_t>(tile) * kTileM * ka;
    const int per_row = ka / 4;
    for (int i = tid; i < kTileM * per_row; i += kThreads) {
      const int row = i / per_row, c = i - row * per_row;
      cp_async16(sA + row * L.lda + 4 * c, gA + static_cast<size_t>(row) * ka + 4 * c);
    }
    for (int i = tid; i < kTileM; i += kThreads) {
      sNa[i] = p.na[tile * kTileM + i];
      sWin[i] = p.slot_win[tile * kTileM + i];
    }
    // Word offset of main feature word k in a candidate's patch; ≡ k (mod 4), which keeps the
    // fragment loads conflict-free (tc_layout). Padding words (where A is 0) read loaded words
    // k mod 4 of the first row.
    const int row_words = kHalf ? tc_row_halves(P) / 2 : 3 * P;
    for (int k = tid; k < mw; k += kThreads)
      sF[k] = k < P * row_words ? (k / row_words) * L.rs + k % row_words : k & 3;
    if (tid == 0) sStop = 0;
  }
  cp_async_commit();

  const int xmax = min(bb.z, lv.ew - 1 - r);  // the last column of full-patch centres in the box

  // Issues the copies of row segment `item` into buffer `buf`: its B tile and its candidates'
  // inputs (columns past xmax copy xmax's, which stay unused).
  auto issue = [&](int item, int buf) {
    const int y = bb.y + item / segs, x0 = bb.x + (item % segs) * kTileN;
    {
      CandStage& st = sSt[buf];
      const int x = min(x0 + tid, xmax);
      const size_t q = static_cast<size_t>(y) * lv.ew + x;
      cp_async16(&st.cand[tid], lv.cand + q);
      cp_async4(&st.counts[tid], p.counts + q);
      cp_async4(&st.xs[tid], lv.xs + x);
      cp_async4(&st.valid[tid], lv.valid + (q & ~static_cast<size_t>(3)));
      cp_async4(&st.ys[tid], lv.ys + y);
    }
    std::uint32_t* dst = sB + buf * L.buf_words;
    if constexpr (kHalf) {
      // Copy c, word m of row dy = halves (h, h + 1), h = 2m + c of the row: from exh0 when h is
      // even, else from exh1. Rows run past the tile into the next pixels (finite). Word
      // i = (c·P + dy)·rs + m advances by kThreads < rs, so (c, dy, m) and h advance with at most
      // one wrap of m per step.
      static_assert(kThreads <= (3 * kTileN) / 2, "one row wrap per step");
      const int total = 2 * L.copy_words;
      const long long ew3 = 3ll * lv.ew;
      long long h = (static_cast<long long>(y - r) * lv.ew + (x0 - r)) * 3 + 2 * tid;
      int m = tid, dy = 0;
      for (int i = tid; i < total; i += kThreads) {
        cp_async4(dst + i, ((h & 1) ? lv.exh1 : lv.exh0) + (h >> 1));
        m += kThreads, h += 2 * kThreads;
        if (m >= L.rs) {
          m -= L.rs, h += ew3 - 2 * L.rs;
          if (++dy == P) dy = 0, h += 1 - P * ew3;
        }
      }
    } else {
      // Pixel i = dy·wpix + px advances by kThreads < wpix: one wrap of px per step at most.
      static_assert(kThreads <= kTileN, "one row wrap per step");
      const int total = P * L.wpix;
      const std::uint32_t* row = lv.exb + static_cast<size_t>(y - r) * lv.ew * 3;
      int px = tid, dy = 0;
      for (int i = tid; i < total; i += kThreads) {
        const std::uint32_t* src = row + min(x0 - r + px, lv.ew - 1) * 3;
        std::uint32_t* o = dst + dy * L.rs + 3 * px;
        cp_async4(o, src);
        cp_async4(o + 1, src + 1);
        cp_async4(o + 2, src + 2);
        px += kThreads;
        if (px >= L.wpix) px -= L.wpix, ++dy, row += static_cast<size_t>(lv.ew) * 3;
      }
    }
  };

  float b1[8], b2[8];
  int i1[8], i2[8];
#pragma unroll
  for (int k = 0; k < 8; ++k) b1[k] = b2[k] = FLT_MAX, i1[k] = i2[k] = -1;

  if (split < items) issue(split, 0);
  cp_async_commit();

  constexpr int kBufs = tc_buffers(kHalf);
  int n = 0, buf = 0, stop_seen = 0;
  for (int item = split; item < items; item += p.splits, ++n, buf = buf + 1 == kBufs ? 0 : buf + 1) {
    if (item + p.splits < items) issue(item + p.splits, buf + 1 == kBufs ? 0 : buf + 1);
    cp_async_commit();

    const int y = bb.y + item / segs, x0 = bb.x + (item % segs) * kTileN;
    // This thread's copies of the segment (issued one step ago) have landed; the rest of the
    // block's wait for the barrier below.
    cp_async_wait<1>();
    // Per-candidate constants and the split-precision v of the extra slots (one column a thread).
    {
      const int t = tid;
      const int x = x0 + t;
      float munc = CUDART_INF_F, mu = 0.0f;  // an invalid or absent candidate costs ∞
      float v[5] = {0.0f, 0.0f, 0.0f, 0.0f, 0.0f};
      if (x <= xmax) {
        const CandStage& st = sSt[buf];
        const size_t q = static_cast<size_t>(y) * lv.ew + x;
        const float4 c4 = st.cand[t];
        const float xh = st.xs[t] - lv.xc, yh = st.ys[t] - lv.yc;
        if ((st.valid[t] >> (8 * (q & 3))) & 0xffu) {
          mu = 1.0f + p.beta * static_cast<float>(st.counts[t]);
          munc = mu * (c4.w + p.omega_n * (xh * xh + yh * yh));
        }
        v[0] = c4.x, v[1] = c4.y, v[2] = c4.z, v[3] = xh, v[4] = yh;
      }
      sNcMu[buf * kNcStride + ncmu_col(t)] = make_float2(munc, mu);
      std::uint32_t* X = sBx + buf * kExtra * kLdx + extra_col(t);
#pragma unroll
      for (int j = 0; j < 5; ++j) {
        const unsigned hi = tf32(v[j]);
        const unsigned lo = tf32(v[j] - __uint_as_float(hi));
        X[j * kLdx] = hi;
        X[(5 + j) * kLdx] = lo;
        X[(10 + j) * kLdx] = hi;
      }
      X[15 * kLdx] = 0u;
      if (t < kTileM) {
        const int4 w = sWin[t];
        int2 lh = make_int2(1 << 20, 0);  // empty: no column passes (unsigned)(col - lo) <= len
        if (y >= w.y && y <= w.w) {
          const int lo = max(w.x, x0) - x0, hi = min(w.z, x0 + kTileN - 1) - x0;
          if (lo <= hi) lh = make_int2(lo, hi - lo);
        }
        sLoHi[buf * kTileM + t] = lh;
      }
    }
    __syncthreads();
    // A stop request (read by thread 0 at segment n ≡ 14 mod 16 from mapped host memory and
    // published at n ≡ 15, below) is acted on after the barrier of n ≡ 0 by all alike.
    if ((n & 15) == 0 && sStop) break;

    float acc[4][8][4];
#pragma unroll
    for (int i = 0; i < 4; ++i)
#pragma unroll
      for (int j = 0; j < 8; ++j)
#pragma unroll
        for (int e = 0; e < 4; ++e) acc[i][j][e] = 0.0f;

    // This lane's ldmatrix row: row lane % 16 of the warp's 16-row block, at word 4·(lane / 16).
    const std::uint32_t* Ab = sA + (wm * 64 + (lane & 15)) * L.lda + 4 * (lane >> 4);
    // Lane g of fragment j reads candidate wn·64 + cand_of(g, j), whose patch starts at word
    // 96·wn + 12g + cand_word(j) (FP16: in the copy shifted by one half when its start half is
    // odd, so that every pair is one aligned word; TF32: 192·wn + …). Lanes are 12 words apart.
    const std::uint32_t* Bb = sB + buf * L.buf_words + (kHalf ? 96 : 192) * wn + 12 * g;
#pragma unroll(kPatch > 0 ? tc_main_words(kPatch, kHalf) / 8 : 1)
    for (int k0 = 0; k0 < mw; k0 += 8) {
      int f0, f1;
      if constexpr (kPatch > 0) {
        f0 = fixed_offset<kPatch, kHalf>(k0, tq, L.rs);
        f1 = fixed_offset<kPatch, kHalf>(k0, tq + 4, L.rs);
      } else {
        f0 = sF[k0 + tq], f1 = sF[k0 + tq + 4];
      }
      unsigned b[8][2];
#pragma unroll
      for (int j = 0; j < 8; ++j) {
        const int o = cand_word<kHalf>(j) + (kHalf && (j & 1) ? L.copy_words : 0);
        b[j][0] = Bb[f0 + o];
        b[j][1] = Bb[f1 + o];
      }
#pragma unroll
      for (int i = 0; i < 4; ++i) {
        unsigned a0, a1, a2, a3;
        ldmatrix_x4(a0, a1, a2, a3, Ab + 16 * i * L.lda + k0);
#pragma unroll
        for (int j = 0; j < 8; ++j) {
          if constexpr (kHalf)
            mma_f16(acc[i][j], a0, a1, a2, a3, b[j][0], b[j][1]);
          else
            mma(acc[i][j], a0, a1, a2, a3, b[j][0], b[j][1]);
        }
      }
    }
#pragma unroll
    for (int e2 = 0; e2 < 2; ++e2) {
      const std::uint32_t* X = sBx + (buf * kExtra + 8 * e2 + tq) * kLdx + extra_col(wn * 64);
      unsigned b[8][2];
#pragma unroll
      for (int j = 0; j < 8; ++j) {
        const int c = extra_col(cand_of<kHalf>(g, j));  // wn·64 is a multiple of 32
        b[j][0] = X[c];
        b[j][1] = X[4 * kLdx + c];
      }
#pragma unroll
      for (int i = 0; i < 4; ++i) {
        unsigned a0, a1, a2, a3;
        ldmatrix_x4(a0, a1, a2, a3, Ab + 16 * i * L.lda + mw + 8 * e2);
#pragma unroll
        for (int j = 0; j < 8; ++j) mma(acc[i][j], a0, a1, a2, a3, b[j][0], b[j][1]);
      }
    }

    // cost = μ·(na + nc − 2·dot) = fma(μ, acc, μ·na + μ·nc), since A carries the −2. Per site,
    // each thread ranks its 16 columns of the segment as integer keys — the cost's bits with the
    // low six replaced by its key_col (its wn and tq name the rest) — with min/max only:
    // no branch, so the eight sites' chains interleave. Negative costs (rounding near 0) order
    // among themselves backwards, which only reorders near-ties the exact re-rank decides. The
    // segment's best two then join the thread's running best two.
    const int qbase = y * lv.ew + x0, cbase = wn * 64 + col_base<kHalf>(tq);
    float na[8];
    int2 lh[8];
    bool whole = true;  // every site of the warp's rows sees the whole segment
#pragma unroll
    for (int s = 0; s < 8; ++s) {
      const int row = wm * 64 + 16 * (s >> 1) + 8 * (s & 1) + g;
      na[s] = sNa[row];
      lh[s] = sLoHi[buf * kTileM + row];
      whole = whole && lh[s].x == 0 && lh[s].y == kTileN - 1;
    }
    auto rank = [&](auto windowed) {
      int m1[8], m2[8];
#pragma unroll
      for (int s = 0; s < 8; ++s) m1[s] = m2[s] = INT_MAX;
#pragma unroll
      for (int j = 0; j < 8; ++j) {
        const float2 cm[2] = {sNcMu[buf * kNcStride + ncmu_col(cbase + key_col<kHalf>(j, 0))],
                              sNcMu[buf * kNcStride + ncmu_col(cbase + key_col<kHalf>(j, 1))]};
#pragma unroll
        for (int s = 0; s < 8; ++s)
#pragma unroll
          for (int e = 0; e < 2; ++e) {
            const float munc = cm[e].x, mu = cm[e].y;
            const float cost = fmaf(mu, acc[s >> 1][j][2 * (s & 1) + e], fmaf(mu, na[s], munc));
            int key = (__float_as_int(cost) & ~kColumnBits) | key_col<kHalf>(j, e);
            if constexpr (decltype(windowed)::value)
              if (static_cast<unsigned>(cbase + key_col<kHalf>(j, e) - lh[s].x) >
                  static_cast<unsigned>(lh[s].y))
                key = INT_MAX;
            const int t = max(m1[s], key);
            m1[s] = min(m1[s], key);
            m2[s] = min(m2[s], t);
          }
      }
      // A key of INT_MAX reads as NaN and an absent candidate's as ∞: neither is inserted.
      auto insert = [&](int s, int key) {
        const float c = __int_as_float(key & ~kColumnBits);
        const int index = qbase + cbase + (key & kColumnBits);
        const bool lt1 = c < b1[s], lt2 = c < b2[s];
        b2[s] = lt1 ? b1[s] : lt2 ? c : b2[s];
        i2[s] = lt1 ? i1[s] : lt2 ? index : i2[s];
        b1[s] = lt1 ? c : b1[s];
        i1[s] = lt1 ? index : i1[s];
      };
#pragma unroll
      for (int s = 0; s < 8; ++s) {
        insert(s, m1[s]);
        insert(s, m2[s]);
      }
    };
    if (__all_sync(0xffffffffu, whole))
      rank(std::false_type{});
    else
      rank(std::true_type{});
    // Thread 0 reads the stop flag (mapped host memory, a slow read) one segment before it
    // publishes it, so that nobody waits for the read.
    if (tid == 0 && p.stop) {
      if ((n & 15) == 14) stop_seen = *p.stop;
      if ((n & 15) == 15) sStop = stop_seen;
    }
    if constexpr (kBufs == 2) __syncthreads();  // the next segment's copies overwrite this buffer
  }
  cp_async_wait<0>();
  __syncthreads();

  // Merge: 32 entries per site (16 threads x 2), keep the best kTopK. Entry j of site `row` is
  // at j·kTileM + row, so that the merging threads' reads are consecutive.
  TopEntry* M = reinterpret_cast<TopEntry*>(smem);
#pragma unroll
  for (int s = 0; s < 8; ++s) {
    const int row = wm * 64 + 16 * (s >> 1) + 8 * (s & 1) + g;
    const int entry = wn * 8 + tq * 2;
    M[entry * kTileM + row] = TopEntry{b1[s], i1[s]};
    M[(entry + 1) * kTileM + row] = TopEntry{b2[s], i2[s]};
  }
  __syncthreads();
  if (tid < kTileM) {
    TopEntry* m = M + tid;
    TopEntry* out = p.part + (static_cast<size_t>(tile * p.splits + split) * kTileM + tid) * kTopK;
    for (int k = 0; k < kTopK; ++k) {
      int bi = 0;
      for (int j = 1; j < 32; ++j)
        if (m[j * kTileM].cost < m[bi * kTileM].cost) bi = j;
      out[k] = m[bi * kTileM];
      m[bi * kTileM].cost = CUDART_INF_F;
      m[bi * kTileM].index = -1;
    }
  }
#endif
}

// Centred features (times −2) of each slot's site, its extra slots (hi, hi, lo of −2u), its constant
// na; padding slots get zeros and an empty window. The sums are taken by one thread in a fixed
// order so that the ranking, and hence the kept candidates, are the same on every run.
__global__ void query_features(LevelData lv, SearchData sd, const std::int32_t* slot_query, bool half,
                               std::uint32_t* feat, float* na, int4* slot_win) {
#if defined(__CUDA_ARCH__) && __CUDA_ARCH__ >= 800
  __shared__ float a[kMaxPart * 3];
  __shared__ float mean[3];
  const int slot = blockIdx.x, P = lv.patch, r = P / 2, n = P * P, d = 3 * n;
  const int mw = tc_main_words(P, half), ka = tc_ka(P, half);
  std::uint32_t* row = feat + static_cast<size_t>(slot) * ka;
  const int qi = slot_query[slot];
  if (qi < 0) {
    for (int k = threadIdx.x; k < ka; k += blockDim.x) row[k] = 0u;
    if (threadIdx.x == 0) {
      na[slot] = 0.0f;
      slot_win[slot] = make_int4(1, 1, 0, 0);
    }
    return;
  }
  const Query qr = sd.queries[qi];
  const Site& s = qr.site;
  // a' = output − level mean, the same shift as the exemplar's (SSD = ‖a' − b'‖² is unchanged).
  for (int i = threadIdx.x; i < n; i += blockDim.x) {
    const int dy = i / P, dx = i - dy * P;
    const float* o = sd.out + (static_cast<size_t>(s.y - r + dy) * sd.ow + s.x - r + dx) * 3;
    a[3 * i] = o[0] - lv.m0;
    a[3 * i + 1] = o[1] - lv.m1;
    a[3 * i + 2] = o[2] - lv.m2;
  }
  __syncthreads();
  if (threadIdx.x == 0) {
    float s0 = 0.0f, s1 = 0.0f, s2 = 0.0f, sq = 0.0f;
    for (int i = 0; i < n; ++i) {
      const float v0 = a[3 * i], v1 = a[3 * i + 1], v2 = a[3 * i + 2];
      s0 += v0, s1 += v1, s2 += v2;
      sq += v0 * v0 + v1 * v1 + v2 * v2;
    }
    const float inv = 1.0f / static_cast<float>(n);
    mean[0] = s0 * inv, mean[1] = s1 * inv, mean[2] = s2 * inv;
    const float fn = static_cast<float>(n);
    const float cx = s.cx - lv.xc, cy = s.cy - lv.yc;
    na[slot] = sq + sd.omega * (fn * (cx * cx + cy * cy) + s.spread);
    // A carries the −2 of the expansion (exact: a power of two), so the products sum to −2·dot.
    const float u[5] = {-2.0f * fn * mean[0], -2.0f * fn * mean[1], -2.0f * fn * mean[2],
                        -2.0f * sd.omega * fn * cx, -2.0f * sd.omega * fn * cy};
    std::uint32_t* x = row + mw;
    for (int j = 0; j < 5; ++j) {
      const unsigned hi = tf32(u[j]);
      x[j] = hi;
      x[5 + j] = hi;
      x[10 + j] = tf32(u[j] - __uint_as_float(hi));
    }
    x[15] = 0u;
    slot_win[slot] = make_int4(qr.win.x0, qr.win.y0, qr.win.x1, qr.win.y1);
  }
  __syncthreads();
  if (half) {
    // Patch row dy fills halves dy·E .. dy·E + 3P − 1 of E = tc_row_halves(P); the rest are 0.
    const int E = tc_row_halves(P);
    for (int w = threadIdx.x; w < mw; w += blockDim.x) {
      float v[2];
      for (int e = 0; e < 2; ++e) {
        const int h = 2 * w + e, dy = h / E, c = h - dy * E, k = dy * 3 * P + c;
        v[e] = dy < P && c < 3 * P ? -2.0f * (a[k] - mean[k % 3]) : 0.0f;
      }
      const __half2 pair = __floats2half2_rn(half_range(v[0]), half_range(v[1]));  // .x (low half) = v[0]
      row[w] = *reinterpret_cast<const std::uint32_t*>(&pair);
    }
  } else {
    for (int k = threadIdx.x; k < mw; k += blockDim.x)
      row[k] = k < d ? tf32(-2.0f * (a[k] - mean[k % 3])) : 0u;
  }
#endif
}

// The instance of tc_search for a patch size and element type.
void (*tc_kernel(int patch, bool half))(TcArgs) {
  if (patch == kFixedPatch) return half ? tc_search<kFixedPatch, true> : tc_search<kFixedPatch, false>;
  return half ? tc_search<0, true> : tc_search<0, false>;
}

}  // namespace

std::size_t tc_shared_bytes(int patch, bool half) {
  return tc_layout(patch, half).total;
}

bool tc_compiled_for(int cc_major, int cc_minor) {
  cudaFuncAttributes attr{};
  if (cudaFuncGetAttributes(&attr, tc_search<0, false>) != cudaSuccess) {
    cudaGetLastError();
    return false;
  }
  (void)cc_minor;
  // The kernel body exists only in images built for 8.0+; the attributes say which image (or
  // which PTX, when the driver compiled one at load time) the device runs.
  return cc_major >= 8 && attr.binaryVersion >= 80 && attr.ptxVersion >= 80;
}

cudaError_t tc_configure(int patch, bool half, std::size_t limit) {
  // The attribute belongs to the kernel, not to a context: the generic kernel (patches other than
  // kFixedPatch) always gets the largest size it may need within the device's limit, so that
  // contexts with other patch sizes never lower it for each other.
  const std::size_t need = tc_shared_bytes(patch, half);
  const int bytes = static_cast<int>(
      patch == kFixedPatch ? need : std::max(need, std::min(tc_shared_bytes(kMaxTcPatch - 1, half), limit)));
  return cudaFuncSetAttribute(tc_kernel(patch, half), cudaFuncAttributeMaxDynamicSharedMemorySize, bytes);
}

cudaError_t launch_query_features(const LevelData& lv, const SearchData& sd, const std::int32_t* slot_query,
                                  int slots, bool half, std::uint32_t* feat, float* na, int4* slot_win,
                                  cudaStream_t stream) {
  if (slots <= 0) return cudaSuccess;
  query_features<<<slots, 64, 0, stream>>>(lv, sd, slot_query, half, feat, na, slot_win);
  return cudaGetLastError();
}

cudaError_t launch_tc_search(const LevelData& lv, const SearchData& sd, bool half, const std::uint32_t* feat,
                             const float* na, const int4* slot_win, const int4* bbox, int tiles, int splits,
                             TopEntry* part, cudaStream_t stream) {
  if (tiles <= 0) return cudaSuccess;
  TcArgs a{};
  a.feat = feat;
  a.na = na;
  a.slot_win = slot_win;
  a.bbox = bbox;
  a.lv = lv;
  a.counts = sd.counts;
  const float n = static_cast<float>(lv.patch * lv.patch);
  a.omega_n = sd.omega * n;
  a.beta = sd.beta;
  a.splits = splits;
  a.part = part;
  a.stop = sd.stop;
  const dim3 grid(tiles, splits);
  const std::size_t bytes = tc_shared_bytes(lv.patch, half);
  tc_kernel(lv.patch, half)<<<grid, kThreads, bytes, stream>>>(a);
  return cudaGetLastError();
}

}  // namespace retarget_cuda::detail
