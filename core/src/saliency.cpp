// Texture saliency of the T-region (paper 3.3: U_i of Eq. 2, the unnumbered H_i and S_i, and the refinement
// S~_i), the combination with the global saliency into one significance map, and the whole stage in one call
// sharing the super-pixels and Gabor responses.
#include "retarget/saliency.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>
#include <string>
#include <vector>

#include "cv_bridge.hpp"
#include "dominant_colours.hpp"
#include "retarget/error.hpp"
#include "retarget/gabor.hpp"

namespace retarget {

namespace {

void check_inputs(const Image& photo, const Image& tmask) {
  if (photo.empty()) throw Error(ErrorKind::usage, "saliency needs a non-empty photo");
  if (tmask.channels() != 1 || tmask.type() != SampleType::u8 || tmask.width() != photo.width() ||
      tmask.height() != photo.height())
    throw Error(ErrorKind::usage, "T-mask must be 1-channel u8 of the photo's size " +
                                      std::to_string(photo.width()) + "x" + std::to_string(photo.height()));
}

std::size_t count_nonzero(const Image& mask) {
  std::size_t n = 0;
  for (int y = 0; y < mask.height(); ++y) {
    const std::uint8_t* m = mask.row<std::uint8_t>(y);
    for (int x = 0; x < mask.width(); ++x) n += m[x] != 0;
  }
  return n;
}

// Colour dimensions spanning less than this (CIELAB units) across the T patches are not stretched
// to [0,1]: the chroma of a grey texture is JPEG noise, not a feature.
constexpr float kMinColourSpan = 10.0f;

// Statistics of one super-pixel scale over the T-pixels: T count w, total count, mean Lab, T
// centroid and mean centre prior, in [0,1] image coordinates.
struct PatchStats {
  int n = 0;
  std::vector<double> t_count, all_count, l, a, b, cx, cy, prior;
  std::vector<std::vector<int>> adjacent;  // 4-connected neighbours (any pixels)
};

PatchStats patch_stats(const cv::Mat& lab, const Image& tmask, const Superpixels& sp, double lambda) {
  PatchStats s;
  s.n = sp.count;
  const std::size_t n = static_cast<std::size_t>(s.n);
  for (auto* v : {&s.t_count, &s.all_count, &s.l, &s.a, &s.b, &s.cx, &s.cy, &s.prior}) v->assign(n, 0.0);
  s.adjacent.assign(n, {});
  const int w = lab.cols, h = lab.rows;
  const double sx = 1.0 / std::max(1, w - 1), sy = 1.0 / std::max(1, h - 1);
  // Eq. H_i's exp(-lambda ||x_j - x_c||^2) (x_c the image centre) factors into x and y tables.
  std::vector<double> px_prior(static_cast<std::size_t>(w)), py_prior(static_cast<std::size_t>(h));
  for (int x = 0; x < w; ++x)
    px_prior[static_cast<std::size_t>(x)] = std::exp(-lambda * (x * sx - 0.5) * (x * sx - 0.5));
  for (int y = 0; y < h; ++y)
    py_prior[static_cast<std::size_t>(y)] = std::exp(-lambda * (y * sy - 0.5) * (y * sy - 0.5));
  auto link = [&](int i, int j) {
    auto& v = s.adjacent[static_cast<std::size_t>(i)];
    if (std::find(v.begin(), v.end(), j) == v.end()) v.push_back(j);
  };
  for (int y = 0; y < h; ++y) {
    const std::uint16_t* lr = sp.labels.row<std::uint16_t>(y);
    const std::uint16_t* down = y + 1 < h ? sp.labels.row<std::uint16_t>(y + 1) : nullptr;
    const std::uint8_t* m = tmask.row<std::uint8_t>(y);
    const float* px = lab.ptr<float>(y);
    const double yn = y * sy, py = py_prior[static_cast<std::size_t>(y)];
    for (int x = 0; x < w; ++x) {
      const int i = lr[x];
      if (i >= s.n) continue;
      if (x + 1 < w && lr[x + 1] != i && lr[x + 1] < s.n) link(i, lr[x + 1]), link(lr[x + 1], i);
      if (down && down[x] != i && down[x] < s.n) link(i, down[x]), link(down[x], i);
      const std::size_t k = static_cast<std::size_t>(i);
      s.all_count[k] += 1.0;
      if (!m[x]) continue;
      s.t_count[k] += 1.0;
      s.l[k] += px[3 * x];
      s.a[k] += px[3 * x + 1];
      s.b[k] += px[3 * x + 2];
      s.cx[k] += x * sx;
      s.cy[k] += yn;
      s.prior[k] += px_prior[static_cast<std::size_t>(x)] * py;
    }
  }
  for (std::size_t k = 0; k < n; ++k) {
    const double m = s.t_count[k] > 0.0 ? 1.0 / s.t_count[k] : 0.0;
    s.l[k] *= m, s.a[k] *= m, s.b[k] *= m, s.cx[k] *= m, s.cy[k] *= m, s.prior[k] *= m;
  }
  return s;
}

// Per-dimension min-max normalization of `dims`-wide rows (only the listed rows), in place. A span
// below min_span is widened to it, so that near-constant dimensions are not stretched to [0,1].
void normalize_columns(std::vector<float>& rows, int dims, const std::vector<int>& which, float min_span) {
  for (int d = 0; d < dims; ++d) {
    float lo = std::numeric_limits<float>::max(), hi = std::numeric_limits<float>::lowest();
    for (int i : which) {
      const float v = rows[static_cast<std::size_t>(i) * dims + d];
      lo = std::min(lo, v), hi = std::max(hi, v);
    }
    const float span = std::max(hi - lo, min_span);
    for (int i : which) {
      float& v = rows[static_cast<std::size_t>(i) * dims + d];
      v = span > 0.0f ? (v - lo) / span : 0.0f;
    }
  }
}

// Patch saliency S_i = U_i * H_i at one scale, normalized to max 1 (U_i of Eq. 2, H_i, S_i).
std::vector<double> patch_saliency(const PatchStats& st, const PatchFeatures& g,
                                   const TextureSaliencyOptions& o) {
  const int n = st.n;
  std::vector<int> t_patches;
  for (int i = 0; i < n; ++i)
    if (st.t_count[static_cast<std::size_t>(i)] > 0.0) t_patches.push_back(i);
  const int nt = static_cast<int>(t_patches.size());
  const int dg = g.dims, dims = 3 + dg;
  // Features of the T patches, "normalized to [0,1]" per dimension (min-max over the T patches),
  // so that a plain squared distance over the 3 + 48 dimensions is ||dC||^2 + ||dG||^2.
  std::vector<float> colour(static_cast<std::size_t>(n) * 3), texture(static_cast<std::size_t>(n) * dg);
  for (int i : t_patches) {
    const std::size_t k = static_cast<std::size_t>(i);
    colour[k * 3] = static_cast<float>(st.l[k]);
    colour[k * 3 + 1] = static_cast<float>(st.a[k]);
    colour[k * 3 + 2] = static_cast<float>(st.b[k]);
    std::copy_n(g[i], dg, texture.data() + k * dg);
  }
  normalize_columns(colour, 3, t_patches, kMinColourSpan);
  normalize_columns(texture, dg, t_patches, 0.0f);
  // Dimension-major copies over the T patches, so the inner loops run over contiguous j.
  std::vector<float> f(static_cast<std::size_t>(dims) * nt), cx(static_cast<std::size_t>(nt)),
      cy(static_cast<std::size_t>(nt)), wj(static_cast<std::size_t>(nt));
  for (int jj = 0; jj < nt; ++jj) {
    const std::size_t j = static_cast<std::size_t>(t_patches[static_cast<std::size_t>(jj)]);
    for (int d = 0; d < 3; ++d) f[static_cast<std::size_t>(d) * nt + jj] = colour[j * 3 + d];
    for (int d = 0; d < dg; ++d) f[static_cast<std::size_t>(3 + d) * nt + jj] = texture[j * dg + d];
    cx[static_cast<std::size_t>(jj)] = static_cast<float>(st.cx[j]);
    cy[static_cast<std::size_t>(jj)] = static_cast<float>(st.cy[j]);
    wj[static_cast<std::size_t>(jj)] = static_cast<float>(st.t_count[j]);
  }

  std::vector<double> s(static_cast<std::size_t>(n), 0.0);
  const float inv_s2 = 1.0f / o.sigma_s2;
  cv::parallel_for_(cv::Range(0, nt), [&](const cv::Range& range) {
    std::vector<float> acc(static_cast<std::size_t>(nt));
    for (int ii = range.start; ii < range.end; ++ii) {
      std::fill(acc.begin(), acc.end(), 0.0f);
      for (int d = 0; d < dims; ++d) {
        const float* row = f.data() + static_cast<std::size_t>(d) * nt;
        const float fi = row[ii];
        for (int jj = 0; jj < nt; ++jj) {
          const float t = fi - row[jj];
          acc[static_cast<std::size_t>(jj)] += t * t;
        }
      }
      // Eq. U_i; the j = i term vanishes (zero distance).
      const float xi = cx[static_cast<std::size_t>(ii)], yi = cy[static_cast<std::size_t>(ii)];
      double u = 0.0;
      for (int jj = 0; jj < nt; ++jj) {
        const std::size_t j = static_cast<std::size_t>(jj);
        const float dx = xi - cx[j], dy = yi - cy[j];
        u += wj[j] * std::exp(-(dx * dx + dy * dy) * inv_s2) * acc[j];
      }
      const std::size_t i = static_cast<std::size_t>(t_patches[static_cast<std::size_t>(ii)]);
      u *= st.t_count[i] / st.all_count[i];
      s[i] = u * st.prior[i];  // eq. S_i = U_i H_i
    }
  });
  const double mx = *std::max_element(s.begin(), s.end());
  if (mx > 0.0)
    for (double& v : s) v /= mx;
  return s;
}

// Eq. S~_i: each T-pixel gathers the coarse saliency of the finest-scale super-pixels in its
// 2-ring, weighted by a Gaussian of colour, Gabor and position differences (units documented in
// saliency.hpp). Returns the refined map (0 outside T).
Image refine(const cv::Mat& lab, const Image& tmask, const Superpixels& sp, const PatchStats& st,
             const PatchFeatures& g, const GaborResponses& responses, const Image& coarse, float sigma,
             const JobControl& job) {
  const int w = lab.cols, h = lab.rows, n = st.n, nr = responses.size();
  const double long_side = std::max(w, h);
  // Element saliency: the mean coarse saliency over each super-pixel's T-pixels.
  std::vector<double> value(static_cast<std::size_t>(n), 0.0);
  for (int y = 0; y < h; ++y) {
    const std::uint16_t* l = sp.labels.row<std::uint16_t>(y);
    const std::uint8_t* m = tmask.row<std::uint8_t>(y);
    const float* c = coarse.row<float>(y);
    for (int x = 0; x < w; ++x)
      if (m[x] && l[x] < n) value[l[x]] += c[x];
  }
  for (std::size_t i = 0; i < value.size(); ++i)
    if (st.t_count[i] > 0.0) value[i] /= st.t_count[i];

  // Gabor magnitudes in percent of their range over the T super-pixels, RMS over the filters:
  // g' = (g - lo) * scale with scale = 100 / (span * sqrt(nr)).
  std::vector<float> lo(static_cast<std::size_t>(nr), 0.0f), scale(static_cast<std::size_t>(nr), 0.0f);
  for (int d = 0; d < nr; ++d) {
    float a = std::numeric_limits<float>::max(), b = std::numeric_limits<float>::lowest();
    for (int i = 0; i < n; ++i)
      if (st.t_count[static_cast<std::size_t>(i)] > 0.0) a = std::min(a, g[i][d]), b = std::max(b, g[i][d]);
    lo[static_cast<std::size_t>(d)] = a;
    scale[static_cast<std::size_t>(d)] =
        b > a ? 100.0f / ((b - a) * std::sqrt(static_cast<float>(nr))) : 0.0f;
  }
  // Element features, 3 + nr + 2 each: Lab, scaled Gabor means, position in percent.
  const int dims = 3 + nr + 2;
  std::vector<float> feat(static_cast<std::size_t>(n) * dims, 0.0f);
  const double sx = 100.0 / long_side * std::max(1, w - 1), sy = 100.0 / long_side * std::max(1, h - 1);
  for (int i = 0; i < n; ++i) {
    const std::size_t k = static_cast<std::size_t>(i);
    float* f = feat.data() + k * dims;
    f[0] = static_cast<float>(st.l[k]), f[1] = static_cast<float>(st.a[k]),
    f[2] = static_cast<float>(st.b[k]);
    for (int d = 0; d < nr; ++d)
      f[3 + d] = (g[i][d] - lo[static_cast<std::size_t>(d)]) * scale[static_cast<std::size_t>(d)];
    f[3 + nr] = static_cast<float>(st.cx[k] * sx);
    f[4 + nr] = static_cast<float>(st.cy[k] * sy);
  }
  // Per super-pixel, its 2-ring of T super-pixels (itself included) as a dimension-major block of
  // -2 f_q / (2 sigma) and the constant ||f_q||^2 / (2 sigma): the exponent of neighbour q for a
  // pixel p is then (||p||^2 + ||f_q||^2 - 2 p.f_q) / (2 sigma), whose ||p||^2 is common to all q and
  // cancels in the normalized weights. Inner loops run over q, contiguous.
  struct Ring {
    std::vector<int> members;
    std::vector<float> block;  // dims x size
    std::vector<float> bias;   // size
  };
  std::vector<Ring> rings(static_cast<std::size_t>(n));
  const float inv = 1.0f / (2.0f * sigma);
  {
    std::vector<char> mark(static_cast<std::size_t>(n), 0);
    for (int i = 0; i < n; ++i) {
      Ring& r = rings[static_cast<std::size_t>(i)];
      if (st.t_count[static_cast<std::size_t>(i)] <= 0.0) continue;
      auto add = [&](int j) {
        if (!mark[static_cast<std::size_t>(j)] && st.t_count[static_cast<std::size_t>(j)] > 0.0)
          mark[static_cast<std::size_t>(j)] = 1, r.members.push_back(j);
      };
      add(i);
      for (int j : st.adjacent[static_cast<std::size_t>(i)]) {
        add(j);
        for (int k : st.adjacent[static_cast<std::size_t>(j)]) add(k);
      }
      const std::size_t size = r.members.size();
      r.block.resize(size * dims);
      r.bias.assign(size, 0.0f);
      for (std::size_t q = 0; q < size; ++q) {
        const float* f = feat.data() + static_cast<std::size_t>(r.members[q]) * dims;
        for (int d = 0; d < dims; ++d) {
          r.block[static_cast<std::size_t>(d) * size + q] = -2.0f * inv * f[d];
          r.bias[q] += inv * f[d] * f[d];
        }
      }
      for (int j : r.members) mark[static_cast<std::size_t>(j)] = 0;
    }
  }

  Image out(w, h, 1, SampleType::f32);
  const float px_scale = static_cast<float>(100.0 / long_side);
  cv::parallel_for_(cv::Range(0, h), [&](const cv::Range& range) {
    std::vector<float> gabor(static_cast<std::size_t>(nr) * w), pf(static_cast<std::size_t>(dims)), e;
    for (int y = range.start; y < range.end; ++y) {
      if (job.stop_requested()) return;  // rethrown as Error(cancelled) below
      const std::uint8_t* m = tmask.row<std::uint8_t>(y);
      const std::uint16_t* l = sp.labels.row<std::uint16_t>(y);
      const float* px = lab.ptr<float>(y);
      float* o = out.row<float>(y);
      for (int d = 0; d < nr; ++d) responses.sample_row(d, y, gabor.data() + static_cast<std::size_t>(d) * w);
      for (int x = 0; x < w; ++x) {
        if (!m[x] || l[x] >= n) continue;
        pf[0] = px[3 * x], pf[1] = px[3 * x + 1], pf[2] = px[3 * x + 2];
        for (int d = 0; d < nr; ++d) {
          const std::size_t k = static_cast<std::size_t>(d);
          pf[3 + k] = (gabor[k * w + x] - lo[k]) * scale[k];
        }
        pf[3 + static_cast<std::size_t>(nr)] = x * px_scale;
        pf[4 + static_cast<std::size_t>(nr)] = y * px_scale;
        const Ring& r = rings[l[x]];
        const std::size_t size = r.members.size();
        e.assign(r.bias.begin(), r.bias.end());
        for (int d = 0; d < dims; ++d) {
          const float p = pf[static_cast<std::size_t>(d)];
          const float* b = r.block.data() + static_cast<std::size_t>(d) * size;
          for (std::size_t q = 0; q < size; ++q) e[q] += p * b[q];
        }
        const float emin = *std::min_element(e.begin(), e.end());
        // Shifted by the smallest exponent: the weights' ratios are exact and Z never underflows;
        // terms below e^-20 of the largest are dropped.
        float z = 0.0f, acc = 0.0f;
        for (std::size_t q = 0; q < size; ++q) {
          const float t = emin - e[q];
          if (t < -20.0f) continue;
          const float wq = std::exp(t);
          z += wq;
          acc += wq * static_cast<float>(value[static_cast<std::size_t>(r.members[q])]);
        }
        o[x] = acc / z;
      }
    }
  });
  return out;
}

// Rescales the T part of a map to [0,1] (min-max over T), zero outside.
void normalize_in_mask(Image& map, const Image& tmask) {
  float lo = std::numeric_limits<float>::max(), hi = std::numeric_limits<float>::lowest();
  for (int y = 0; y < map.height(); ++y) {
    const std::uint8_t* m = tmask.row<std::uint8_t>(y);
    const float* v = map.row<float>(y);
    for (int x = 0; x < map.width(); ++x)
      if (m[x]) lo = std::min(lo, v[x]), hi = std::max(hi, v[x]);
  }
  const float span = hi - lo;
  for (int y = 0; y < map.height(); ++y) {
    const std::uint8_t* m = tmask.row<std::uint8_t>(y);
    float* v = map.row<float>(y);
    for (int x = 0; x < map.width(); ++x) v[x] = m[x] && span > 0.0f ? (v[x] - lo) / span : 0.0f;
  }
}

void check_texture_options(const TextureSaliencyOptions& o) {
  if (o.scales.empty())
    throw Error(ErrorKind::usage, "texture saliency needs at least one super-pixel scale");
  for (int m : o.scales)
    if (m < 1)
      throw Error(ErrorKind::usage, "texture saliency scale M=" + std::to_string(m) + " must be >= 1");
  if (!(o.sigma_s2 > 0.0f)) throw Error(ErrorKind::usage, "texture saliency sigma_s2 must be > 0");
  if (!(o.lambda >= 0.0f)) throw Error(ErrorKind::usage, "texture saliency lambda must be >= 0");
  if (!(o.refine_sigma > 0.0f)) throw Error(ErrorKind::usage, "texture saliency refine_sigma must be > 0");
}

}  // namespace

const Superpixels* SuperpixelSet::find(int superpixels) const {
  for (std::size_t i = 0; i < requested.size() && i < segmentations.size(); ++i)
    if (requested[i] == superpixels) return &segmentations[i];
  return nullptr;
}

SuperpixelSet make_superpixel_set(const Image& photo, const std::vector<int>& counts, const SlicOptions& base,
                                  const JobControl& job) {
  if (photo.empty()) throw Error(ErrorKind::usage, "super-pixels need a non-empty photo");
  SuperpixelSet set;
  const double pixels = static_cast<double>(photo.width()) * photo.height();
  for (int m : counts) {
    job.check_cancel();
    if (set.find(m)) continue;
    SlicOptions o = base;
    o.superpixels = m;
    // SLIC costs per pixel, not per super-pixel: run coarse scales on a copy halved while the
    // super-pixels stay at least kMinSide pixels across there.
    constexpr double kMinSide = 16.0;
    const double side = m > 0 ? std::sqrt(pixels / m) : 0.0;
    int factor = 1;
    while (side / (2 * factor) >= kMinSide && photo.width() / (2 * factor) >= 8 &&
           photo.height() / (2 * factor) >= 8)
      factor *= 2;
    if (factor == 1) {
      set.segmentations.push_back(slic(photo, o, job));
    } else {
      const cv::Size small((photo.width() + factor / 2) / factor, (photo.height() + factor / 2) / factor);
      cv::Mat reduced;
      cv::resize(detail::as_mat(photo), reduced, small, 0.0, 0.0, cv::INTER_AREA);
      Superpixels sp = slic(detail::to_image(reduced), o, job);
      cv::Mat labels;
      cv::resize(detail::as_mat(sp.labels), labels, cv::Size(photo.width(), photo.height()), 0.0, 0.0,
                 cv::INTER_NEAREST);
      sp.labels = detail::to_image(labels);
      set.segmentations.push_back(std::move(sp));
    }
    set.requested.push_back(m);
    job.check_cancel();
  }
  return set;
}

Image texture_saliency(const Image& photo, const Image& tmask, const TextureSaliencyOptions& options,
                       const JobControl& job) {
  check_inputs(photo, tmask);
  check_texture_options(options);
  if (count_nonzero(tmask) == 0) return Image(photo.width(), photo.height(), 1, SampleType::f32);
  return texture_saliency(photo, tmask, make_superpixel_set(photo, options.scales, options.slic, job),
                          options, job);
}

Image texture_saliency(const Image& photo, const Image& tmask, const SuperpixelSet& superpixels,
                       const TextureSaliencyOptions& options, const JobControl& job) {
  check_inputs(photo, tmask);
  check_texture_options(options);
  const int w = photo.width(), h = photo.height();
  Image coarse(w, h, 1, SampleType::f32);
  if (count_nonzero(tmask) == 0) return coarse;
  std::vector<const Superpixels*> scales;
  for (int m : options.scales) {
    const Superpixels* sp = superpixels.find(m);
    if (!sp)
      throw Error(ErrorKind::usage, "texture saliency: no super-pixels for scale M=" + std::to_string(m));
    if (sp->labels.width() != w || sp->labels.height() != h || sp->labels.type() != SampleType::u16)
      throw Error(ErrorKind::usage, "texture saliency: super-pixels for M=" + std::to_string(m) +
                                        " do not match the photo's size");
    scales.push_back(sp);
  }

  const Image lab_image = detail::to_lab(photo);
  const cv::Mat lab = detail::as_mat(lab_image);
  // Gabor filtering on lightness (L / 100, in [0,1]), once for all scales.
  Image grey(w, h, 1, SampleType::f32);
  cv::extractChannel(lab, detail::as_mat(grey), 0);
  detail::as_mat(grey) *= 1.0 / 100.0;
  const GaborBank bank =
      make_gabor_bank(options.gabor_frequencies, options.gabor_orientations, options.gabor_max_frequency);
  const GaborResponses responses = gabor_filter(grey, bank, job);
  job.report({"significance", 0, 0, 0.0, 0.3});

  // The finest scale also drives the refinement.
  std::size_t finest = 0;
  for (std::size_t s = 1; s < scales.size(); ++s)
    if (scales[s]->count > scales[finest]->count) finest = s;
  PatchStats finest_stats;
  PatchFeatures finest_features;
  std::vector<PatchFeatures> features = gabor_patch_features(responses, scales, tmask);
  const float share = 1.0f / static_cast<float>(scales.size());
  for (std::size_t s = 0; s < scales.size(); ++s) {
    const Superpixels& sp = *scales[s];
    PatchStats st = patch_stats(lab, tmask, sp, options.lambda);
    const std::vector<double> sal = patch_saliency(st, features[s], options);
    // "average them pixel by pixel"
    for (int y = 0; y < h; ++y) {
      const std::uint16_t* l = sp.labels.row<std::uint16_t>(y);
      const std::uint8_t* m = tmask.row<std::uint8_t>(y);
      float* c = coarse.row<float>(y);
      for (int x = 0; x < w; ++x)
        if (m[x] && l[x] < sal.size()) c[x] += share * static_cast<float>(sal[l[x]]);
    }
    if (s == finest) finest_stats = std::move(st), finest_features = std::move(features[s]);
    job.check_cancel();
    job.report({"significance", 0, static_cast<int>(s) + 1, 0.0, 0.3 + 0.4 * (s + 1) / scales.size()});
  }
  Image out = options.refine ? refine(lab, tmask, *scales[finest], finest_stats, finest_features, responses,
                                      coarse, options.refine_sigma, job)
                             : std::move(coarse);
  job.check_cancel();
  normalize_in_mask(out, tmask);
  return out;
}

Image combine_significance(const Image& texture_sal, const Image& global_sal, const Image& tmask,
                           const CombineOptions& options) {
  auto check = [&](const Image& m, const char* what) {
    if (m.empty() || m.channels() != 1 || m.type() != SampleType::f32 || m.width() != tmask.width() ||
        m.height() != tmask.height())
      throw Error(ErrorKind::usage, std::string(what) + " must be a 1-channel f32 map of the T-mask's size " +
                                        std::to_string(tmask.width()) + "x" + std::to_string(tmask.height()));
  };
  if (tmask.empty() || tmask.channels() != 1 || tmask.type() != SampleType::u8)
    throw Error(ErrorKind::usage, "T-mask must be a non-empty 1-channel u8 image");
  check(texture_sal, "texture saliency");
  check(global_sal, "global saliency");
  if (!(options.balance_small_t > 0.0f) || !(options.balance_large_t > 0.0f) ||
      !(options.min_nt_reference >= 0.0f))
    throw Error(ErrorKind::usage, "significance balance factors must be > 0 and min_nt_reference >= 0");
  const int w = tmask.width(), h = tmask.height();
  auto clamp01 = [](float v) { return v > 0.0f ? (v < 1.0f ? v : 1.0f) : 0.0f; };  // NaN -> 0
  double sum_t = 0.0, sum_nt = 0.0, max_t = 0.0;
  std::size_t n_t = 0;
  for (int y = 0; y < h; ++y) {
    const std::uint8_t* m = tmask.row<std::uint8_t>(y);
    const float* t = texture_sal.row<float>(y);
    const float* g = global_sal.row<float>(y);
    for (int x = 0; x < w; ++x) {
      if (m[x]) {
        const double v = clamp01(t[x]);
        sum_t += v, max_t = std::max(max_t, v), ++n_t;
      } else {
        sum_nt += clamp01(g[x]);
      }
    }
  }
  const std::size_t total = static_cast<std::size_t>(w) * h, n_nt = total - n_t;
  double k = 1.0;
  if (n_t > 0 && n_nt > 0 && sum_t > 0.0) {
    const double area_t = static_cast<double>(n_t) / total;
    const double rho = options.balance_small_t + (options.balance_large_t - options.balance_small_t) * area_t;
    const double reference = std::max(sum_nt / n_nt, static_cast<double>(options.min_nt_reference));
    k = rho * reference / (sum_t / n_t);
    if (max_t > 0.0) k = std::min(k, 1.0 / max_t);  // the T part must stay within [0,1]
  }
  Image out(w, h, 1, SampleType::f32);
  const float lo = 1.0f / 255.0f, span = 253.0f / 255.0f;
  for (int y = 0; y < h; ++y) {
    const std::uint8_t* m = tmask.row<std::uint8_t>(y);
    const float* t = texture_sal.row<float>(y);
    const float* g = global_sal.row<float>(y);
    float* o = out.row<float>(y);
    for (int x = 0; x < w; ++x) {
      const float v = m[x] ? clamp01(static_cast<float>(k * clamp01(t[x]))) : clamp01(g[x]);
      o[x] = lo + span * v;
    }
  }
  return out;
}

SaliencyResult saliency_significance(const Image& photo, const Image& tmask, const SaliencyOptions& options,
                                     const JobControl& job) {
  check_inputs(photo, tmask);
  check_texture_options(options.texture);
  job.check_cancel();
  job.report({"significance", 0, 0, 0.0, 0.0});
  SaliencyResult r;
  r.method = choose_global_method(tmask, options.global);
  const bool has_t = count_nonzero(tmask) > 0;
  // One SLIC per distinct M over everything that will run.
  std::vector<int> counts;
  if (has_t) counts = options.texture.scales;
  if (r.method == GlobalMethod::manifold_ranking)
    counts.push_back(options.global.ranking_superpixels);
  else
    counts.insert(counts.end(), options.global.hierarchy_superpixels.begin(),
                  options.global.hierarchy_superpixels.end());
  // Texture and global saliency take their SLIC settings from their own options; share the
  // segmentations only when those agree, as they do by default.
  const bool same_slic = options.texture.slic.compactness == options.global.slic.compactness &&
                         options.texture.slic.iterations == options.global.slic.iterations;
  SuperpixelSet set = make_superpixel_set(photo,
                                          same_slic ? counts
                                          : has_t   ? options.texture.scales
                                                    : std::vector<int>{},
                                          options.texture.slic, job);
  SuperpixelSet global_set;
  if (!same_slic) {
    std::vector<int> g = r.method == GlobalMethod::manifold_ranking
                             ? std::vector<int>{options.global.ranking_superpixels}
                             : options.global.hierarchy_superpixels;
    global_set = make_superpixel_set(photo, g, options.global.slic, job);
  }
  const SuperpixelSet& gs = same_slic ? set : global_set;
  job.report({"significance", 0, 0, 0.0, 0.2});

  r.texture = has_t ? texture_saliency(photo, tmask, set, options.texture, job)
                    : Image(photo.width(), photo.height(), 1, SampleType::f32);
  if (r.method == GlobalMethod::manifold_ranking) {
    r.global = manifold_ranking_saliency(photo, *gs.find(options.global.ranking_superpixels),
                                         options.global.ranking);
  } else {
    if (options.global.hierarchy_superpixels.empty())
      throw Error(ErrorKind::usage, "hierarchical saliency needs at least one super-pixel scale");
    std::vector<const Superpixels*> layers;
    for (int m : options.global.hierarchy_superpixels) layers.push_back(gs.find(m));
    r.global = hierarchical_saliency(photo, layers, options.global.hierarchical);
  }
  job.check_cancel();
  r.significance = combine_significance(r.texture, r.global, tmask, options.combine);
  job.report({"significance", 0, 0, 0.0, 1.0});
  return r;
}

}  // namespace retarget
