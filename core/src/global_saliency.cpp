// Global saliency of the NT-region: manifold ranking on a super-pixel graph (Yang et al. 2013) and a
// hierarchical contrast saliency in the spirit of Yan et al. 2013, chosen by the NT-region's area.
// The linear algebra (a dense SPD inverse for the ranking, a sparse SPD solve for the hierarchy)
// is Eigen's and stays inside this file.
#include "retarget/global_saliency.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <eigen3/Eigen/Dense>
#include <eigen3/Eigen/Sparse>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>
#include <string>
#include <vector>

#include "cv_bridge.hpp"
#include "dominant_colours.hpp"
#include "retarget/error.hpp"

namespace retarget {

namespace {

// Per-super-pixel statistics: pixel count, mean colour (Lab / 100), centroid and mean location
// prior in [0,1] coordinates, which image sides it touches, and its neighbours (4-connected).
struct Regions {
  int n = 0;
  std::vector<double> area, l, a, b, cx, cy, prior;
  std::vector<std::uint8_t> sides;  // bit 0 top, 1 bottom, 2 left, 3 right
  std::vector<std::vector<int>> adjacent;
};

Regions region_stats(const cv::Mat& lab, const Superpixels& sp, float lambda) {
  Regions r;
  r.n = sp.count;
  const std::size_t n = static_cast<std::size_t>(r.n);
  r.area.assign(n, 0.0);
  r.l.assign(n, 0.0);
  r.a.assign(n, 0.0);
  r.b.assign(n, 0.0);
  r.cx.assign(n, 0.0);
  r.cy.assign(n, 0.0);
  r.prior.assign(n, 0.0);
  r.sides.assign(n, 0);
  r.adjacent.assign(n, {});
  const int w = lab.cols, h = lab.rows;
  const double sx = 1.0 / std::max(1, w - 1), sy = 1.0 / std::max(1, h - 1);
  auto link = [&](int i, int j) {
    auto& v = r.adjacent[static_cast<std::size_t>(i)];
    if (std::find(v.begin(), v.end(), j) == v.end()) v.push_back(j);
  };
  for (int y = 0; y < h; ++y) {
    const std::uint16_t* lr = sp.labels.row<std::uint16_t>(y);
    const std::uint16_t* down = y + 1 < h ? sp.labels.row<std::uint16_t>(y + 1) : nullptr;
    const float* px = lab.ptr<float>(y);
    const double yn = y * sy;
    for (int x = 0; x < w; ++x) {
      const int i = lr[x];
      if (i >= r.n) continue;
      const std::size_t k = static_cast<std::size_t>(i);
      const double xn = x * sx;
      r.area[k] += 1.0;
      r.l[k] += px[3 * x] / 100.0;
      r.a[k] += px[3 * x + 1] / 100.0;
      r.b[k] += px[3 * x + 2] / 100.0;
      r.cx[k] += xn;
      r.cy[k] += yn;
      r.prior[k] += std::exp(-lambda * ((xn - 0.5) * (xn - 0.5) + (yn - 0.5) * (yn - 0.5)));
      if (y == 0) r.sides[k] |= 1;
      if (y == h - 1) r.sides[k] |= 2;
      if (x == 0) r.sides[k] |= 4;
      if (x == w - 1) r.sides[k] |= 8;
      if (x + 1 < w && lr[x + 1] != i && lr[x + 1] < r.n) link(i, lr[x + 1]), link(lr[x + 1], i);
      if (down && down[x] != i && down[x] < r.n) link(i, down[x]), link(down[x], i);
    }
  }
  for (std::size_t k = 0; k < n; ++k) {
    const double m = r.area[k] > 0.0 ? 1.0 / r.area[k] : 0.0;
    r.l[k] *= m, r.a[k] *= m, r.b[k] *= m, r.cx[k] *= m, r.cy[k] *= m, r.prior[k] *= m;
  }
  return r;
}

double colour_distance(const Regions& r, int i, int j) {
  const std::size_t a = static_cast<std::size_t>(i), b = static_cast<std::size_t>(j);
  const double dl = r.l[a] - r.l[b], da = r.a[a] - r.a[b], db = r.b[a] - r.b[b];
  return std::sqrt(dl * dl + da * da + db * db);
}

// Min-max normalization to [0,1] (all zero when constant).
void normalize(std::vector<double>& v) {
  if (v.empty()) return;
  const auto [lo, hi] = std::minmax_element(v.begin(), v.end());
  const double a = *lo, span = *hi - *lo;
  for (double& x : v) x = span > 1e-12 ? (x - a) / span : 0.0;
}

Image paint(const Superpixels& sp, const std::vector<double>& value) {
  Image out(sp.labels.width(), sp.labels.height(), 1, SampleType::f32);
  for (int y = 0; y < out.height(); ++y) {
    const std::uint16_t* l = sp.labels.row<std::uint16_t>(y);
    float* o = out.row<float>(y);
    for (int x = 0; x < out.width(); ++x) o[x] = l[x] < value.size() ? static_cast<float>(value[l[x]]) : 0.0f;
  }
  return out;
}

void check_superpixels(const Image& photo, const Superpixels& sp, const char* what) {
  if (photo.empty()) throw Error(ErrorKind::usage, std::string(what) + " needs a non-empty photo");
  if (sp.labels.empty() || sp.labels.type() != SampleType::u16 || sp.labels.channels() != 1 ||
      sp.labels.width() != photo.width() || sp.labels.height() != photo.height() || sp.count < 1)
    throw Error(ErrorKind::usage,
                std::string(what) + " needs 1-channel u16 super-pixel labels of the photo's " +
                    std::to_string(photo.width()) + "x" + std::to_string(photo.height()) + " size");
}

void check_tmask(const Image& photo, const Image& tmask) {
  if (tmask.empty()) return;
  if (tmask.channels() != 1 || tmask.type() != SampleType::u8 || tmask.width() != photo.width() ||
      tmask.height() != photo.height())
    throw Error(ErrorKind::usage, "T-mask must be 1-channel u8 of the photo's size " +
                                      std::to_string(photo.width()) + "x" + std::to_string(photo.height()));
}

}  // namespace

const char* to_string(GlobalMethod method) {
  return method == GlobalMethod::manifold_ranking ? "manifold_ranking" : "hierarchical";
}

GlobalMethod choose_global_method(const Image& tmask, const GlobalSaliencyOptions& options) {
  if (options.force) return options.forced;
  if (tmask.empty()) return GlobalMethod::manifold_ranking;
  if (tmask.channels() != 1 || tmask.type() != SampleType::u8)
    throw Error(ErrorKind::usage, "T-mask must be a 1-channel u8 image");
  std::size_t nt = 0;
  for (int y = 0; y < tmask.height(); ++y) {
    const std::uint8_t* m = tmask.row<std::uint8_t>(y);
    for (int x = 0; x < tmask.width(); ++x) nt += m[x] == 0;
  }
  const double fraction = static_cast<double>(nt) / (static_cast<double>(tmask.width()) * tmask.height());
  // The paper: Yan et al.'s hierarchical method "if the area of NT-region is less than 30%". The
  // tolerance absorbs the float threshold (0.3f is a little above 0.3), so exactly 30% ranks.
  return fraction + 1e-6 >= options.ranking_min_nt_fraction ? GlobalMethod::manifold_ranking
                                                            : GlobalMethod::hierarchical;
}

Image manifold_ranking_saliency(const Image& photo, const Superpixels& sp,
                                const ManifoldRankingOptions& options) {
  check_superpixels(photo, sp, "manifold ranking");
  if (sp.count < 2) throw Error(ErrorKind::usage, "manifold ranking needs at least 2 super-pixels");
  if (!(options.alpha > 0.0f && options.alpha < 1.0f) || !(options.sigma2 > 0.0f))
    throw Error(ErrorKind::usage, "manifold ranking needs 0 < alpha < 1 and sigma2 > 0");
  const Image lab = detail::to_lab(photo);
  const Regions r = region_stats(detail::as_mat(lab), sp, 0.0f);
  const int n = r.n;

  // Edges: the 2-ring of every node, and every pair of border nodes (the closed loop), which
  // makes the four sides one connected background and shortens the geodesics along it.
  std::vector<std::vector<int>> nbr(static_cast<std::size_t>(n));
  std::vector<char> mark(static_cast<std::size_t>(n), 0);
  std::vector<int> border;
  for (int i = 0; i < n; ++i)
    if (r.sides[static_cast<std::size_t>(i)]) border.push_back(i);
  for (int i = 0; i < n; ++i) {
    auto& v = nbr[static_cast<std::size_t>(i)];
    auto add = [&](int j) {
      if (j != i && !mark[static_cast<std::size_t>(j)]) mark[static_cast<std::size_t>(j)] = 1, v.push_back(j);
    };
    for (int j : r.adjacent[static_cast<std::size_t>(i)]) {
      add(j);
      for (int k : r.adjacent[static_cast<std::size_t>(j)]) add(k);
    }
    if (r.sides[static_cast<std::size_t>(i)])
      for (int j : border) add(j);
    for (int j : v) mark[static_cast<std::size_t>(j)] = 0;
  }
  double dmin = 1e300, dmax = 0.0;
  for (int i = 0; i < n; ++i)
    for (int j : nbr[static_cast<std::size_t>(i)]) {
      const double d = colour_distance(r, i, j);
      dmin = std::min(dmin, d), dmax = std::max(dmax, d);
    }
  const double span = dmax > dmin ? dmax - dmin : 1.0;

  Eigen::MatrixXd m = Eigen::MatrixXd::Zero(n, n);  // D - alpha W
  for (int i = 0; i < n; ++i) {
    double degree = 0.0;
    for (int j : nbr[static_cast<std::size_t>(i)]) {
      const double wij = std::exp(-(colour_distance(r, i, j) - dmin) / span / options.sigma2);
      m(i, j) = -options.alpha * wij;
      degree += wij;
    }
    // An isolated node (a one-super-pixel image) still needs a positive pivot.
    m(i, i) = degree > 0.0 ? degree : 1.0;
  }
  // D - alpha W is symmetric and strictly diagonally dominant, so Cholesky applies. The ranking
  // is A y with A = (D - alpha W)^-1 and A's diagonal set to zero; A y comes from the factor, and
  // diag(A)_i = ||column i of L^-1||^2, so the full inverse is never formed.
  const Eigen::LLT<Eigen::MatrixXd> llt(m);
  if (llt.info() != Eigen::Success)
    throw Error(ErrorKind::internal, "manifold ranking: factorization failed");
  Eigen::MatrixXd l_inv = Eigen::MatrixXd::Identity(n, n);
  llt.matrixL().solveInPlace(l_inv);
  const Eigen::VectorXd diag = l_inv.colwise().squaredNorm().transpose();

  auto rank = [&](const std::vector<char>& query) {
    Eigen::VectorXd y = Eigen::VectorXd::Zero(n);
    for (int i = 0; i < n; ++i) y(i) = query[static_cast<std::size_t>(i)] ? 1.0 : 0.0;
    const Eigen::VectorXd f = llt.solve(y) - diag.cwiseProduct(y);
    std::vector<double> v(f.data(), f.data() + n);
    normalize(v);
    return v;
  };

  // Stage 1: background queries from each side.
  std::vector<double> sbq(static_cast<std::size_t>(n), 1.0);
  for (int side = 0; side < 4; ++side) {
    std::vector<char> q(static_cast<std::size_t>(n), 0);
    bool any = false;
    for (int i = 0; i < n; ++i)
      if (r.sides[static_cast<std::size_t>(i)] & (1 << side)) q[static_cast<std::size_t>(i)] = 1, any = true;
    if (!any) continue;
    const std::vector<double> f = rank(q);
    for (int i = 0; i < n; ++i) sbq[static_cast<std::size_t>(i)] *= 1.0 - f[static_cast<std::size_t>(i)];
  }
  normalize(sbq);
  // Stage 2: foreground queries where the stage-1 saliency is above its mean.
  double mean = 0.0;
  for (double v : sbq) mean += v;
  mean /= n;
  std::vector<char> fg(static_cast<std::size_t>(n), 0);
  bool any = false;
  for (int i = 0; i < n; ++i)
    if (sbq[static_cast<std::size_t>(i)] > mean) fg[static_cast<std::size_t>(i)] = 1, any = true;
  const std::vector<double> s = any ? rank(fg) : sbq;
  return paint(sp, s);
}

Image hierarchical_saliency(const Image& photo, const std::vector<const Superpixels*>& layers,
                            const HierarchicalOptions& options) {
  if (layers.empty()) throw Error(ErrorKind::usage, "hierarchical saliency needs at least one layer");
  for (const Superpixels* sp : layers) {
    if (!sp) throw Error(ErrorKind::usage, "hierarchical saliency got a null layer");
    check_superpixels(photo, *sp, "hierarchical saliency");
  }
  if (!(options.sigma_s2 > 0.0f) || !(options.lambda >= 0.0f) || !(options.consistency >= 0.0f))
    throw Error(ErrorKind::usage, "hierarchical saliency needs sigma_s2 > 0, lambda >= 0, consistency >= 0");
  const Image lab_image = detail::to_lab(photo);
  const cv::Mat lab = detail::as_mat(lab_image);
  const double total = static_cast<double>(photo.width()) * photo.height();

  // Per layer: contrast times location prior, normalized to [0,1].
  const std::size_t nl = layers.size();
  std::vector<std::vector<double>> single(nl);
  std::vector<int> offset(nl + 1, 0);
  for (std::size_t l = 0; l < nl; ++l) {
    const Regions r = region_stats(lab, *layers[l], options.lambda);
    std::vector<double>& s = single[l];
    s.assign(static_cast<std::size_t>(r.n), 0.0);
    cv::parallel_for_(cv::Range(0, r.n), [&](const cv::Range& range) {
      for (int i = range.start; i < range.end; ++i) {
        const std::size_t a = static_cast<std::size_t>(i);
        if (r.area[a] <= 0.0) continue;
        double c = 0.0;
        for (int j = 0; j < r.n; ++j) {
          const std::size_t b = static_cast<std::size_t>(j);
          if (j == i || r.area[b] <= 0.0) continue;
          const double dx = r.cx[a] - r.cx[b], dy = r.cy[a] - r.cy[b];
          const double dl = r.l[a] - r.l[b], da = r.a[a] - r.a[b], db = r.b[a] - r.b[b];
          c += r.area[b] / total * std::exp(-(dx * dx + dy * dy) / options.sigma_s2) *
               (dl * dl + da * da + db * db);
        }
        s[a] = c * r.prior[a];
      }
    });
    normalize(s);
    offset[l + 1] = offset[l] + r.n;
  }

  // Tree links: each region to the next coarser layer's region it overlaps most.
  using Triplet = Eigen::Triplet<double>;
  std::vector<Triplet> t;
  Eigen::VectorXd rhs(offset[nl]);
  std::vector<double> diag(static_cast<std::size_t>(offset[nl]), 1.0);  // beta = 1
  for (std::size_t l = 0; l < nl; ++l)
    for (std::size_t i = 0; i < single[l].size(); ++i) rhs(offset[l] + static_cast<int>(i)) = single[l][i];
  const double lam = options.consistency;
  for (std::size_t l = 0; l + 1 < nl; ++l) {
    const int nc = layers[l]->count, np = layers[l + 1]->count;
    std::vector<int> overlap(static_cast<std::size_t>(nc) * np, 0);
    for (int y = 0; y < photo.height(); ++y) {
      const std::uint16_t* c = layers[l]->labels.row<std::uint16_t>(y);
      const std::uint16_t* p = layers[l + 1]->labels.row<std::uint16_t>(y);
      for (int x = 0; x < photo.width(); ++x)
        if (c[x] < nc && p[x] < np) ++overlap[static_cast<std::size_t>(c[x]) * np + p[x]];
    }
    for (int i = 0; i < nc; ++i) {
      const int* row = overlap.data() + static_cast<std::size_t>(i) * np;
      const int parent = static_cast<int>(std::max_element(row, row + np) - row);
      if (row[parent] == 0) continue;
      const int a = offset[l] + i, b = offset[l + 1] + parent;
      t.emplace_back(a, b, -lam);
      t.emplace_back(b, a, -lam);
      diag[static_cast<std::size_t>(a)] += lam;
      diag[static_cast<std::size_t>(b)] += lam;
    }
  }
  for (int i = 0; i < offset[nl]; ++i) t.emplace_back(i, i, diag[static_cast<std::size_t>(i)]);
  Eigen::SparseMatrix<double> m(offset[nl], offset[nl]);
  m.setFromTriplets(t.begin(), t.end());
  Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>> solver(m);
  if (solver.info() != Eigen::Success)
    throw Error(ErrorKind::internal, "hierarchical saliency: solve failed");
  const Eigen::VectorXd s = solver.solve(rhs);
  std::vector<double> finest(s.data(), s.data() + offset[1]);
  normalize(finest);
  return paint(*layers[0], finest);
}

Image global_saliency(const Image& photo, const Image& tmask, const GlobalSaliencyOptions& options,
                      GlobalMethod* used, const JobControl& job) {
  if (photo.empty()) throw Error(ErrorKind::usage, "global saliency needs a non-empty photo");
  check_tmask(photo, tmask);
  const GlobalMethod method = choose_global_method(tmask, options);
  if (used) *used = method;
  job.check_cancel();
  SlicOptions so = options.slic;
  if (method == GlobalMethod::manifold_ranking) {
    so.superpixels = options.ranking_superpixels;
    const Superpixels sp = slic(photo, so, job);
    job.check_cancel();
    return manifold_ranking_saliency(photo, sp, options.ranking);
  }
  if (options.hierarchy_superpixels.empty())
    throw Error(ErrorKind::usage, "hierarchical saliency needs at least one super-pixel scale");
  std::vector<Superpixels> layers;
  for (int m : options.hierarchy_superpixels) {
    job.check_cancel();
    so.superpixels = m;
    layers.push_back(slic(photo, so, job));
    job.check_cancel();
  }
  std::vector<const Superpixels*> ptrs;
  for (const Superpixels& sp : layers) ptrs.push_back(&sp);
  return hierarchical_saliency(photo, ptrs, options.hierarchical);
}

}  // namespace retarget
