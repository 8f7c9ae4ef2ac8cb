// Coarse-to-fine seams for large images. The exact finder's update of M costs about the seam count
// times the area (24 MP to half width: 20 s on one core), although a seam of a 6000-px photo
// differs from the seam of a 1536-px copy only by where it passes within a few pixels. So:
//  1. the copy: the intensities averaged, the significance averaged where ordinary and pooled by
//     its maximum where protected or rigid (a footprint holding one protected pixel is protected),
//     so the coarse seams avoid what the full-resolution ones must avoid;
//  2. count·(copy width / width) exact seams of the copy;
//  3. every coarse seam stands for about scale-factor full-resolution seams, found one after
//     another by the forward-energy DP (the exact finder's kernel) restricted to a corridor: in
//     each row the columns of the coarse seam's footprint still present, widened by the scale
//     factor plus one present column on each side; pixels outside the footprint cost a little more. Where a
//     corridor leaves what the row above can reach (the coarse seam jumps, or its columns are gone), it is
//     widened to meet it, so every seam is connected. Protected, discarded and rigid pixels keep their exact
//     costs.
// Each full-resolution seam is therefore a minimum seam within its corridor; the coarse search
// decides only which corridor. Cost per seam: the height times the corridor width, plus a
// Fenwick-tree lookup per row for the current columns.
#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdint>
#include <limits>
#include <opencv2/core/utility.hpp>
#include <opencv2/imgproc.hpp>
#include <vector>

#include "cv_bridge.hpp"
#include "retarget/error.hpp"
#include "seam_kernels.hpp"

namespace retarget::detail {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
// Added to the cost of a corridor pixel outside the footprint: of equally cheap pixels a seam takes
// its own footprint's, so that it leaves the neighbouring footprints to their seams (a discarded
// stripe wider than one footprint vanishes whole). A power of two that the reserved costs of
// photos up to 16384 rows still resolve.
constexpr float kAside = 1.0f / 64;

// The columns still present in every row: per row a bit per stored (source) column (set: removed),
// in 64-bit words, and per 512 columns the count of removed ones, for the current column of a
// stored one and the stored column of a current one. A row takes W/8 bytes, so the rows of a 24 MP
// photo stay in cache while the seams run down them.
class AliveColumns {
 public:
  AliveColumns(int width, int height)
      : n_(width),
        words_((width + 63) / 64),
        blocks_((words_ + kWordsPerBlock - 1) / kWordsPerBlock),
        bits_(static_cast<std::size_t>(words_) * height, 0),
        removed_per_block_(static_cast<std::size_t>(blocks_) * height, 0) {
    // Columns past the width count as removed, so that no word or block offers them.
    if (n_ % 64 != 0)
      for (int y = 0; y < height; ++y) bits(y)[words_ - 1] = ~std::uint64_t{0} << (n_ % 64);
  }
  // Columns still present among stored columns [0, x).
  int before(int y, int x) const {
    const std::uint64_t* b = bits(y);
    const std::uint16_t* c = counts(y);
    const int word = x / 64, block = word / kWordsPerBlock;
    int removed = 0;
    for (int i = 0; i < block; ++i) removed += c[i];
    for (int i = block * kWordsPerBlock; i < word; ++i) removed += std::popcount(b[i]);
    if (x % 64 != 0) removed += std::popcount(b[word] & ((std::uint64_t{1} << (x % 64)) - 1));
    return x - removed;
  }
  // The stored column of current column k (0-based) of row y; k must be below the columns present.
  int select(int y, int k) const {
    const std::uint64_t* b = bits(y);
    const std::uint16_t* c = counts(y);
    int block = 0;
    for (; block + 1 < blocks_ && k >= kBlockColumns - c[block]; ++block) k -= kBlockColumns - c[block];
    int word = block * kWordsPerBlock;
    for (; word + 1 < words_ && k >= 64 - std::popcount(b[word]); ++word) k -= 64 - std::popcount(b[word]);
    std::uint64_t present = ~b[word];
    for (; k > 0; --k) present &= present - 1;
    return word * 64 + std::countr_zero(present);
  }
  // The first stored column at or after x still present (x must have one).
  int next(int y, int x) const {
    const std::uint64_t* b = bits(y);
    int word = x / 64;
    std::uint64_t present = ~b[word] & (~std::uint64_t{0} << (x % 64));
    while (present == 0) present = ~b[++word];
    return word * 64 + std::countr_zero(present);
  }
  void remove(int y, int x) {
    bits(y)[x / 64] |= std::uint64_t{1} << (x % 64);
    ++counts(y)[x / kBlockColumns];
  }

 private:
  static constexpr int kWordsPerBlock = 8, kBlockColumns = 64 * kWordsPerBlock;
  std::uint64_t* bits(int y) { return bits_.data() + static_cast<std::size_t>(y) * words_; }
  const std::uint64_t* bits(int y) const { return bits_.data() + static_cast<std::size_t>(y) * words_; }
  std::uint16_t* counts(int y) { return removed_per_block_.data() + static_cast<std::size_t>(y) * blocks_; }
  const std::uint16_t* counts(int y) const {
    return removed_per_block_.data() + static_cast<std::size_t>(y) * blocks_;
  }
  int n_, words_, blocks_;
  std::vector<std::uint64_t> bits_;
  std::vector<std::uint16_t> removed_per_block_;
};

// The coarse significance: the mean of each footprint, or its maximum where that is reserved.
Image pooled_significance(const Image& sig, int wl, int hl) {
  const int w = sig.width(), h = sig.height();
  Image out(wl, hl, 1, SampleType::f32);
  cv::parallel_for_(cv::Range(0, hl), [&](const cv::Range& coarse_rows) {
    for (int yl = coarse_rows.start; yl < coarse_rows.end; ++yl) {
      const int y0 = static_cast<int>(static_cast<std::int64_t>(yl) * h / hl),
                y1 = static_cast<int>(static_cast<std::int64_t>(yl + 1) * h / hl);
      float* o = out.row<float>(yl);
      for (int xl = 0; xl < wl; ++xl) {
        const int x0 = static_cast<int>(static_cast<std::int64_t>(xl) * w / wl),
                  x1 = static_cast<int>(static_cast<std::int64_t>(xl + 1) * w / wl);
        double sum = 0.0;
        float top = -std::numeric_limits<float>::infinity();
        for (int y = y0; y < y1; ++y) {
          const float* s = sig.row<float>(y);
          for (int x = x0; x < x1; ++x) sum += s[x], top = std::max(top, s[x]);
        }
        o[xl] = top >= 1.0f ? top : static_cast<float>(sum / (static_cast<double>(y1 - y0) * (x1 - x0)));
      }
    }
  });
  return out;
}

// One seam's corridor in every row: current columns P..Q, with per row the intensities, costs and
// stored columns of P-1..Q+1 (image edges replicated) and M of P..Q.
struct Corridor {
  std::vector<int> first, last, reach_first, reach_last;
  std::vector<std::size_t> offset;  // start of row y's n+2 entries in lum, cost, stored, m
  std::vector<float> lum, cost;
  std::vector<int> stored;
  std::vector<double> m;
  explicit Corridor(int h) : first(h), last(h), reach_first(h), reach_last(h), offset(h + 1) {}
  void clear() {
    lum.clear();
    cost.clear();
    stored.clear();
    m.clear();
  }
};

// The full-resolution intensities (for forward energy) and pixel costs of find_seams.
struct FullCosts {
  Image lum, cost;
};

FullCosts full_costs(const Image& image, const Image& significance, const SeamOptions& options) {
  const int w = image.width(), h = image.height();
  FullCosts fc{Image(w, h, 1, SampleType::f32), Image(w, h, 1, SampleType::f32)};
  const ReservedCosts reserved = reserved_costs(h, options.significance_weight);
  cv::parallel_for_(cv::Range(0, h), [&](const cv::Range& rows) {
    for (int y = rows.start; y < rows.end; ++y) {
      if (options.forward_energy) intensity_row(image, y, fc.lum.row<float>(y));
      const float* s = significance.row<float>(y);
      float* c = fc.cost.row<float>(y);
      for (int x = 0; x < w; ++x) c[x] = pixel_cost(s[x], reserved, options.significance_weight);
    }
  });
  return fc;
}

// `count` full-resolution seams following the coarse source seams of a wl x hl copy (step 3 of
// the file comment). Progress runs from `from` to 1.
std::vector<Seam> follow_coarse(const FullCosts& fc, int count, const std::vector<Seam>& coarse, int wl,
                                int hl, const JobControl& job, double from) {
  const int w = fc.lum.width(), h = fc.lum.height();
  const int coarse_count = static_cast<int>(coarse.size());
  const float* lum = fc.lum.row<float>(0);
  const float* cost = fc.cost.row<float>(0);
  const int slack = static_cast<int>(std::ceil(static_cast<double>(w) / wl)) + 1;
  AliveColumns alive(w, h);
  Corridor cor(h);
  std::vector<Seam> seams(count, Seam(h));
  std::vector<float> u;
  std::vector<double> mp, out;
  const int report_every = std::max(1, count / 100);
  for (int j = 0; j < count; ++j) {
    job.check_cancel();
    const Seam& footprint = coarse[static_cast<std::int64_t>(j) * coarse_count / count];
    const int cw = w - j;  // current width
    cor.clear();
    for (int y = 0; y < h; ++y) {
      const int sc = footprint[static_cast<std::int64_t>(y) * hl / h];
      const int fa = static_cast<int>(static_cast<std::int64_t>(sc) * w / wl),
                fb = static_cast<int>(static_cast<std::int64_t>(sc + 1) * w / wl) - 1;
      // The footprint's columns still present, widened by `slack` present columns on each side
      // (columns that earlier seams took are not counted: the corridor always has room).
      int p = std::max(0, alive.before(y, fa) - slack),
          q = std::min(cw - 1, alive.before(y, fb + 1) - 1 + slack);
      if (y > 0) {
        if (q < cor.reach_first[y - 1] - 1) q = cor.reach_first[y - 1] - 1;
        if (p > cor.reach_last[y - 1] + 1) p = cor.reach_last[y - 1] + 1;
        p = std::max(p, 0);
        q = std::min(q, cw - 1);
      }
      const int n = q - p + 1;
      cor.first[y] = p;
      cor.last[y] = q;
      cor.offset[y] = cor.lum.size();
      // Columns p-1..q+1; outside the image the edge column repeats (stored -1).
      int x = alive.select(y, std::max(p - 1, 0));
      if (p == 0) {
        cor.lum.push_back(lum[static_cast<std::size_t>(y) * w + x]);
        cor.cost.push_back(0.0f);
        cor.stored.push_back(-1);
      }
      for (int c = std::max(p - 1, 0); c <= std::min(q + 1, cw - 1); ++c) {
        x = alive.next(y, x);
        cor.lum.push_back(lum[static_cast<std::size_t>(y) * w + x]);
        cor.cost.push_back(cost[static_cast<std::size_t>(y) * w + x] + (x < fa || x > fb ? kAside : 0.0f));
        cor.stored.push_back(x);
        ++x;
      }
      if (q == cw - 1) {
        cor.lum.push_back(cor.lum.back());
        cor.cost.push_back(0.0f);
        cor.stored.push_back(-1);
      }
      const float* r = cor.lum.data() + cor.offset[y];
      u.assign(n + 2, 0.0f);
      mp.assign(n + 2, y == 0 ? 0.0 : kInf);
      if (y == 0) {
        std::copy(r, r + n + 2, u.begin());
      } else {
        const int pp = cor.first[y - 1], pq = cor.last[y - 1];
        const float* prev_lum = cor.lum.data() + cor.offset[y - 1];
        const double* prev_m = cor.m.data() + cor.offset[y - 1];
        for (int t = 0; t < n + 2; ++t) {
          const int c = p - 1 + t;
          if (c >= pp - 1 && c <= pq + 1) u[t] = prev_lum[c - (pp - 1)];
          if (c >= pp && c <= pq) mp[t] = prev_m[c - (pp - 1)];
        }
      }
      out.resize(n);
      forward_run(r + 1, u.data() + 1, cor.cost.data() + cor.offset[y] + 1, mp.data() + 1, out.data(), n);
      // M is stored like the other rows (n+2 entries, index 0 for column p-1) for aligned lookups.
      cor.m.push_back(kInf);
      int reach_first = -1, reach_last = -1;
      for (int t = 0; t < n; ++t) {
        cor.m.push_back(out[t]);
        if (out[t] < kInf) {
          if (reach_first < 0) reach_first = p + t;
          reach_last = p + t;
        }
      }
      cor.m.push_back(kInf);
      if (reach_first < 0) throw Error(ErrorKind::internal, "seam corridor lost its path");
      cor.reach_first[y] = reach_first;
      cor.reach_last[y] = reach_last;
    }
    // Backtracking, as the exact finder does (the first minimum of the last row; its ties).
    Seam& seam = seams[j];
    int x = cor.first[h - 1];
    double best = kInf;
    for (int c = cor.first[h - 1]; c <= cor.last[h - 1]; ++c) {
      const double v = cor.m[cor.offset[h - 1] + (c - cor.first[h - 1] + 1)];
      if (v < best) best = v, x = c;
    }
    seam[h - 1] = x;
    for (int y = h - 1; y > 0; --y) {
      const float* r = cor.lum.data() + cor.offset[y] + (x - cor.first[y] + 1);
      const int pp = cor.first[y - 1], pq = cor.last[y - 1];
      float up[3] = {0.0f, 0.0f, 0.0f};
      double m3[3] = {kInf, kInf, kInf};
      for (int d = -1; d <= 1; ++d) {
        const int c = x + d;
        if (c >= pp - 1 && c <= pq + 1) up[d + 1] = cor.lum[cor.offset[y - 1] + (c - pp + 1)];
        if (c >= pp && c <= pq) m3[d + 1] = cor.m[cor.offset[y - 1] + (c - pp + 1)];
      }
      x += predecessor(r, up + 1, m3 + 1, 0);
      seam[y - 1] = x;
    }
    for (int y = 0; y < h; ++y) alive.remove(y, cor.stored[cor.offset[y] + (seam[y] - cor.first[y] + 1)]);
    if ((j + 1) % report_every == 0 || j + 1 == count)
      job.report({"seams", 0, j + 1, 0.0, from + (1.0 - from) * (j + 1) / count});
  }
  return seams;
}

}  // namespace

std::vector<Seam> coarse_to_fine_seams(const Image& image, const Image& significance, int count,
                                       const SeamOptions& options, const JobControl& job) {
  const int w = image.width(), h = image.height();
  const double scale = static_cast<double>(options.exact_max_side) / std::max(w, h);
  const int wl = std::max(1, static_cast<int>(std::lround(w * scale)));
  const int hl = std::max(1, static_cast<int>(std::lround(h * scale)));
  job.check_cancel();
  const FullCosts fc = full_costs(image, significance, options);
  Image coarse_lum(wl, hl, 1, SampleType::f32);
  {
    cv::Mat dst = as_mat(coarse_lum);
    cv::resize(as_mat(fc.lum), dst, dst.size(), 0, 0, cv::INTER_AREA);
  }
  const int coarse_count =
      std::clamp(static_cast<int>(std::lround(static_cast<double>(count) * wl / w)), 1, wl);
  SeamOptions exact = options;
  exact.exact_max_side = 0;
  JobControl coarse_job{job.stop, {}};
  if (job.on_progress)
    coarse_job.on_progress = [&job](const Progress& p) {
      job.report({"seams", 0, 0, 0.0, 0.3 * p.fraction});
    };
  const std::vector<Seam> coarse = seams_in_source(
      find_seams(coarse_lum, pooled_significance(significance, wl, hl), coarse_count, exact, coarse_job), wl);

  return follow_coarse(fc, count, coarse, wl, hl, job, 0.3);
}

std::vector<Seam> guided_seams(const Image& image, const Image& significance, int count,
                               const std::vector<Seam>& coarse_sequential, int coarse_width,
                               const SeamOptions& options, const JobControl& job) {
  if (count < 1 || coarse_sequential.empty() || coarse_width < 1 || coarse_width > image.width() ||
      coarse_sequential[0].empty() || static_cast<int>(coarse_sequential[0].size()) > image.height())
    throw Error(ErrorKind::usage,
                "guided seams: the coarse seams do not belong to a reduced copy of the image");
  job.check_cancel();
  const std::vector<Seam> coarse = seams_in_source(coarse_sequential, coarse_width);
  return follow_coarse(full_costs(image, significance, options), count, coarse, coarse_width,
                       static_cast<int>(coarse[0].size()), job, 0.0);
}

}  // namespace retarget::detail
