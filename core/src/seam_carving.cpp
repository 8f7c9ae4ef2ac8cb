// Seam carving with forward energy (Rubinstein, Shamir, Avidan 2008): finding vertical seams by
// dynamic programming, and removing or inserting them in any image.
//
// Speed (the reference is liblqr): the cumulative cost map M is computed once. A removed seam
// leaves a hole in every row (the rows are compacted every few dozen seams, not per seam), and M
// is recomputed only where it can have changed: a few pixels around the seam in every row, grown
// by one pixel per row on each side only while the recomputed values differ from the old ones
// (a change in M[y-1][x] can reach only M[y][x-1..x+1]); liblqr updates its map the same way.
// The row kernel is a branch-free loop over contiguous floats/doubles that the compiler vectorizes
// (with an AVX2 clone on x86-64, picked at run time); the rows below are prefetched, since the
// update touches a short stretch of every row and so is bound by memory latency.
//
// Precision: the hard protect/discard costs are +-C with C a power of two above the largest cost
// any path of unreserved pixels can reach (H rows x (significance_weight + 2), the 2 bounding the
// forward-energy edges of intensities in [0,1]). A path's cost is then (protected - discarded) * C
// plus its ordinary energy, at most H * C in magnitude: 2^31 for 16384 rows at the default weight,
// where a double still resolves 5e-7, so the ordinary energy keeps deciding between paths that
// cross the same number of reserved pixels. (A float M would round it away entirely.) Rigid
// pixels cost C2, a power of two above the span of any path of protected, discarded and ordinary
// pixels (2 * H * C + H * (weight + 2)); only paths that cannot avoid them reach magnitudes where
// the ordinary energy blurs.
#include "retarget/seam_carving.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <mutex>
#include <opencv2/core/utility.hpp>
#include <string>
#include <type_traits>
#include <vector>

#include "retarget/error.hpp"
#include "seam_kernels.hpp"

// Not under ThreadSanitizer: the clones' ifunc resolver runs while the dynamic loader relocates,
// before the sanitizer's runtime has started, and crashes there.
#if defined(__x86_64__) && defined(__GNUC__) && defined(__has_attribute) && !defined(__SANITIZE_THREAD__)
#if __has_attribute(target_clones)
#define RETARGET_VECTOR_CLONES __attribute__((target_clones("avx2", "default")))
#endif
#endif
#ifndef RETARGET_VECTOR_CLONES
#define RETARGET_VECTOR_CLONES
#endif

namespace retarget {
namespace detail {

// CU = |I(x+1) - I(x-1)| is the edge a removal creates in this row; a diagonal step adds the edge
// it creates between the rows. Ties prefer straight down, then left, then right.
RETARGET_VECTOR_CLONES void forward_run(const float* __restrict r, const float* __restrict u,
                                        const float* __restrict p, const double* __restrict mp,
                                        double* __restrict out, int n) {
  for (int x = 0; x < n; ++x) {
    const float left = r[x - 1], right = r[x + 1], up = u[x];
    const float cu = std::fabs(right - left);
    const double a = mp[x - 1] + static_cast<double>(cu + std::fabs(up - left));
    const double b = mp[x] + static_cast<double>(cu);
    const double c = mp[x + 1] + static_cast<double>(cu + std::fabs(up - right));
    out[x] = std::min(std::min(b, a), c) + static_cast<double>(p[x]);
  }
}

int predecessor(const float* r, const float* u, const double* mp, int x) {
  const float left = r[x - 1], right = r[x + 1], up = u[x];
  const float cu = std::fabs(right - left);
  const double a = mp[x - 1] + static_cast<double>(cu + std::fabs(up - left));
  const double b = mp[x] + static_cast<double>(cu);
  const double c = mp[x + 1] + static_cast<double>(cu + std::fabs(up - right));
  int d = 0;
  double m = b;
  if (a < m) m = a, d = -1;
  if (c < m) d = 1;
  return d;
}

ReservedCosts reserved_costs(int height, float weight) {
  // C exceeds every ordinary path cost: per row at most weight*1 + 2 (see the file comment).
  const double bound = static_cast<double>(height) * (static_cast<double>(weight) + 2.0) + 1.0;
  ReservedCosts c;
  c.big = static_cast<float>(std::exp2(std::ceil(std::log2(bound))));
  // Above any path of protected, discarded (-big) and ordinary pixels: a span of 2 * H * big.
  c.rigid =
      static_cast<float>(std::exp2(std::ceil(std::log2(2.0 * static_cast<double>(height) * c.big + bound))));
  return c;
}

float pixel_cost(float s, const ReservedCosts& reserved, float weight) {
  return s >= kRigidSignificance ? reserved.rigid
         : s >= 1.0f             ? reserved.big
         : s <= 0.0f             ? -reserved.big
                                 : weight * s;
}

namespace {
template <class T>
void typed_intensity_row(const Image& image, int y, float* out) {
  const T* p = image.row<T>(y);
  const int c = image.channels();
  const float unit =
      std::is_floating_point_v<T> ? 1.0f : 1.0f / static_cast<float>(std::numeric_limits<T>::max());
  for (int x = 0; x < image.width(); ++x, p += c) {
    const float v = c >= 3 ? 0.299f * static_cast<float>(p[0]) + 0.587f * static_cast<float>(p[1]) +
                                 0.114f * static_cast<float>(p[2])
                           : static_cast<float>(p[0]);
    const float i = v * unit;
    out[x] = i > 0.0f ? (i < 1.0f ? i : 1.0f) : 0.0f;  // written so that NaN becomes 0
  }
}
}  // namespace

void intensity_row(const Image& image, int y, float* out) {
  switch (image.type()) {
    case SampleType::u8: typed_intensity_row<std::uint8_t>(image, y, out); break;
    case SampleType::u16: typed_intensity_row<std::uint16_t>(image, y, out); break;
    case SampleType::f32: typed_intensity_row<float>(image, y, out); break;
  }
}

}  // namespace detail

namespace {

using detail::forward_run;
using detail::predecessor;

constexpr double kInf = std::numeric_limits<double>::infinity();

// The carver's big buffer, in the image buffers' memory (PixelAllocator): from a few MiB on it
// is mapped with transparent huge pages asked for. The update jumps from row to row (32 KiB apart
// at 2048 px), so huge pages save most TLB misses and page faults.
template <class T>
class PixelBuffer {
 public:
  explicit PixelBuffer(std::size_t n) : bytes_(n * sizeof(T)) {}
  T* data() { return reinterpret_cast<T*>(bytes_.data()); }

 private:
  std::vector<std::byte, PixelAllocator<std::byte>> bytes_;
};

// The working state of find_seams: per pixel its intensity, its cost and its cumulative cost M,
// interleaved so that the part of a row an update reads is one contiguous stretch of memory.
// Removing a seam moves no pixels: it records a hole per row, and every kHoles seams all rows are
// compacted at once, so a seam costs memory traffic only where M is recomputed. The columns of the
// current image are the stored columns minus the holes; a range of them is a few contiguous runs
// of storage, gathered into scratch rows (with the padding the kernel reads) for the kernel.
class Carver {
 public:
  Carver(const Image& image, const Image& significance, float weight)
      : w_(image.width()),
        h_(image.height()),
        storage_(image.width()),
        cells_(static_cast<std::size_t>(image.width()) * image.height()) {
    holes_.resize(static_cast<std::size_t>(h_) * kHoles);
    nholes_.assign(h_, 0);
    for (auto* v : {&tr_, &tu_, &tp_}) v->resize(w_ + 2);
    for (auto* v : {&tm_, &told_, &tout_, &zero_}) v->assign(w_ + 2, 0.0);

    const detail::ReservedCosts reserved = detail::reserved_costs(h_, weight);
    std::vector<float> lum(w_);
    for (int y = 0; y < h_; ++y) {
      Cell* row = cells(y);
      detail::intensity_row(image, y, lum.data());
      const float* s = significance.row<float>(y);
      for (int x = 0; x < w_; ++x) {
        row[x].lum = lum[x];
        row[x].cost = detail::pixel_cost(s[x], reserved, weight);
        row[x].m = kInf;
      }
    }
    int lo = 0, hi = 0;
    for (int y = 0; y < h_; ++y) recompute(y, 0, w_ - 1, w_, lo, hi);
  }

  // The minimum seam of the current image, by backtracking M.
  void best_seam(Seam& seam) {
    seam.resize(h_);
    int x = 0;
    double best = kInf;
    int column = 0;
    for (const Run& r : runs(h_ - 1, 0, w_ - 1)) {
      const Cell* c = cells(h_ - 1) + r.start;
      for (int i = 0; i < r.length; ++i, ++column)
        if (c[i].m < best) best = c[i].m, x = column;
    }
    seam[h_ - 1] = x;
    for (int y = h_ - 1; y > 0; --y) {
      // Columns x-1..x+1 of this row's intensity and the row above's M, padded like the kernel's.
      const int a = std::max(x - 1, 0), b = std::min(x + 1, w_ - 1), lead = x == 0 ? 1 : 0;
      float r[3], u[3];
      double mp[3] = {kInf, kInf, kInf};
      int i = lead;
      for (const Run& run : runs(y, a, b))
        for (int k = 0; k < run.length; ++k, ++i) r[i] = cells(y)[run.start + k].lum;
      i = lead;
      for (const Run& run : runs(y - 1, a, b))
        for (int k = 0; k < run.length; ++k, ++i) {
          u[i] = cells(y - 1)[run.start + k].lum;
          mp[i] = cells(y - 1)[run.start + k].m;
        }
      if (x == 0) r[0] = r[1];
      if (x == w_ - 1) r[2] = r[1];
      x += predecessor(r + 1, u + 1, mp + 1, 0);
      seam[y - 1] = x;
    }
  }

  // Removes the seam (in current coordinates) and brings M up to date for the narrower image.
  void remove(const Seam& seam) {
    if (nholes_[0] == kHoles) compact();
    const int w = w_ - 1;
    int lo = 0, hi = -1;  // the columns of the previous row whose M changed (empty: none)
    for (int y = 0; y < h_; ++y) {
      const int s = seam[y];
      add_hole(y, storage_column(y, s));
      // The rows below are cold: fetch the stretch the update will probably read a few rows
      // ahead, so that the memory latency overlaps with this row's work.
      if (y + kAhead < h_) {
        const int ahead = seam[y + kAhead] + nholes_[y + kAhead] / 2;
        prefetch(y + kAhead, ahead - (lo <= hi ? s - lo : 0) - 8, ahead + (lo <= hi ? hi - s : 0) + 8);
      }
      // Pixels whose neighbours, pixel above or predecessors changed lie within 2 of the seam in
      // this row or the one above; beyond that only a changed M above can change M here.
      const int sp = y > 0 ? seam[y - 1] : s;
      int a = std::min(s, sp) - 2, b = std::max(s, sp) + 2;
      if (lo <= hi) a = std::min(a, lo - 1), b = std::max(b, hi + 1);
      recompute(y, std::max(a, 0), std::min(b, w - 1), w, lo, hi);
    }
    w_ = w;
  }

 private:
  static constexpr int kHoles = 32;  // seams between compactions
  static constexpr int kAhead = 4;   // rows to prefetch ahead
  struct Cell {
    float lum, cost;
    double m;
  };
  struct Run {
    int start, length;
  };

  Cell* cells(int y) { return cells_.data() + static_cast<std::size_t>(y) * storage_; }
  int* holes(int y) { return holes_.data() + static_cast<std::size_t>(y) * kHoles; }

  void prefetch(int y, int x0, int x1) {
    x0 = std::clamp(x0, 0, storage_ - 1);
    x1 = std::clamp(x1, 0, storage_ - 1);
    const char* p = reinterpret_cast<const char*>(cells(y));
    for (std::size_t b = x0 * sizeof(Cell); b <= x1 * sizeof(Cell); b += 64) __builtin_prefetch(p + b);
  }

  // The stored column of current column x in row y (a row's holes are sorted stored columns).
  int storage_column(int y, int x) {
    const int* hl = holes(y);
    for (int j = 0; j < nholes_[y] && hl[j] <= x; ++j) ++x;
    return x;
  }
  void add_hole(int y, int column) {
    int* hl = holes(y);
    int j = nholes_[y]++;
    for (; j > 0 && hl[j - 1] > column; --j) hl[j] = hl[j - 1];
    hl[j] = column;
  }

  // The storage runs of current columns [x0, x1] of row y.
  const std::vector<Run>& runs(int y, int x0, int x1) {
    runs_.clear();
    const int* hl = holes(y);
    const int n = nholes_[y];
    int p = x0, j = 0;
    for (; j < n && hl[j] <= p; ++j) ++p;
    for (int count = x1 - x0 + 1; count > 0;) {
      const int len = std::min(count, (j < n ? hl[j] : storage_) - p);
      runs_.push_back({p, len});
      count -= len;
      p += len;
      for (; j < n && hl[j] == p; ++j) ++p;
    }
    return runs_;
  }

  // Recomputes M for current columns [a, b] of row y (rows y-1 and y have width w) and returns in
  // lo..hi the columns whose value changed (lo > hi when none did).
  void recompute(int y, int a, int b, int w, int& lo, int& hi) {
    lo = 0;
    hi = -1;
    if (a > b) return;
    const int n = b - a + 1;
    // Scratch index i holds column a-1+i; columns outside the image are the padding.
    const int r0 = std::max(a - 1, 0), r1 = std::min(b + 1, w - 1), lead = a == 0 ? 1 : 0;
    int i = lead;
    for (const Run& run : runs(y, r0, r1)) {
      const Cell* c = cells(y) + run.start;
      for (int k = 0; k < run.length; ++k, ++i) {
        tr_[i] = c[k].lum;
        tp_[i] = c[k].cost;
        told_[i] = c[k].m;
      }
    }
    if (a == 0) tr_[0] = tr_[1];
    if (b == w - 1) tr_[n + 1] = tr_[n];
    const float* u = tr_.data();
    const double* mp = zero_.data();
    if (y > 0) {
      i = lead;
      for (const Run& run : runs(y - 1, r0, r1)) {
        const Cell* c = cells(y - 1) + run.start;
        for (int k = 0; k < run.length; ++k, ++i) {
          tu_[i] = c[k].lum;
          tm_[i] = c[k].m;
        }
      }
      if (a == 0) tm_[0] = kInf;
      if (b == w - 1) tm_[n + 1] = kInf;
      u = tu_.data();
      mp = tm_.data();
    }
    forward_run(tr_.data() + 1, u + 1, tp_.data() + 1, mp + 1, tout_.data(), n);
    int first = 0;
    while (first < n && tout_[first] == told_[first + 1]) ++first;
    if (first == n) return;  // nothing changed: the update has stopped in this row
    int last = n - 1;
    while (tout_[last] == told_[last + 1]) --last;
    const double* in = tout_.data() + first;
    for (const Run& run : runs(y, a + first, a + last)) {
      Cell* c = cells(y) + run.start;
      for (int k = 0; k < run.length; ++k) c[k].m = *in++;
    }
    lo = a + first;
    hi = a + last;
  }

  // Closes the holes of every row.
  void compact() {
    for (int y = 0; y < h_; ++y) {
      const int* hl = holes(y);
      const int n = nholes_[y];
      if (n == 0) continue;
      Cell* c = cells(y);
      int dst = hl[0];
      for (int j = 0; j < n; ++j) {
        const int src = hl[j] + 1, end = j + 1 < n ? hl[j + 1] : w_ + n;
        std::memmove(c + dst, c + src, sizeof(Cell) * (end - src));
        dst += end - src;
      }
      nholes_[y] = 0;
    }
  }

  int w_, h_, storage_;
  PixelBuffer<Cell> cells_;
  std::vector<int> holes_, nholes_;
  std::vector<Run> runs_;
  std::vector<float> tr_, tu_, tp_;
  std::vector<double> tm_, told_, tout_, zero_;
};

void check_seam_count(std::size_t seam_length, int height, std::size_t i, const char* what) {
  if (seam_length != static_cast<std::size_t>(height))
    throw Error(ErrorKind::usage, std::string(what) + " seam " + std::to_string(i) + " has " +
                                      std::to_string(seam_length) + " rows, the image has " +
                                      std::to_string(height));
}

// Per-row order statistics over the columns still present: a Fenwick tree of 0/1 counts.
class Survivors {
 public:
  explicit Survivors(int width) : n_(width), tree_(width + 1) {}
  void reset() {
    // Linear-time build of an all-ones tree.
    for (int i = 1; i <= n_; ++i) tree_[i] = i & -i;
  }
  // Removes and returns the column that is the k-th (0-based) of the ones still present.
  int take(int k) {
    int pos = 0;
    int step = 1;
    while (step * 2 <= n_) step *= 2;
    for (; step > 0; step /= 2)
      if (pos + step <= n_ && tree_[pos + step] <= k) {
        pos += step;
        k -= tree_[pos];
      }
    for (int i = pos + 1; i <= n_; i += i & -i) --tree_[i];
    return pos;
  }

 private:
  int n_;
  std::vector<int> tree_;
};

template <class T>
void insert_row(const Image& image, const std::vector<Seam>& seams, Resample mode, int y,
                std::vector<std::uint8_t>& marked, T* dst) {
  const int w = image.width(), c = image.channels();
  std::fill(marked.begin(), marked.end(), 0);
  for (const Seam& s : seams) marked[s[y]] = 1;
  const T* src = image.row<T>(y);
  for (int x = 0; x < w; ++x) {
    const T* p = src + x * c;
    for (int k = 0; k < c; ++k) *dst++ = p[k];
    if (!marked[x]) continue;
    // The new pixel sits between x and x+1; at the last column it duplicates.
    const T* q = x + 1 < w ? p + c : p;
    for (int k = 0; k < c; ++k) {
      if (mode == Resample::nearest)
        *dst++ = p[k];
      else if constexpr (std::is_floating_point_v<T>)
        *dst++ = static_cast<T>(0.5f * (p[k] + q[k]));
      else
        *dst++ = static_cast<T>((static_cast<unsigned>(p[k]) + q[k] + 1) / 2);
    }
  }
}

// Rows are independent: bands of them on OpenCV's threads.
template <class T>
void insert_rows(const Image& image, const std::vector<Seam>& seams, Resample mode, Image& out) {
  cv::parallel_for_(cv::Range(0, (image.height() + 31) / 32), [&](const cv::Range& bands) {
    std::vector<std::uint8_t> marked(image.width());
    for (int y = bands.start * 32; y < std::min(image.height(), bands.end * 32); ++y)
      insert_row(image, seams, mode, y, marked, out.row<T>(y));
  });
}

}  // namespace

std::vector<Seam> find_seams(const Image& image, const Image& significance, int count,
                             const SeamOptions& options, const JobControl& job) {
  if (image.empty()) throw Error(ErrorKind::usage, "find_seams: the image is empty");
  if (significance.width() != image.width() || significance.height() != image.height() ||
      significance.channels() != 1 || significance.type() != SampleType::f32)
    throw Error(ErrorKind::usage, "find_seams: the significance must be 1-channel f32 of the image's size " +
                                      std::to_string(image.width()) + "x" + std::to_string(image.height()));
  if (count < 0 || count > image.width())
    throw Error(ErrorKind::usage, "seam count " + std::to_string(count) + " is out of range 0.." +
                                      std::to_string(image.width()) + " (the image width)");
  // The bound keeps the protect/discard cost (H * (weight + 2)) well inside float range.
  if (!(options.significance_weight >= 0.0f && options.significance_weight <= 1e6f))
    throw Error(ErrorKind::usage, "significance_weight " + std::to_string(options.significance_weight) +
                                      " is out of range 0..1e6");
  for (int y = 0; y < significance.height(); ++y) {
    const float* s = significance.row<float>(y);
    for (int x = 0; x < significance.width(); ++x)
      if (std::isnan(s[x]))
        throw Error(ErrorKind::usage,
                    "significance is NaN at (" + std::to_string(x) + ", " + std::to_string(y) + ")");
  }

  if (options.exact_max_side < 0)
    throw Error(ErrorKind::usage,
                "exact_max_side " + std::to_string(options.exact_max_side) + " is negative");
  if (count > 0 && options.exact_max_side > 0 &&
      std::max(image.width(), image.height()) > options.exact_max_side)
    return detail::coarse_to_fine_seams(image, significance, count, options, job);
  std::vector<Seam> seams(count);
  if (count == 0) return seams;
  job.check_cancel();
  // Without forward energy the intensities are flat, so only the significance counts.
  Carver carver(options.forward_energy ? image : Image(image.width(), image.height(), 1, SampleType::f32),
                significance, options.significance_weight);
  const int report_every = std::max(1, count / 100);
  for (int i = 0; i < count; ++i) {
    job.check_cancel();
    carver.best_seam(seams[i]);
    if (i + 1 < count) carver.remove(seams[i]);
    if ((i + 1) % report_every == 0 || i + 1 == count)
      job.report({"seams", 0, i + 1, 0.0, static_cast<double>(i + 1) / count});
  }
  return seams;
}

std::vector<Seam> seams_in_source(const std::vector<Seam>& sequential, int width) {
  const int count = static_cast<int>(sequential.size());
  if (count == 0) return {};
  if (count > width)
    throw Error(ErrorKind::usage, std::to_string(count) + " seams cannot come from an image " +
                                      std::to_string(width) + " pixels wide");
  const int height = static_cast<int>(sequential[0].size());
  for (int i = 0; i < count; ++i) {
    check_seam_count(sequential[i].size(), height, i, "sequential");
    for (int y = 0; y < height; ++y)
      if (sequential[i][y] < 0 || sequential[i][y] >= width - i)
        throw Error(ErrorKind::usage, "seam " + std::to_string(i) + " has x " +
                                          std::to_string(sequential[i][y]) + " in row " + std::to_string(y) +
                                          ", outside 0.." + std::to_string(width - i - 1));
  }
  std::vector<Seam> source(count, Seam(height));
  // Rows are independent: bands of them on OpenCV's threads, each with its own tree.
  cv::parallel_for_(cv::Range(0, (height + 63) / 64), [&](const cv::Range& bands) {
    Survivors survivors(width);
    for (int y = bands.start * 64; y < std::min(height, bands.end * 64); ++y) {
      survivors.reset();
      for (int i = 0; i < count; ++i) source[i][y] = survivors.take(sequential[i][y]);
    }
  });
  return source;
}

Image remove_seams(const Image& image, const std::vector<Seam>& sequential) {
  if (image.empty()) throw Error(ErrorKind::usage, "remove_seams: the image is empty");
  const int count = static_cast<int>(sequential.size());
  if (count == 0) return image;
  if (count >= image.width())
    throw Error(ErrorKind::usage, "cannot remove " + std::to_string(count) + " seams from an image " +
                                      std::to_string(image.width()) + " pixels wide");
  for (int i = 0; i < count; ++i) {
    check_seam_count(sequential[i].size(), image.height(), i, "removal");
    for (int y = 1; y < image.height(); ++y)
      if (std::abs(sequential[i][y] - sequential[i][y - 1]) > 1)
        throw Error(ErrorKind::usage, "seam " + std::to_string(i) + " is not connected between rows " +
                                          std::to_string(y - 1) + " and " + std::to_string(y));
  }
  return remove_source_seams(image, seams_in_source(sequential, image.width()));
}

Image remove_source_seams(const Image& image, const std::vector<Seam>& source) {
  if (image.empty()) throw Error(ErrorKind::usage, "remove_source_seams: the image is empty");
  const int count = static_cast<int>(source.size());
  if (count == 0) return image;
  if (count >= image.width())
    throw Error(ErrorKind::usage, "cannot remove " + std::to_string(count) + " seams from an image " +
                                      std::to_string(image.width()) + " pixels wide");
  for (int i = 0; i < count; ++i) check_seam_count(source[i].size(), image.height(), i, "removal");
  Image out(image.width() - count, image.height(), image.channels(), image.type());
  const std::size_t px = static_cast<std::size_t>(image.channels()) * sample_size(image.type());
  // One pass over the pixels per row: mark the removed columns, then copy the runs between them.
  // A row with a column out of range or removed twice is reported after the parallel loop.
  std::vector<int> bad_rows;
  std::mutex bad_mutex;
  cv::parallel_for_(cv::Range(0, (image.height() + 31) / 32), [&](const cv::Range& bands) {
    std::vector<std::uint8_t> removed(image.width());
    for (int y = bands.start * 32; y < std::min(image.height(), bands.end * 32); ++y) {
      std::fill(removed.begin(), removed.end(), 0);
      bool ok = true;
      for (const Seam& s : source) {
        const int x = s[y];
        if (x < 0 || x >= image.width() || removed[x]) {
          ok = false;
          break;
        }
        removed[x] = 1;
      }
      if (!ok) {
        const std::lock_guard<std::mutex> lock(bad_mutex);
        bad_rows.push_back(y);
        continue;
      }
      const std::byte* src = image.row<std::byte>(y);
      std::byte* dst = out.row<std::byte>(y);
      int x = 0;
      while (x < image.width()) {
        if (removed[x]) {
          ++x;
          continue;
        }
        int end = x;
        while (end < image.width() && !removed[end]) ++end;
        const std::size_t bytes = px * (end - x);
        std::memcpy(dst, src + px * x, bytes);
        dst += bytes;
        x = end;
      }
    }
  });
  if (!bad_rows.empty())
    throw Error(ErrorKind::usage, "removal seams leave the image or meet in row " +
                                      std::to_string(*std::min_element(bad_rows.begin(), bad_rows.end())));
  return out;
}

Image insert_seams(const Image& image, const std::vector<Seam>& source_seams, Resample mode) {
  if (image.empty()) throw Error(ErrorKind::usage, "insert_seams: the image is empty");
  const int count = static_cast<int>(source_seams.size());
  if (count == 0) return image;
  if (count > image.width())
    throw Error(ErrorKind::usage, "cannot insert " + std::to_string(count) + " seams into an image " +
                                      std::to_string(image.width()) + " pixels wide (at most 2x per step)");
  std::vector<std::uint8_t> used(image.width());
  for (int i = 0; i < count; ++i) check_seam_count(source_seams[i].size(), image.height(), i, "insertion");
  for (int y = 0; y < image.height(); ++y) {
    std::fill(used.begin(), used.end(), 0);
    for (int i = 0; i < count; ++i) {
      const int x = source_seams[i][y];
      if (x < 0 || x >= image.width())
        throw Error(ErrorKind::usage, "insertion seam " + std::to_string(i) + " has x " + std::to_string(x) +
                                          " in row " + std::to_string(y) + ", outside the image");
      if (used[x])
        throw Error(ErrorKind::usage,
                    "insertion seams overlap at (" + std::to_string(x) + ", " + std::to_string(y) + ")");
      used[x] = 1;
    }
  }
  Image out(image.width() + count, image.height(), image.channels(), image.type());
  switch (image.type()) {
    case SampleType::u8: insert_rows<std::uint8_t>(image, source_seams, mode, out); break;
    case SampleType::u16: insert_rows<std::uint16_t>(image, source_seams, mode, out); break;
    case SampleType::f32: insert_rows<float>(image, source_seams, mode, out); break;
  }
  return out;
}

}  // namespace retarget
