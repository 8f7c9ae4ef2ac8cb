// Structure smoothing by relative total variation (Xu, Yan, Xia, Jia, SIGGRAPH Asia 2012), the
// pre-filter of F-MultiOp planning (paper 3.4).
//
// The RTV objective (Xu 2012) is
//   min_S  Σ_p (S_p − I_p)² + λ·( D_x(p) / (L_x(p) + ε) + D_y(p) / (L_y(p) + ε) )
// with the windowed total variation   D_x(p) = Σ_{q∈R(p)} g_{p,q}·|(∂_x S)_q|
// and the windowed inherent variation L_x(p) = |Σ_{q∈R(p)} g_{p,q}·(∂_x S)_q|,
// g a Gaussian of scale σ. Texture has large D but small L (its gradients cancel in the window),
// a real edge has D ≈ L, so the ratio penalises texture far more than structure. Xu et al.
// linearise the regulariser into a reweighted quadratic
//   Σ_q u_{x,q}·w_{x,q}·(∂_x S_q)²,  u_{x,q} = Σ_p g_{p,q} / (L_x(p) + ε),  w_{x,q} = 1 / (|∂_x S_q| + ε_s)
// and alternate: weights from the current S, then the linear system
//   (1 + λ·L_uv) v_S = v_I,   L_uv = C_xᵀ U_x W_x C_x + C_yᵀ U_y W_y C_y,
// where C_x, C_y are forward differences and U, W diagonal. 1 + λ·L_uv is a 5-point, symmetric,
// diagonally dominant M-matrix with unit row sums, so it is SPD and its solution is a convex
// combination of the input: S stays in [0,1].
//
// The weights follow the authors' reference code (tsmooth.m), which the defaults (λ = 0.01, σ = 3,
// ε_s = 0.02, 4 iterations, CG tolerance 0.1) were tuned with, rather than the paper's literal u, w:
//   u_x = 1 / max(|∂_x (G_σ ∗ S)|, ε), ε = 1e-3 (no second Gaussian over 1/(L+ε)),
//   w   = 1 / max(|∇S|, ε_s), one gradient magnitude for both directions,
//   both averaged over the colour channels (joint weights; each channel is then solved with them),
//   λ/2 in the system, and σ halved after every iteration, never below 0.5 px.
// Ours: the Gaussian reflects at the image border where the reference pads with zeros (which
// darkens the border, invents an edge there and protects it from smoothing).
//
// The solver. The reference calls MATLAB's pcg with a modified incomplete Cholesky factor (ichol
// with michol on) and tolerance 0.1 on ||b − A x|| / ||b||. We do the same, with MIC(0) written for
// the 5-point grid: in natural (row-major) order A ≈ M = (D + L) D⁻¹ (D + Lᵀ), L the strictly lower
// part of A (its west and north couplings), D chosen so that M has A's row sums (the fill-in that
// IC(0) drops is lumped onto the diagonal). Because A·1 = 1, M reproduces constants exactly, which
// is what lets the loose tolerance give the right local means: 3-6 CG iterations per solve, and a
// result within about 1/255 (mean) of the exact solution. The factor takes one pass and no fill-in,
// no matrix is assembled (the stencil is two coupling arrays), and the colour channels run as
// lockstep CG solves (their own step sizes, shared weights, factor and passes over memory).
// Eigen's ConjugateGradient + IncompleteCholesky (threshold ICT, AMD ordering, which loses the
// row-sum property) on the same first system of the 500x333 sample needed about 60 iterations per
// channel instead of 4, and its factorization alone took longer than our whole 4-iteration run;
// a diagonal preconditioner needed about 70.
#include "retarget/smoothing.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <memory>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>
#include <sstream>
#include <string>
#include <type_traits>
#include <vector>
#if defined(__linux__)
#include <sys/mman.h>
#endif

#include "band_sums.hpp"
#include "cv_bridge.hpp"
#include "retarget/error.hpp"

namespace retarget {

namespace {

constexpr float kInherentEpsilon = 1e-3f;  // ε of 1/(L + ε), the reference's value
constexpr float kMinSigma = 0.5f;          // σ is halved per iteration down to this (reference)
constexpr int kMaxCgIterations = 100;      // the reference's pcg maxit; a cap, rarely reached
constexpr int kBandRows = 8;               // rows per parallel task: a few tasks per core even at 300 px

template <int C>
using Sums = std::array<double, C>;

// A view of part of the workspace's block.
struct Span {
  float* ptr = nullptr;
  std::size_t size = 0;
  float* data() const { return ptr; }
  float* begin() const { return ptr; }
  float* end() const { return ptr + size; }
};

struct FreeDeleter {
  void operator()(float* p) const { std::free(p); }
};

// Everything one smoothing run needs, allocated once and reused by every iteration and solve
// (fresh buffers per solve cost more in page faults than the arithmetic). Images are planar, one
// plane of width*height floats per colour channel, so that every pass vectorizes.
//
// The 5-point system 1 + λ'·L_uv is kept as couplings, not as a matrix: pixel p and its east
// neighbour are coupled by cx[p], p and its south neighbour by cy[p] (0 on the last column / row).
// Row p of A is a_p·x_p − Σ c·x_neighbour with a_p = 1 + the four couplings of p.
template <int C>
struct Workspace {
  int width = 0;
  int height = 0;
  std::size_t n = 0;
  Span cx, cy;
  Span inv_d;                   // 1/d_p of the MIC(0) factor (D + L) D⁻¹ (D + Lᵀ)
  Span b;                       // the input I, the right-hand side of every solve
  Span s;                       // the current estimate S; each solve overwrites it with the next
  Span r, p, zq;                // CG vectors; p also holds G_σ ∗ S while the weights are computed
  std::vector<float> zero_row;  // stands in for couplings and values outside the image
  // One uninitialised block for all of the above, 2 MiB-aligned and (on Linux) offered to the
  // kernel for transparent huge pages: a 2048-px run touches about 200 MB, and with 4 KiB pages the
  // first-touch page faults cost a large fraction of the arithmetic.
  std::unique_ptr<float[], FreeDeleter> block;

  Workspace(int w, int h) : width(w), height(h), n(static_cast<std::size_t>(w) * h), zero_row(w, 0.0f) {
    constexpr std::size_t kPage = std::size_t{2} << 20;
    const std::size_t floats = n * (3 + 5 * C);
    const std::size_t bytes = (floats * sizeof(float) + kPage - 1) / kPage * kPage;
    block.reset(static_cast<float*>(std::aligned_alloc(kPage, bytes)));
    if (!block)
      throw Error(ErrorKind::bad_input, "smooth_structure: out of memory for a " + std::to_string(w) + "x" +
                                            std::to_string(h) + " image");
#if defined(__linux__) && defined(MADV_HUGEPAGE)
    madvise(block.get(), bytes, MADV_HUGEPAGE);  // a hint; failure only costs speed
#endif
    float* next = block.get();
    for (Span* v : {&cx, &cy, &inv_d}) {
      *v = {next, n};
      next += n;
    }
    for (Span* v : {&b, &s, &r, &p, &zq}) {
      *v = {next, n * C};
      next += n * C;
    }
  }
  float* plane(const Span& v, int c) const {
    return v.data() + c * n;
  }
  const float* row(const Span& v, int y) const {
    return v.data() + static_cast<std::size_t>(y) * width;
  }
  // Couplings with the row above (zeros for row 0).
  const float* cy_above(int y) const {
    return y > 0 ? row(cy, y - 1) : zero_row.data();
  }
};

std::string number(double v) {
  std::ostringstream s;
  s << v;
  return s.str();
}

void validate(const Image& photo, const SmoothingOptions& o) {
  if (photo.empty()) throw Error(ErrorKind::usage, "smooth_structure: the image is empty");
  auto in = [](float v, float lo, float hi) { return std::isfinite(v) && v >= lo && v <= hi; };
  if (!in(o.lambda, 0.0f, 1.0f))
    throw Error(ErrorKind::usage, "smoothing lambda " + number(o.lambda) + " is out of range 0..1");
  if (!in(o.sigma, kMinSigma, 64.0f))
    throw Error(ErrorKind::usage, "smoothing sigma " + number(o.sigma) + " is out of range 0.5..64 px");
  if (!in(o.sharpness, 1e-4f, 1.0f))
    throw Error(ErrorKind::usage,
                "smoothing sharpness " + number(o.sharpness) + " is out of range 0.0001..1");
  if (o.iterations < 0 || o.iterations > 20)
    throw Error(ErrorKind::usage,
                "smoothing iteration count " + std::to_string(o.iterations) + " is out of range 0..20");
  if (!in(o.cg_tolerance, 1e-8f, 0.5f))
    throw Error(ErrorKind::usage,
                "smoothing cg_tolerance " + number(o.cg_tolerance) + " is out of range 1e-08..0.5");
  if (o.max_side != 0 && o.max_side < 16)
    throw Error(ErrorKind::usage, "smoothing max_side " + std::to_string(o.max_side) +
                                      " is out of range: 0 (full size) or >= 16");
}

// Clamps a float image (any channels) to [0,1] in place; `m` may alias an Image.
void clamp_unit(cv::Mat& m) {
  for (int y = 0; y < m.rows; ++y) {
    float* v = m.ptr<float>(y);
    const int n = m.cols * m.channels();
    for (int i = 0; i < n; ++i) v[i] = std::clamp(v[i], 0.0f, 1.0f);
  }
}

// a·b over one row, in eight independent partial sums so that it vectorizes without reassociation
// by the compiler (and gives the same result whatever the thread count).
float dot_row(const float* a, const float* b, int n) {
  float acc[8] = {};
  int i = 0;
  for (; i + 8 <= n; i += 8)
    for (int k = 0; k < 8; ++k) acc[k] += a[i + k] * b[i + k];
  float s = 0.0f;
  for (; i < n; ++i) s += a[i] * b[i];
  for (float v : acc) s += v;
  return s;
}

// Runs body(first_row, last_row) over bands of kBandRows rows in parallel (detail::band_sums).
template <int C, class Body>
Sums<C> parallel_rows(int height, const Body& body) {
  return detail::band_sums<C>(
      static_cast<std::size_t>(height), kBandRows,
      [&](std::size_t y0, std::size_t y1) { return body(static_cast<int>(y0), static_cast<int>(y1)); });
}

// The reweighting step: couplings cx, cy = λ'·u·w from the current estimate ws.s.
template <int C>
void compute_weights(Workspace<C>& ws, float sigma, float sharpness, float lambda_half) {
  const int w = ws.width, h = ws.height;
  // Kernel about 5σ wide like the reference's (odd, at least 3): wide enough for the window of
  // D and L, narrower than OpenCV's 8σ default, which would only cost time.
  const int ksize = std::max(3, static_cast<int>(std::lround(5.0f * sigma)) | 1);
  for (int c = 0; c < C; ++c) {
    const cv::Mat s(h, w, CV_32F, ws.plane(ws.s, c));
    cv::Mat g(h, w, CV_32F, ws.plane(ws.p, c));
    cv::GaussianBlur(s, g, cv::Size(ksize, ksize), sigma, sigma, cv::BORDER_REFLECT_101);
  }
  constexpr float inv_c = 1.0f / C;
  parallel_rows<C>(h, [&](int y0, int y1) {
    std::vector<float> grad(w), inh_x(w), inh_y(w);
    for (int y = y0; y < y1; ++y) {
      const int below = std::min(y + 1, h - 1);  // the last row differences with itself: 0
      std::fill(grad.begin(), grad.end(), 0.0f);
      std::fill(inh_x.begin(), inh_x.end(), 0.0f);
      std::fill(inh_y.begin(), inh_y.end(), 0.0f);
      for (int c = 0; c < C; ++c) {
        const float* sr = ws.plane(ws.s, c) + static_cast<std::size_t>(y) * w;
        const float* sd = ws.plane(ws.s, c) + static_cast<std::size_t>(below) * w;
        const float* gr = ws.plane(ws.p, c) + static_cast<std::size_t>(y) * w;
        const float* gd = ws.plane(ws.p, c) + static_cast<std::size_t>(below) * w;
        for (int x = 0; x + 1 < w; ++x) {
          const float fx = sr[x + 1] - sr[x], fy = sd[x] - sr[x];
          grad[x] += std::sqrt(fx * fx + fy * fy);
          inh_x[x] += std::abs(gr[x + 1] - gr[x]);
          inh_y[x] += std::abs(gd[x] - gr[x]);
        }
        const float fy = sd[w - 1] - sr[w - 1];
        grad[w - 1] += std::abs(fy);
        inh_y[w - 1] += std::abs(gd[w - 1] - gr[w - 1]);
      }
      float* cx = ws.cx.data() + static_cast<std::size_t>(y) * w;
      float* cy = ws.cy.data() + static_cast<std::size_t>(y) * w;
      const float last_row = y == h - 1 ? 0.0f : 1.0f;
      for (int x = 0; x < w; ++x) {
        // w = 1/max(|∇S|, ε_s); u = 1/max(L, ε): flat texture windows (small L) get large weights.
        const float wt = lambda_half / std::max(grad[x] * inv_c, sharpness);
        cx[x] = wt / std::max(inh_x[x] * inv_c, kInherentEpsilon);
        cy[x] = last_row * wt / std::max(inh_y[x] * inv_c, kInherentEpsilon);
      }
      cx[w - 1] = 0.0f;
    }
    return Sums<C>{};
  });
}

// MIC(0): d_p = a_p − cx_w(cx_w + cy_w)/d_w − cy_n(cy_n + cx_n)/d_n, with w = p−1 and n = p−W; the
// cy_w and cx_n products are the dropped fill-in at (p, p−1+W) and (p, p−W+1), kept on the diagonal.
// By induction d_p ≥ 1 + cx_p + cy_p (each subtracted term is at most its coupling), so the
// factorization never breaks down. Sequential by nature; one cheap pass.
template <int C>
void factorize(Workspace<C>& ws) {
  const int w = ws.width, h = ws.height;
  std::vector<double> d_above(w, 1.0), d_row(w, 1.0);
  for (int y = 0; y < h; ++y) {
    const float* cx = ws.row(ws.cx, y);
    const float* cy = ws.row(ws.cy, y);
    const float* cxn = y > 0 ? ws.row(ws.cx, y - 1) : ws.zero_row.data();
    const float* cyn = y > 0 ? ws.row(ws.cy, y - 1) : ws.zero_row.data();
    float* inv_d = ws.inv_d.data() + static_cast<std::size_t>(y) * w;
    double d_west = 1.0, cxw = 0.0, cyw = 0.0;
    for (int x = 0; x < w; ++x) {
      const double a = 1.0 + cx[x] + cy[x] + cxw + cyn[x];
      const double d =
          a - cxw * (cxw + cyw) / d_west - static_cast<double>(cyn[x]) * (cyn[x] + cxn[x]) / d_above[x];
      d_row[x] = d;
      inv_d[x] = static_cast<float>(1.0 / d);
      d_west = d;
      cxw = cx[x];
      cyw = cy[x];
    }
    std::swap(d_row, d_above);
  }
}

// One row of q = A·p for one plane; returns p·q over the row. A·x at p is written as
// x_p + Σ c·(x_p − x_neighbour): no diagonal array, and exact for constants.
float apply_row(const float* pr, const float* pn, const float* ps, const float* cx, const float* cys,
                const float* cyn, int w, float* qr) {
  auto edge = [&](int x) {
    const float v = pr[x];
    float q = v + cys[x] * (v - ps[x]) + cyn[x] * (v - pn[x]);
    if (x + 1 < w) q += cx[x] * (v - pr[x + 1]);
    if (x > 0) q += cx[x - 1] * (v - pr[x - 1]);
    qr[x] = q;
  };
  edge(0);
  for (int x = 1; x + 1 < w; ++x) {
    const float v = pr[x];
    qr[x] = v + cx[x] * (v - pr[x + 1]) + cx[x - 1] * (v - pr[x - 1]) + cys[x] * (v - ps[x]) +
            cyn[x] * (v - pn[x]);
  }
  if (w > 1) edge(w - 1);
  return dot_row(pr, qr, w);
}

// q = A·p for every plane; returns p·q per channel.
template <int C>
Sums<C> apply_matrix(Workspace<C>& ws) {
  const int w = ws.width, h = ws.height;
  return parallel_rows<C>(h, [&](int y0, int y1) {
    Sums<C> dot{};
    for (int c = 0; c < C; ++c) {
      const float* p = ws.plane(ws.p, c);
      float* q = ws.plane(ws.zq, c);
      for (int y = y0; y < y1; ++y) {
        const float* pr = p + static_cast<std::size_t>(y) * w;
        const float* pn = y > 0 ? pr - w : pr;  // multiplied by zero couplings when absent
        const float* ps = y + 1 < h ? pr + w : pr;
        dot[c] += apply_row(pr, pn, ps, ws.row(ws.cx, y), ws.row(ws.cy, y), ws.cy_above(y), w,
                            q + static_cast<std::size_t>(y) * w);
      }
    }
    return dot;
  });
}

// z = M⁻¹·r by the two triangular sweeps (r in ws.r, z into ws.zq); returns r·z per channel.
//   forward  (D + L) u = r:     u_p = (r_p + cy_n·u_n)/d_p + (cx_w/d_p)·u_w
//   backward (D + Lᵀ) z = D u:  z_p = u_p + (cy_p/d_p)·z_s + (cx_p/d_p)·z_e
// r·z is taken in the forward sweep as uᵀ D u (rᵀ (D + Lᵀ)⁻¹ = ((D + L)⁻¹ r)ᵀ = uᵀ), which saves
// reading r again: at 2048 px every pass is bound by memory bandwidth.
// Written so that only the last multiply-add depends on the previous pixel (the recurrence is
// latency-bound), and with the channels' independent recurrences in one loop to overlap them.
// The sweeps are the one sequential part of a CG iteration. Splitting them into horizontal stripes
// factored independently (block Jacobi over MIC blocks) would run them in parallel, but we measured
// it to double the CG iterations at this tolerance even with two stripes: the global MIC factor
// is what carries the long-range smoothing that converges the solve in 4-6 iterations.
template <int C>
Sums<C> precondition(Workspace<C>& ws) {
  const int w = ws.width, h = ws.height;
  Sums<C> dot{};
  const float* zero = ws.zero_row.data();
  std::array<float*, C> z;
  std::array<const float*, C> r;
  for (int c = 0; c < C; ++c) {
    z[c] = ws.plane(ws.zq, c);
    r[c] = ws.plane(ws.r, c);
  }
  for (int y = 0; y < h; ++y) {
    const std::size_t o = static_cast<std::size_t>(y) * w;
    const float* cx = ws.row(ws.cx, y);
    const float* cyn = y > 0 ? ws.row(ws.cy, y - 1) : zero;
    const float* inv_d = ws.row(ws.inv_d, y);
    std::array<const float*, C> zn;
    for (int c = 0; c < C; ++c) zn[c] = y > 0 ? z[c] + o - w : zero;
    std::array<float, C> west{}, acc{};
    float cw = 0.0f;
    for (int x = 0; x < w; ++x) {
      const float id = inv_d[x], gw = cw * id;
      for (int c = 0; c < C; ++c) {
        const float t = r[c][o + x] + cyn[x] * zn[c][x];
        const float u = t * id + gw * west[c];
        acc[c] += u * (t + cw * west[c]);  // u_p·(D u)_p
        z[c][o + x] = u;
        west[c] = u;
      }
      cw = cx[x];
    }
    for (int c = 0; c < C; ++c) dot[c] += acc[c];
  }
  for (int y = h - 1; y >= 0; --y) {
    const std::size_t o = static_cast<std::size_t>(y) * w;
    const float* cx = ws.row(ws.cx, y);
    const float* cy = y + 1 < h ? ws.row(ws.cy, y) : zero;
    const float* inv_d = ws.row(ws.inv_d, y);
    std::array<const float*, C> zs;
    for (int c = 0; c < C; ++c) zs[c] = y + 1 < h ? z[c] + o + w : zero;
    std::array<float, C> east{};
    for (int x = w - 1; x >= 0; --x) {
      const float id = inv_d[x], ge = cx[x] * id, gs = cy[x] * id;
      for (int c = 0; c < C; ++c) {
        const float v = (z[c][o + x] + gs * zs[c][x]) + ge * east[c];
        z[c][o + x] = v;
        east[c] = v;
      }
    }
  }
  return dot;
}

// Preconditioned conjugate gradients on A x = b for the C channels at once, each with its own step
// sizes, from x = 0 as in the reference (x is ws.s). A channel stops when its relative residual
// ||b − A x|| / ||b|| reaches `tolerance` (the recursively updated residual, as MATLAB's pcg and
// Eigen do); the others go on. Checks for cancellation every iteration.
template <int C>
void solve(Workspace<C>& ws, float tolerance, const JobControl& job) {
  const int w = ws.width, h = ws.height;
  std::copy(ws.b.begin(), ws.b.end(), ws.r.begin());
  std::fill(ws.s.begin(), ws.s.end(), 0.0f);
  auto rows = [&](const Span& v, int c, int y) { return ws.plane(v, c) + static_cast<std::size_t>(y) * w; };

  const Sums<C> bb = parallel_rows<C>(h, [&](int y0, int y1) {
    Sums<C> s{};
    for (int c = 0; c < C; ++c)
      for (int y = y0; y < y1; ++y) s[c] += dot_row(rows(ws.b, c, y), rows(ws.b, c, y), w);
    return s;
  });
  std::array<bool, C> active{};
  bool any = false;
  for (int c = 0; c < C; ++c) any |= active[c] = bb[c] > 0.0;  // a black channel is solved by x = 0
  if (!any) return;

  Sums<C> rz = precondition<C>(ws);
  std::copy(ws.zq.begin(), ws.zq.end(), ws.p.begin());
  for (int it = 0; it < kMaxCgIterations; ++it) {
    job.check_cancel();
    const Sums<C> pq = apply_matrix<C>(ws);
    std::array<float, C> alpha{};
    for (int c = 0; c < C; ++c)
      alpha[c] = active[c] && pq[c] > 0.0 ? static_cast<float>(rz[c] / pq[c]) : 0.0f;
    const Sums<C> rr = parallel_rows<C>(h, [&](int y0, int y1) {
      Sums<C> s{};
      for (int c = 0; c < C; ++c) {
        if (!active[c]) continue;  // its rr is not looked at again
        const float a = alpha[c];
        for (int y = y0; y < y1; ++y) {
          float* x = rows(ws.s, c, y);
          float* r = rows(ws.r, c, y);
          const float* p = rows(ws.p, c, y);
          const float* q = rows(ws.zq, c, y);
          for (int i = 0; i < w; ++i) {
            x[i] += a * p[i];
            r[i] -= a * q[i];
          }
          s[c] += dot_row(r, r, w);
        }
      }
      return s;
    });
    any = false;
    for (int c = 0; c < C; ++c) {
      if (active[c] && rr[c] <= static_cast<double>(tolerance) * tolerance * bb[c]) active[c] = false;
      any |= active[c];
    }
    if (!any) return;
    const Sums<C> rz_next = precondition<C>(ws);
    std::array<float, C> beta{};
    for (int c = 0; c < C; ++c) beta[c] = rz[c] > 0.0 ? static_cast<float>(rz_next[c] / rz[c]) : 0.0f;
    rz = rz_next;
    parallel_rows<C>(h, [&](int y0, int y1) {
      for (int c = 0; c < C; ++c) {
        if (!active[c]) continue;
        const float bt = beta[c];
        for (int y = y0; y < y1; ++y) {
          float* p = rows(ws.p, c, y);
          const float* z = rows(ws.zq, c, y);
          for (int i = 0; i < w; ++i) p[i] = z[i] + bt * p[i];
        }
      }
      return Sums<C>{};
    });
  }
}

// The RTV iterations on the input planes ws.b; the result is left in ws.s.
template <int C>
void rtv(Workspace<C>& ws, const SmoothingOptions& o, float sigma, const JobControl& job) {
  std::copy(ws.b.begin(), ws.b.end(), ws.s.begin());
  for (int it = 0; it < o.iterations; ++it) {
    job.check_cancel();
    compute_weights<C>(ws, sigma, o.sharpness, 0.5f * o.lambda);
    job.check_cancel();  // weights and factor each take tens of ms at 2048 px
    factorize<C>(ws);
    solve<C>(ws, o.cg_tolerance, job);
    sigma = std::max(kMinSigma, 0.5f * sigma);
    job.report({"smoothing", 0, it + 1, 0.0, static_cast<double>(it + 1) / o.iterations});
  }
}

void throw_non_finite() {
  throw Error(ErrorKind::bad_input, "smooth_structure: the float image has NaN or infinite samples");
}

// Reads the first C channels of a photo into C planes of floats in [0,1] (float samples clamped).
// Straight from the photo's samples, so that no interleaved float copy is ever made.
template <int C, class T>
void read_planes(const Image& photo, float scale, float* planes) {
  const int w = photo.width(), ch = photo.channels();
  const std::size_t n = static_cast<std::size_t>(w) * photo.height();
  bool finite = true;
  for (int y = 0; y < photo.height(); ++y) {
    const T* src = photo.row<T>(y);
    const std::size_t o = static_cast<std::size_t>(y) * w;
    for (int x = 0; x < w; ++x)
      for (int c = 0; c < C; ++c) {
        const float v = static_cast<float>(src[x * ch + c]) * scale;
        if constexpr (std::is_floating_point_v<T>) finite &= std::isfinite(v);
        planes[c * n + o + x] = std::clamp(v, 0.0f, 1.0f);
      }
  }
  if (!finite) throw_non_finite();
}

template <int C>
void read_planes(const Image& photo, float* planes) {
  switch (photo.type()) {
    case SampleType::u8: read_planes<C, std::uint8_t>(photo, 1.0f / 255, planes); break;
    case SampleType::u16: read_planes<C, std::uint16_t>(photo, 1.0f / 65535, planes); break;
    case SampleType::f32: read_planes<C, float>(photo, 1.0f, planes); break;
  }
}

// The output: C smoothed planes interleaved, clamped to [0,1] (the exact solution is a convex
// combination of the input, an inexact one may overshoot a little), alpha copied from the photo.
template <int C>
Image write_output(const Image& photo, const float* planes) {
  const int w = photo.width(), h = photo.height(), ch = photo.channels();
  const std::size_t n = static_cast<std::size_t>(w) * h;
  Image out(w, h, ch, SampleType::f32);
  for (int y = 0; y < h; ++y) {
    float* dst = out.row<float>(y);
    const std::size_t o = static_cast<std::size_t>(y) * w;
    for (int x = 0; x < w; ++x)
      for (int c = 0; c < C; ++c) dst[x * ch + c] = std::clamp(planes[c * n + o + x], 0.0f, 1.0f);
  }
  if (photo.has_alpha()) {
    const Image alpha = convert(photo, SampleType::f32);
    for (int y = 0; y < h; ++y) {
      float* dst = out.row<float>(y);
      const float* src = alpha.row<float>(y);
      for (int x = 0; x < w; ++x) dst[x * ch + ch - 1] = std::clamp(src[x * ch + ch - 1], 0.0f, 1.0f);
    }
  }
  return out;
}

template <int C>
Image smooth(const Image& photo, const SmoothingOptions& o, const JobControl& job) {
  const int w = photo.width(), h = photo.height(), long_side = std::max(w, h);
  if (o.max_side == 0 || long_side <= o.max_side) {
    Workspace<C> ws(w, h);
    read_planes<C>(photo, ws.b.data());
    rtv<C>(ws, o, o.sigma, job);
    return write_output<C>(photo, ws.s.data());
  }
  // Reduced size: σ is in input pixels, so it shrinks with the image to keep the Gaussian window
  // over the same texture elements.
  const double scale = static_cast<double>(o.max_side) / long_side;
  const int rw = std::max(1, static_cast<int>(std::lround(w * scale)));
  const int rh = std::max(1, static_cast<int>(std::lround(h * scale)));
  if (o.reduced_output) {
    cv::Mat reduced;
    cv::resize(detail::as_mat(photo), reduced, cv::Size(rw, rh), 0, 0, cv::INTER_AREA);
    SmoothingOptions at_size = o;
    at_size.max_side = 0;
    at_size.sigma = std::max(kMinSigma, static_cast<float>(o.sigma * scale));
    return smooth<C>(detail::to_image(reduced), at_size, job);
  }
  const std::size_t n = static_cast<std::size_t>(w) * h;
  std::vector<float> full(n * C);
  read_planes<C>(photo, full.data());
  Workspace<C> ws(rw, rh);
  for (int c = 0; c < C; ++c) {
    cv::Mat reduced(rh, rw, CV_32F, ws.plane(ws.b, c));
    cv::resize(cv::Mat(h, w, CV_32F, full.data() + c * n), reduced, reduced.size(), 0, 0, cv::INTER_AREA);
  }
  rtv<C>(ws, o, std::max(kMinSigma, static_cast<float>(o.sigma * scale)), job);
  for (int c = 0; c < C; ++c) {
    cv::Mat up(h, w, CV_32F, full.data() + c * n);
    cv::resize(cv::Mat(rh, rw, CV_32F, ws.plane(ws.s, c)), up, up.size(), 0, 0, cv::INTER_LINEAR);
  }
  return write_output<C>(photo, full.data());
}

}  // namespace

Image smooth_structure(const Image& photo, const SmoothingOptions& options, const JobControl& job) {
  validate(photo, options);
  job.check_cancel();
  if (options.iterations == 0) {
    Image unit = convert(photo, SampleType::f32);
    cv::Mat m = detail::as_mat(unit);
    if (photo.type() == SampleType::f32 && !cv::checkRange(m)) throw_non_finite();
    clamp_unit(m);
    return unit;
  }
  // Colour channels (grey or RGB) are smoothed together; alpha is carried over as it is.
  return photo.channels() >= 3 ? smooth<3>(photo, options, job) : smooth<1>(photo, options, job);
}

}  // namespace retarget
