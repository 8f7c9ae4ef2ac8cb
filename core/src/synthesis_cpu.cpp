// The CPU reference backend of the synthesis: the exact brute-force nearest-neighbour search of
// the M-step (Eq. 3 over the whole search window) and the weighted E-step average, on
// std::threads.
//
// Exact, yet far from visiting every candidate in full. For one site the search keeps the best
// cost found so far and skips every candidate whose *lower bound* already exceeds it:
//  1. the spatial term needs no pixels (PatchSite's closed form), and μ >= 1, so rows and then
//     x-ranges of the window that lie too far from the site's BackwardMap coordinate are skipped
//     in O(1);
//  2. the colour SSD ‖a − b‖² is bounded below by ‖Uᵀ(a − b)‖² + (‖r_a‖ − ‖r_b‖)², U an
//     orthonormal basis of the dominant kDims-dimensional principal subspace of the level's
//     exemplar patches and r the part of a (centred) patch outside it (Pythagoras and the
//     triangle inequality), computed for all candidates of a row in one vectorizable pass from
//     per-candidate tables built once per level;
//  3. the remaining candidates (typically 1-5 %) get the SSD row by row, stopping as soon as the
//     partial sum exceeds what the best allows.
// Measured on 500-px photos this visits ~6 % of the window in step 2 and evaluates ~2 % of those
// in step 3 during a first full search; high-entropy textures (random coloured texels) need ~3x
// more.
// Every bound is loosened by a margin larger than its float rounding error, so no candidate whose
// exactly computed cost could win is ever skipped. The winner is the smallest (cost, index) pair,
// which makes the result independent of the visiting order and of the thread count.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include "retarget/error.hpp"
#include "retarget/synthesis.hpp"
#include "synthesis_internal.hpp"

namespace retarget {

namespace {

constexpr int kDims = 4;           // principal directions in the bound (measured: 4 beats 2, 3, 6, 8 and 12)
constexpr int kPcaSamples = 2048;  // patches sampled to estimate them (a few ms)
constexpr int kSubspaceIterations = 30;
constexpr float kInf = std::numeric_limits<float>::infinity();

// Σ a[i]·b[i] over n floats (n a multiple of 4) in four fixed lanes: vectorizes without
// -ffast-math and sums in the same order on every machine.
inline float dot4(const float* a, const float* b, int n) {
  float acc[4] = {0.0f, 0.0f, 0.0f, 0.0f};
  for (int i = 0; i < n; i += 4)
    for (int l = 0; l < 4; ++l) acc[l] += a[i + l] * b[i + l];
  return (acc[0] + acc[1]) + (acc[2] + acc[3]);
}

template <class T>
const T* view_row(const ImageView& v, int y) {
  return reinterpret_cast<const T*>(static_cast<const std::byte*>(v.data) +
                                    static_cast<std::size_t>(y) * v.stride);
}
template <class T>
T* view_row_mut(const ImageView& v, int y) {
  return reinterpret_cast<T*>(static_cast<std::byte*>(v.data) + static_cast<std::size_t>(y) * v.stride);
}

void check_rgb_f32(const ImageView& v, const char* what) {
  if (!v.data || v.channels != 3 || v.type != SampleType::f32 || v.width <= 0 || v.height <= 0)
    throw Error(ErrorKind::usage,
                std::string("cpu synthesis backend: ") + what + " must be a non-empty RGB f32 view");
}

// A grow-only buffer whose new memory is left untouched: callers fill it in chunks that notice
// cancellation (first-touch page faults of a large buffer can take longer than the 100 ms a stop
// request may wait), and later levels and runs reuse it.
template <class T>
class Buffer {
 public:
  T* reserve(std::size_t n) {
    if (n > size_) {
      data_.reset();
      data_.reset(new T[n]);
      size_ = n;
    }
    return data_.get();
  }
  T* data() { return data_.get(); }
  const T* data() const { return data_.get(); }
  void release() {
    data_.reset();
    size_ = 0;
  }

 private:
  std::unique_ptr<T[]> data_;
  std::size_t size_ = 0;
};

struct Best {
  float cost = kInf;
  std::int32_t index = -1;
};

// Per-thread buffers of the search.
struct Scratch {
  std::vector<float> feat;   // the site's output part as RGBX rows
  std::vector<float> bound;  // lower bounds of one window row
};

class CpuBackend final : public SynthesisBackend {
 public:
  explicit CpuBackend(int threads)
      : threads_(threads > 0 ? threads : std::max(1u, std::thread::hardware_concurrency())) {}

  const char* name() const override { return "cpu"; }

  void begin_level(const ExemplarLevel& ex, const JobControl& job) override;
  void nearest_neighbours(const SearchRequest& rq, std::span<Match> matches, const JobControl& job) override;
  void vote(const VoteRequest& rq, const JobControl& job) override;

 private:
  // Context of one nearest_neighbours call shared by its threads (read-only).
  struct Query {
    const SearchRequest* rq;
    float eps;      // error bound of one projection difference
    float res_eps;  // error bound of one residual-norm difference
  };

  void project(const float* rows, std::size_t row_stride, float* out) const;
  Match search(const Query& qc, std::size_t site, Scratch& sc, const JobControl& job) const;
  float residual(const float* rows, std::size_t row_stride) const;
  void prepare_tables(const SearchRequest& rq, const JobControl& job);
  // Fills the RGBX tiles in `mark` (one byte per tile, set = wanted) that are not filled yet.
  void fill_rgbx(std::vector<std::uint8_t>& mark, const JobControl& job);
  // Marks the RGBX tiles a patch centred in tile (tx, ty) reads: the tile and its neighbours.
  void mark_around(int tx, int ty, std::vector<std::uint8_t>& mark) const;

  int threads_;
  int ew_ = 0, eh_ = 0, patch_ = 0, r_ = 0;
  ImageView colour_;   // the level's exemplar (valid until the next begin_level)
  Buffer<float> ex4_;  // exemplar as RGBX (X = 0): one 4-lane vector per pixel, filled
                       // per tile of kTile x kTile pixels when first read (rgbx_ready_)
  std::vector<std::uint8_t> rgbx_ready_;
  Buffer<std::uint8_t> valid_;  // candidate centres
  std::vector<float> xs_, ys_;  // normalized coordinate of each exemplar column / row
  int dims_ = 0;                // principal components in use (0 for tiny exemplars)
  std::vector<float> basis_;    // dims_ rows over the RGBX patch layout (X weights 0)
  Buffer<float> proj_;          // dims_ planes of ew_*eh_: projections of full patches (only
                                // the centres where a whole patch fits are written)
  Buffer<float> residual_;      // per centre: ‖(I − UUᵀ)(patch − mean)‖, the part the basis misses
  // proj_ and residual_ are filled in tiles of kTile x kTile centres when a search window first
  // reaches them: a refinement level's local windows (and the merge's thin band) reach a small
  // part of a large exemplar, whose whole tables cost seconds at 24 MP.
  static constexpr int kTile = 32;
  int tiles_x_ = 0, tiles_y_ = 0;
  std::vector<std::uint8_t> tile_ready_;
  std::vector<double> basis_d_, mean_d_;  // the orthonormal basis U and sample mean, RGB layout
  float ex_max_ = 1.0f;                   // largest |value| in the exemplar
  bool ready_ = false;
};

// Projections of the patch whose rows start at rows, rows + row_stride, ... (RGBX, patch_ pixels).
void CpuBackend::project(const float* rows, std::size_t row_stride, float* out) const {
  const int len = 4 * patch_;
  for (int j = 0; j < dims_; ++j) {
    float s = 0.0f;
    const float* b = basis_.data() + static_cast<std::size_t>(j) * patch_ * len;
    for (int dy = 0; dy < patch_; ++dy) s += dot4(b + dy * len, rows + dy * row_stride, len);
    out[j] = s;
  }
}

// ‖(I − UUᵀ)(patch − mean)‖ in double for the patch at rows, rows + row_stride, ... (RGBX): with
// the projections it bounds the SSD from below (see search()).
float CpuBackend::residual(const float* rows, std::size_t row_stride) const {
  const int d3 = 3 * patch_ * patch_;
  double centred[3 * 15 * 15];
  for (int dy = 0, i = 0; dy < patch_; ++dy)
    for (int dx = 0; dx < patch_; ++dx)
      for (int k = 0; k < 3; ++k, ++i) centred[i] = rows[dy * row_stride + 4 * dx + k] - mean_d_[i];
  // Four partial sums per dot product: one serial chain of d3 dependent additions was the
  // exemplar set-up's bottleneck at 2048 px; the reordering is far inside res_eps.
  auto dot = [&](const double* u) {
    double s[4] = {0, 0, 0, 0};
    int i = 0;
    for (; i + 4 <= d3; i += 4)
      for (int l = 0; l < 4; ++l) s[l] += u[i + l] * centred[i + l];
    for (; i < d3; ++i) s[0] += u[i] * centred[i];
    return (s[0] + s[1]) + (s[2] + s[3]);
  };
  double norm2 = dot(centred);
  for (int j = 0; j < dims_; ++j) {
    const double p = dot(basis_d_.data() + static_cast<std::size_t>(j) * d3);
    norm2 -= p * p;
  }
  return static_cast<float>(std::sqrt(std::max(norm2, 0.0)));
}

void CpuBackend::begin_level(const ExemplarLevel& ex, const JobControl& job) {
  check_rgb_f32(ex.colour, "exemplar");
  if (ex.patch_size < 1 || ex.patch_size % 2 == 0 || ex.patch_size > ex.colour.width ||
      ex.patch_size > ex.colour.height)
    throw Error(ErrorKind::usage, "cpu synthesis backend: patch size " + std::to_string(ex.patch_size) +
                                      " must be odd and fit the exemplar");
  if (ex.candidates.channels != 1 || ex.candidates.type != SampleType::u8 ||
      ex.candidates.width != ex.colour.width || ex.candidates.height != ex.colour.height)
    throw Error(ErrorKind::usage,
                "cpu synthesis backend: candidate mask must be 1-channel u8 of the exemplar size");
  ready_ = false;
  ew_ = ex.colour.width;
  eh_ = ex.colour.height;
  patch_ = ex.patch_size;
  r_ = patch_ / 2;
  const std::size_t npix = static_cast<std::size_t>(ew_) * eh_;
  colour_ = ex.colour;
  // The RGBX copy starts untouched, as the tables below: a refinement level's windows and the
  // merge's band read a small part of a large exemplar (the whole copy is 384 MB at 24 MP).
  ex4_.release();
  ex4_.reserve(npix * 4);
  tiles_x_ = (ew_ + kTile - 1) / kTile;
  tiles_y_ = (eh_ + kTile - 1) / kTile;
  rgbx_ready_.assign(static_cast<std::size_t>(tiles_x_) * tiles_y_, 0);
  std::uint8_t* valid = valid_.reserve(npix);
  std::vector<float> row_max(static_cast<std::size_t>(eh_), 0.0f);
  detail::parallel_chunks(eh_, 8, threads_, job, [&](int y0, int y1) {
    for (int y = y0; y < y1; ++y) {
      const float* s = view_row<float>(ex.colour, y);
      const std::uint8_t* m = view_row<std::uint8_t>(ex.candidates, y);
      float largest = 1.0f;
      for (int x = 0; x < ew_; ++x) {
        for (int k = 0; k < 3; ++k) largest = std::max(largest, std::abs(s[3 * x + k]));
        valid[static_cast<std::size_t>(y) * ew_ + x] = m[x] != 0;
      }
      row_max[static_cast<std::size_t>(y)] = largest;
    }
  });
  ex_max_ = *std::max_element(row_max.begin(), row_max.end());
  xs_.resize(ew_);
  ys_.resize(eh_);
  for (int x = 0; x < ew_; ++x) xs_[x] = ex.origin_x + static_cast<float>(x) * ex.step_x;
  for (int y = 0; y < eh_; ++y) ys_[y] = ex.origin_y + static_cast<float>(y) * ex.step_y;

  // An orthonormal basis of the dominant principal subspace of a regular sample of full patches:
  // the bound needs only orthonormality (and only the subspace, not the individual components);
  // the dominant subspace makes it tight. Covariance and subspace iteration in double, in small
  // steps that notice cancellation (an eigen-solver call would not, for 15x15 patches).
  const int fw = ew_ - 2 * r_, fh = eh_ - 2 * r_;
  const int step =
      std::max(1, static_cast<int>(std::ceil(std::sqrt(static_cast<double>(fw) * fh / kPcaSamples))));
  const int sw = (fw + step - 1) / step, sh = (fh + step - 1) / step;
  const int d3 = 3 * patch_ * patch_;
  const int samples = sw * sh;
  dims_ = std::min(kDims, samples - 1);
  basis_.clear();
  if (dims_ <= 0) {  // a tiny exemplar: no tables, the whole copy at once
    dims_ = 0;
    std::vector<std::uint8_t> all(rgbx_ready_.size(), 1);
    fill_rgbx(all, job);
    ready_ = true;
    return;
  }
  std::vector<double> data(static_cast<std::size_t>(samples) * d3), mean(d3, 0.0);
  for (int sy = 0; sy < sh; ++sy)
    for (int sx = 0; sx < sw; ++sx) {
      double* row = data.data() + static_cast<std::size_t>(sy * sw + sx) * d3;
      const int cx = r_ + sx * step, cy = r_ + sy * step;
      for (int dy = -r_; dy <= r_; ++dy)
        for (int dx = -r_; dx <= r_; ++dx)
          for (int k = 0; k < 3; ++k) *row++ = view_row<float>(ex.colour, cy + dy)[3 * (cx + dx) + k];
    }
  for (int i = 0; i < samples; ++i)
    for (int k = 0; k < d3; ++k) mean[k] += data[static_cast<std::size_t>(i) * d3 + k] / samples;
  std::vector<double> cov(static_cast<std::size_t>(d3) * d3, 0.0);  // upper triangle, then mirrored
  for (int i = 0; i < samples; ++i) {
    if ((i & 63) == 0) job.check_cancel();
    double* x = data.data() + static_cast<std::size_t>(i) * d3;
    for (int k = 0; k < d3; ++k) x[k] -= mean[k];
    for (int a = 0; a < d3; ++a) {
      const double xa = x[a];
      double* c = cov.data() + static_cast<std::size_t>(a) * d3;
      for (int b = a; b < d3; ++b) c[b] += xa * x[b];
    }
  }
  for (int a = 0; a < d3; ++a)
    for (int b = 0; b < a; ++b)
      cov[static_cast<std::size_t>(a) * d3 + b] = cov[static_cast<std::size_t>(b) * d3 + a];
  // Subspace iteration Q <- orth(C·Q) from a fixed start (deterministic); modified Gram-Schmidt.
  std::vector<double> q(static_cast<std::size_t>(dims_) * d3), y(q.size());
  for (int j = 0; j < dims_; ++j)
    for (int k = 0; k < d3; ++k)
      q[static_cast<std::size_t>(j) * d3 + k] = std::cos(0.37 * (j + 1) * (k + 1)) + (j == 0);
  // Modified Gram-Schmidt, twice over ("twice is enough" for orthogonality to working precision).
  // A vector that (nearly) lies in the span of the earlier ones, as in a flat or few-coloured
  // exemplar, is replaced by a fixed other one: any orthonormal basis keeps the bound valid.
  int salt = 0;
  auto orthonormalize = [&](std::vector<double>& v) {
    for (int j = 0; j < dims_; ++j) {
      double* vj = v.data() + static_cast<std::size_t>(j) * d3;
      double before = 0;
      for (int k = 0; k < d3; ++k) before += vj[k] * vj[k];
      for (int pass = 0; pass < 2; ++pass)
        for (int i = 0; i < j; ++i) {
          const double* vi = v.data() + static_cast<std::size_t>(i) * d3;
          double dot = 0;
          for (int k = 0; k < d3; ++k) dot += vi[k] * vj[k];
          for (int k = 0; k < d3; ++k) vj[k] -= dot * vi[k];
        }
      double norm = 0;
      for (int k = 0; k < d3; ++k) norm += vj[k] * vj[k];
      if (!(norm > 1e-16 * before) || norm == 0.0) {
        ++salt;
        for (int k = 0; k < d3; ++k) vj[k] = std::cos((1.3 + 0.1 * salt) * (j + 2) * (k + 1));
        --j;
        continue;
      }
      norm = std::sqrt(norm);
      for (int k = 0; k < d3; ++k) vj[k] /= norm;
    }
  };
  orthonormalize(q);
  for (int it = 0; it < kSubspaceIterations; ++it) {
    job.check_cancel();
    for (int j = 0; j < dims_; ++j) {
      const double* qj = q.data() + static_cast<std::size_t>(j) * d3;
      double* yj = y.data() + static_cast<std::size_t>(j) * d3;
      for (int a = 0; a < d3; ++a) {
        const double* c = cov.data() + static_cast<std::size_t>(a) * d3;
        double sum = 0;
        for (int b = 0; b < d3; ++b) sum += c[b] * qj[b];
        yj[a] = sum;
      }
    }
    orthonormalize(y);
    q.swap(y);
  }
  basis_d_ = q;
  mean_d_ = mean;
  basis_.assign(static_cast<std::size_t>(dims_) * patch_ * patch_ * 4, 0.0f);
  for (int j = 0; j < dims_; ++j) {
    const double* e = q.data() + static_cast<std::size_t>(j) * d3;
    float* b = basis_.data() + static_cast<std::size_t>(j) * patch_ * patch_ * 4;
    for (int p = 0; p < patch_ * patch_; ++p)
      for (int k = 0; k < 3; ++k) b[4 * p + k] = static_cast<float>(e[3 * p + k]);
  }
  // Fresh (untouched) memory every level: only the tiles a search reaches become resident, not
  // every tile an earlier level or run reached (the merge's band after a synthesis of the T-region).
  proj_.release();
  residual_.release();
  proj_.reserve(static_cast<std::size_t>(dims_) * npix);
  residual_.reserve(npix);
  tile_ready_.assign(static_cast<std::size_t>(tiles_x_) * tiles_y_, 0);
  ready_ = true;
}

void CpuBackend::mark_around(int tx, int ty, std::vector<std::uint8_t>& mark) const {
  // A patch reaches r_ < kTile pixels beyond its centre's tile.
  for (int y = std::max(0, ty - 1); y <= std::min(tiles_y_ - 1, ty + 1); ++y)
    for (int x = std::max(0, tx - 1); x <= std::min(tiles_x_ - 1, tx + 1); ++x)
      mark[static_cast<std::size_t>(y) * tiles_x_ + x] = 1;
}

void CpuBackend::fill_rgbx(std::vector<std::uint8_t>& mark, const JobControl& job) {
  std::vector<int> todo;
  for (std::size_t t = 0; t < mark.size(); ++t)
    if (mark[t] && !rgbx_ready_[t]) todo.push_back(static_cast<int>(t));
  float* ex4 = ex4_.data();
  detail::parallel_chunks(static_cast<int>(todo.size()), 4, threads_, job, [&](int t0, int t1) {
    for (int t = t0; t < t1; ++t) {
      const int x0 = todo[t] % tiles_x_ * kTile, y0 = todo[t] / tiles_x_ * kTile;
      const int x1 = std::min(ew_, x0 + kTile), y1 = std::min(eh_, y0 + kTile);
      for (int y = y0; y < y1; ++y) {
        const float* s = view_row<float>(colour_, y);
        float* d = ex4 + 4 * (static_cast<std::size_t>(y) * ew_);
        for (int x = x0; x < x1; ++x) {
          for (int k = 0; k < 3; ++k) d[4 * x + k] = s[3 * x + k];
          d[4 * x + 3] = 0.0f;
        }
      }
      rgbx_ready_[static_cast<std::size_t>(todo[t])] = 1;  // one thread per tile: a byte of its own
    }
  });
}

void CpuBackend::prepare_tables(const SearchRequest& rq, const JobControl& job) {
  if (dims_ == 0) return;
  // The tiles that some window reaches, by a 2-D difference array over the tile grid: a window
  // covers a rectangle of tiles, and whole-exemplar windows would otherwise cost sites x tiles.
  const int tx = tiles_x_, ty = tiles_y_;
  std::vector<std::int32_t> wanted(static_cast<std::size_t>(tx + 1) * (ty + 1), 0);
  for (const SearchWindow& w : rq.windows) {
    const int a = w.x0 / kTile, b = w.x1 / kTile + 1, c = w.y0 / kTile, d = w.y1 / kTile + 1;
    wanted[static_cast<std::size_t>(c) * (tx + 1) + a] += 1;
    wanted[static_cast<std::size_t>(c) * (tx + 1) + b] -= 1;
    wanted[static_cast<std::size_t>(d) * (tx + 1) + a] -= 1;
    wanted[static_cast<std::size_t>(d) * (tx + 1) + b] += 1;
  }
  std::vector<int> todo;
  for (int y = 0; y <= ty; ++y)
    for (int x = 0; x <= tx; ++x) {
      std::int32_t& v = wanted[static_cast<std::size_t>(y) * (tx + 1) + x];
      if (x > 0) v += wanted[static_cast<std::size_t>(y) * (tx + 1) + x - 1];
      if (y > 0) v += wanted[static_cast<std::size_t>(y - 1) * (tx + 1) + x];
      if (x > 0 && y > 0) v -= wanted[static_cast<std::size_t>(y - 1) * (tx + 1) + x - 1];
      if (x < tx && y < ty && v > 0 && !tile_ready_[static_cast<std::size_t>(y) * tx + x])
        todo.push_back(y * tx + x);
    }
  // The RGBX pixels the new tables and every candidate of the windows read (a window's tiles
  // all get tables, so all are marked here the first time).
  std::vector<std::uint8_t> rgbx(rgbx_ready_.size(), 0);
  for (int t : todo) mark_around(t % tx, t / tx, rgbx);
  fill_rgbx(rgbx, job);
  const std::size_t npix = static_cast<std::size_t>(ew_) * eh_;
  const float* ex4 = ex4_.data();
  float* proj = proj_.data();
  float* res = residual_.data();
  detail::parallel_chunks(static_cast<int>(todo.size()), 1, threads_, job, [&](int t0, int t1) {
    float out[kDims];
    for (int t = t0; t < t1; ++t) {
      const int x0 = std::max(r_, todo[t] % tx * kTile), y0 = std::max(r_, todo[t] / tx * kTile);
      const int x1 = std::min(ew_ - r_, (todo[t] % tx + 1) * kTile),
                y1 = std::min(eh_ - r_, (todo[t] / tx + 1) * kTile);
      for (int y = y0; y < y1; ++y)
        for (int x = x0; x < x1; ++x) {
          const float* rows = ex4 + 4 * (static_cast<std::size_t>(y - r_) * ew_ + x - r_);
          project(rows, 4 * static_cast<std::size_t>(ew_), out);
          for (int j = 0; j < dims_; ++j) proj[j * npix + static_cast<std::size_t>(y) * ew_ + x] = out[j];
          res[static_cast<std::size_t>(y) * ew_ + x] = residual(rows, 4 * static_cast<std::size_t>(ew_));
        }
      tile_ready_[static_cast<std::size_t>(todo[t])] = 1;  // one thread per tile: a byte of its own
    }
  });
}

Match CpuBackend::search(const Query& qc, std::size_t site, Scratch& sc, const JobControl& job) const {
  const SearchRequest& rq = *qc.rq;
  const PatchSite& s = rq.sites[site];
  const SearchWindow& win = rq.windows[site];
  const std::int32_t prev = rq.previous[site];
  const float omega = rq.omega, beta = rq.beta;
  const int cols = s.x1 - s.x0 + 1, rows = s.y1 - s.y0 + 1;
  const float n = static_cast<float>(cols * rows);
  const std::size_t npix = static_cast<std::size_t>(ew_) * eh_;
  const float* ex4 = ex4_.data();
  const std::uint8_t* valid_all = valid_.data();

  // The output part as RGBX rows, the layout of ex4_.
  sc.feat.assign(static_cast<std::size_t>(rows) * cols * 4, 0.0f);
  for (int dy = 0; dy < rows; ++dy) {
    const float* o = view_row<float>(rq.output, s.y + s.y0 + dy) + 3 * (s.x + s.x0);
    float* f = sc.feat.data() + static_cast<std::size_t>(dy) * cols * 4;
    for (int c = 0; c < cols; ++c)
      for (int k = 0; k < 3; ++k) f[4 * c + k] = o[3 * c + k];
  }
  const bool use_pca = dims_ > 0 && cols == patch_ && rows == patch_;
  float a[kDims] = {};
  float a_residual = 0.0f;
  if (use_pca) {
    project(sc.feat.data(), 4 * static_cast<std::size_t>(patch_), a);
    a_residual = residual(sc.feat.data(), 4 * static_cast<std::size_t>(patch_));
  }

  Best best;
  const int len = 4 * cols;
  // The exact cost of the candidate centred at (qx, qy), unless it cannot beat `best`.
  auto consider = [&](int qx, int qy) {
    const std::int32_t q = qy * ew_ + qx;
    const float mu = 1.0f + beta * static_cast<float>(std::max(rq.counts[q] - (q == prev ? 1 : 0), 0));
    const float base = omega * detail::spatial_term(s, xs_[qx], ys_[qy]);
    float limit = kInf;
    if (best.cost < kInf) {
      const float allowed = best.cost / mu;
      limit = allowed - base + 1e-5f * allowed;
      if (limit < 0.0f) return;
    }
    float acc[4] = {0.0f, 0.0f, 0.0f, 0.0f};
    const float* e = ex4 + 4 * (static_cast<std::size_t>(qy + s.y0) * ew_ + qx + s.x0);
    const float* f = sc.feat.data();
    float ssd = 0.0f;
    for (int dy = 0; dy < rows; ++dy, e += 4 * static_cast<std::size_t>(ew_), f += len) {
      for (int i = 0; i < len; i += 4)
        for (int l = 0; l < 4; ++l) {
          const float d = f[i + l] - e[i + l];
          acc[l] += d * d;
        }
      ssd = (acc[0] + acc[1]) + (acc[2] + acc[3]);
      if (ssd > limit) return;
    }
    const float cost = mu * (ssd + base);
    if (cost < best.cost || (cost == best.cost && q < best.index)) best = {cost, q};
  };

  auto in_window = [&](int x, int y) { return x >= win.x0 && x <= win.x1 && y >= win.y0 && y <= win.y1; };
  // Seeds that make the bounds tight from the start: the previous match (always allowed: it keeps
  // the M-step from raising the energy) and the candidate at the site's BackwardMap coordinate.
  if (prev >= 0 && in_window(prev % ew_, prev / ew_)) consider(prev % ew_, prev / ew_);
  const float ox = xs_[0], oy = ys_[0];
  const float sxs = ew_ > 1 ? xs_[1] - xs_[0] : 1.0f, sys = eh_ > 1 ? ys_[1] - ys_[0] : 1.0f;
  const int seed_x = static_cast<int>(std::clamp<double>(std::round((s.cx - ox) / sxs), win.x0, win.x1));
  const int centre_row = static_cast<int>(std::clamp<double>(std::round((s.cy - oy) / sys), win.y0, win.y1));
  if (valid_all[static_cast<std::size_t>(centre_row) * ew_ + seed_x]) consider(seed_x, centre_row);

  sc.bound.resize(static_cast<std::size_t>(win.x1 - win.x0 + 1));
  // Visits one window row; returns false when this row, and so every row farther from the site's
  // coordinate, is out of reach of the spatial bound alone.
  auto scan_row = [&](int qy, bool any_candidate) {
    const float dyc = ys_[qy] - s.cy;
    const float row_term = n * (dyc * dyc) + s.spread;
    int xa = win.x0, xb = win.x1;
    if (omega > 0.0f && best.cost < kInf) {
      const float reach = best.cost * (1.0f + 1e-4f);
      if (omega * row_term * (1.0f - 1e-5f) > reach) return false;
      // n·dx² <= reach/ω − row_term bounds the columns (a pixel of slack each side).
      const double rho =
          std::sqrt(std::max(0.0, (static_cast<double>(reach) / omega - row_term) / n)) * (1 + 1e-4);
      const double lo = std::floor((s.cx - rho - ox) / sxs) - 1, hi = std::ceil((s.cx + rho - ox) / sxs) + 1;
      xa = static_cast<int>(std::max<double>(win.x0, lo));
      xb = static_cast<int>(std::min<double>(win.x1, hi));
    }
    if (xa > xb) return true;
    float* bound = sc.bound.data();
    const int m = xb - xa + 1;
    const float* xs = xs_.data() + xa;
    const float w_s = omega * (1.0f - 1e-5f);
    for (int i = 0; i < m; ++i) {
      const float dx = xs[i] - s.cx;
      bound[i] = w_s * (n * (dx * dx) + row_term);
    }
    if (use_pca) {
      // A computed difference d is within eps of the exact one, so the exact square is at least
      // max(0, |d| − eps)² >= |d|·(|d| − 2·eps); the latter needs no branch and vectorizes.
      const float two_eps = 2.0f * qc.eps;
      for (int j = 0; j < dims_; ++j) {
        const float* p = proj_.data() + j * npix + static_cast<std::size_t>(qy) * ew_ + xa;
        const float aj = a[j];
        for (int i = 0; i < m; ++i) {
          const float d = std::abs(p[i] - aj);
          bound[i] += (1.0f - 1e-4f) * (d * (d - two_eps));
        }
      }
      // What the basis misses: ‖(I−UUᵀ)(a−b)‖ >= |‖r_a‖ − ‖r_b‖| (triangle inequality), and the
      // two squares add up exactly (Pythagoras). The norms come from double arithmetic.
      const float* rb = residual_.data() + static_cast<std::size_t>(qy) * ew_ + xa;
      const float two_res_eps = 2.0f * qc.res_eps;
      for (int i = 0; i < m; ++i) {
        const float d = std::abs(rb[i] - a_residual);
        bound[i] += (1.0f - 1e-4f) * (d * (d - two_res_eps));
      }
    }
    // μ from the counts here rather than from a table of the whole exemplar: the M-step searches
    // in many groups, and a refinement level's windows reach a small part of a large exemplar.
    const std::int32_t* count = rq.counts.data() + static_cast<std::size_t>(qy) * ew_ + xa;
    const std::uint8_t* valid = valid_all + static_cast<std::size_t>(qy) * ew_ + xa;
    for (int i = 0; i < m; ++i)
      if ((1.0f + beta * static_cast<float>(count[i])) * bound[i] <= best.cost && (any_candidate || valid[i]))
        consider(xa + i, qy);
    return true;
  };

  for (int pass = 0; pass < 2; ++pass) {
    const bool any_candidate = pass == 1;  // the fallback when the window holds no valid one
    if (any_candidate && best.index >= 0) break;
    int visited = 0;
    for (int qy = centre_row; qy <= win.y1; ++qy) {
      if ((++visited & 15) == 0 && job.stop_requested()) return {};
      if (!scan_row(qy, any_candidate)) break;
    }
    for (int qy = centre_row - 1; qy >= win.y0; --qy) {
      if ((++visited & 15) == 0 && job.stop_requested()) return {};
      if (!scan_row(qy, any_candidate)) break;
    }
  }
  return {best.index, best.cost};
}

void CpuBackend::nearest_neighbours(const SearchRequest& rq, std::span<Match> matches,
                                    const JobControl& job) {
  if (!ready_) throw Error(ErrorKind::usage, "cpu synthesis backend: nearest_neighbours before begin_level");
  check_rgb_f32(rq.output, "output");
  const std::size_t ns = rq.sites.size();
  if (rq.windows.size() != ns || rq.previous.size() != ns || matches.size() != ns ||
      rq.counts.size() != static_cast<std::size_t>(ew_) * eh_)
    throw Error(ErrorKind::usage, "cpu synthesis backend: search buffers disagree in size");
  for (std::size_t i = 0; i < ns; ++i) {
    const PatchSite& s = rq.sites[i];
    const SearchWindow& w = rq.windows[i];
    if (s.x + s.x0 < 0 || s.x + s.x1 >= rq.output.width || s.y + s.y0 < 0 || s.y + s.y1 >= rq.output.height ||
        w.x0 > w.x1 || w.y0 > w.y1 || w.x0 + s.x0 < 0 || w.x1 + s.x1 >= ew_ || w.y0 + s.y0 < 0 ||
        w.y1 + s.y1 >= eh_)
      throw Error(ErrorKind::usage, "cpu synthesis backend: site " + std::to_string(i) +
                                        " or its window does not fit the images");
  }
  prepare_tables(rq, job);
  // A projection is a sum of 4·patch² products of values bounded by `largest`; its float error is
  // below len·2^-24·‖patch‖, and a difference of two carries twice that (doubled again for slack).
  // Only the sites' patches of the output are compared.
  float largest = ex_max_;
  for (const PatchSite& s : rq.sites)
    for (int y = s.y + s.y0; y <= s.y + s.y1; ++y) {
      const float* o = view_row<float>(rq.output, y);
      for (int i = 3 * (s.x + s.x0); i < 3 * (s.x + s.x1 + 1); ++i)
        largest = std::max(largest, std::abs(o[i]));
    }
  const float len = 4.0f * patch_ * patch_;
  // Residual norms are exact in double up to about sqrt(d3·2^-53)·‖patch‖; rounding them to
  // float adds 2^-24 relative. 1e-6 of the largest possible norm covers both with a wide margin.
  const float res_eps = 1e-6f * 2.0f * std::sqrt(3.0f * patch_ * patch_) * largest;
  const Query qc{&rq, 4.0f * len * std::ldexp(1.0f, -24) * std::sqrt(3.0f * patch_ * patch_) * largest,
                 res_eps};
  detail::parallel_chunks(static_cast<int>(ns), 8, threads_, job, [&](int b, int e) {
    Scratch sc;
    for (int i = b; i < e; ++i) matches[i] = search(qc, static_cast<std::size_t>(i), sc, job);
  });
}

void CpuBackend::vote(const VoteRequest& rq, const JobControl& job) {
  if (!ready_) throw Error(ErrorKind::usage, "cpu synthesis backend: vote before begin_level");
  check_rgb_f32(rq.output, "output");
  if (rq.mask.channels != 1 || rq.mask.type != SampleType::u8 || rq.mask.width != rq.output.width ||
      rq.mask.height != rq.output.height || rq.matches.size() != rq.sites.size() ||
      rq.weights.size() != rq.sites.size() || rq.spacing < 1 ||
      rq.site_grid.size() != static_cast<std::size_t>(rq.grid_width) * rq.grid_height)
    throw Error(ErrorKind::usage, "cpu synthesis backend: vote buffers disagree in size");
  for (std::size_t i = 0; i < rq.sites.size(); ++i) {
    const PatchSite& s = rq.sites[i];
    const std::int32_t q = rq.matches[i].index;
    const int qx = q % std::max(ew_, 1), qy = q / std::max(ew_, 1);
    if (q < 0 || qy >= eh_ || qx + s.x0 < 0 || qx + s.x1 >= ew_ || qy + s.y0 < 0 || qy + s.y1 >= eh_ ||
        s.x + s.x0 < 0 || s.x + s.x1 >= rq.output.width || s.y + s.y0 < 0 || s.y + s.y1 >= rq.output.height)
      throw Error(ErrorKind::usage,
                  "cpu synthesis backend: match of site " + std::to_string(i) + " does not fit the exemplar");
  }
  if (rq.grid_width != (rq.output.width - 1) / rq.spacing + 1 ||
      rq.grid_height != (rq.output.height - 1) / rq.spacing + 1)
    throw Error(ErrorKind::usage, "cpu synthesis backend: site grid does not match the output and spacing");
  for (int gy = 0; gy < rq.grid_height; ++gy)
    for (int gx = 0; gx < rq.grid_width; ++gx) {
      const std::int32_t si = rq.site_grid[static_cast<std::size_t>(gy) * rq.grid_width + gx];
      if (si >= static_cast<std::int32_t>(rq.sites.size()) ||
          (si >= 0 && (std::abs(rq.sites[si].x - gx * rq.spacing) > r_ ||
                       std::abs(rq.sites[si].y - gy * rq.spacing) > r_)))
        throw Error(ErrorKind::usage, "cpu synthesis backend: site grid cell (" + std::to_string(gx) + ", " +
                                          std::to_string(gy) + ") names the wrong site");
    }
  // Matches the search did not make (a level's seeds) may point where nothing was read yet.
  std::vector<std::uint8_t> rgbx(rgbx_ready_.size(), 0);
  for (const Match& m : rq.matches) mark_around(m.index % ew_ / kTile, m.index / ew_ / kTile, rgbx);
  fill_rgbx(rgbx, job);
  const int w = rq.output.width, sp = rq.spacing, r = r_;
  detail::parallel_chunks(rq.output.height, 8, threads_, job, [&](int y0, int y1) {
    for (int y = y0; y < y1; ++y) {
      const std::uint8_t* m = view_row<std::uint8_t>(rq.mask, y);
      float* o = view_row_mut<float>(rq.output, y);
      // A cell's patch sits within r of the cell (see SynthesisOptions::whole_patches): cells up
      // to 2r away may cover the pixel, and only the patch's own extent decides.
      const int gy0 = y - 2 * r <= 0 ? 0 : (y - 2 * r + sp - 1) / sp,
                gy1 = std::min(rq.grid_height - 1, (y + 2 * r) / sp);
      for (int x = 0; x < w; ++x) {
        if (!m[x]) continue;
        const int gx0 = x - 2 * r <= 0 ? 0 : (x - 2 * r + sp - 1) / sp,
                  gx1 = std::min(rq.grid_width - 1, (x + 2 * r) / sp);
        double sum[3] = {0, 0, 0}, wsum = 0;
        for (int gy = gy0; gy <= gy1; ++gy)
          for (int gx = gx0; gx <= gx1; ++gx) {
            const std::int32_t si = rq.site_grid[static_cast<std::size_t>(gy) * rq.grid_width + gx];
            if (si < 0) continue;
            const PatchSite& s = rq.sites[si];
            if (x < s.x + s.x0 || x > s.x + s.x1 || y < s.y + s.y0 || y > s.y + s.y1) continue;
            const std::int32_t q = rq.matches[si].index;
            const int ex = q % ew_ + (x - s.x), ey = q / ew_ + (y - s.y);
            const float* e = ex4_.data() + 4 * (static_cast<std::size_t>(ey) * ew_ + ex);
            const double wt = rq.weights[si];
            for (int k = 0; k < 3; ++k) sum[k] += wt * e[k];
            wsum += wt;
          }
        if (wsum > 0)
          for (int k = 0; k < 3; ++k) o[3 * x + k] = static_cast<float>(sum[k] / wsum);
      }
    }
  });
}

}  // namespace

std::unique_ptr<SynthesisBackend> make_cpu_backend(int threads) {
  return std::make_unique<CpuBackend>(threads);
}

}  // namespace retarget
