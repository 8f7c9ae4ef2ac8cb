// T-region detection (paper section 3.2): RTV reliability, iterative threshold, super-pixel vote,
// graph-cut refinement, and a fast guided-filter upsampling of the mask to the photo's size.
//
// Sections: working image | reliability | threshold | vote | graph cut | upsampling | pipeline.
#include "retarget/texture.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <opencv2/imgproc.hpp>
#include <string>
#include <vector>

#include "cv_bridge.hpp"
#include "graph_cut.hpp"
#include "retarget/error.hpp"

namespace retarget {

namespace {

using Clock = std::chrono::steady_clock;

double ms_since(Clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
}

[[noreturn]] void usage(const std::string& message) {
  throw Error(ErrorKind::usage, message);
}

// ---- working image ------------------------------------------------------------------------------

// Luma of sRGB-encoded values (Rec. 601 weights): the guide and the RTV signal. Grey (+alpha)
// images use their grey channel; alpha never takes part.
template <class T>
void luma_row(const T* row, int width, int channels, float scale, float* out) {
  if (channels < 3) {
    for (int x = 0; x < width; ++x) out[x] = row[static_cast<std::size_t>(x) * channels] * scale;
    return;
  }
  for (int x = 0; x < width; ++x) {
    const T* p = row + static_cast<std::size_t>(x) * channels;
    out[x] = (0.299f * p[0] + 0.587f * p[1] + 0.114f * p[2]) * scale;
  }
}

void luma_row(const Image& img, int y, float* out) {
  switch (img.type()) {
    case SampleType::u8:
      luma_row(img.row<std::uint8_t>(y), img.width(), img.channels(), 1.0f / 255.0f, out);
      break;
    case SampleType::u16:
      luma_row(img.row<std::uint16_t>(y), img.width(), img.channels(), 1.0f / 65535.0f, out);
      break;
    case SampleType::f32:
      luma_row(img.row<float>(y), img.width(), img.channels(), 1.0f, out);
      // Float photos are [0,1] by convention; clamping also turns NaN into 0 so it cannot spread
      // through the Gaussian windows.
      for (int x = 0; x < img.width(); ++x) out[x] = out[x] > 0.0f ? (out[x] < 1.0f ? out[x] : 1.0f) : 0.0f;
      break;
  }
}

Image luminance(const Image& img) {
  Image y(img.width(), img.height(), 1, SampleType::f32);
  cv::parallel_for_(cv::Range(0, img.height()), [&](const cv::Range& r) {
    for (int row = r.start; row < r.end; ++row) luma_row(img, row, y.row<float>(row));
  });
  return y;
}

// The photo reduced by area averaging so that its long side is at most max_side (or the photo
// itself when it is already small enough), same type and channels.
Image reduce(const Image& photo, int max_side) {
  const int long_side = std::max(photo.width(), photo.height());
  if (long_side <= max_side) return photo;
  const double s = static_cast<double>(max_side) / long_side;
  const int w = std::max(1, static_cast<int>(std::lround(photo.width() * s)));
  const int h = std::max(1, static_cast<int>(std::lround(photo.height() * s)));
  Image small(w, h, photo.channels(), photo.type());
  cv::Mat dst = detail::as_mat(small);
  cv::resize(detail::as_mat(photo), dst, dst.size(), 0, 0, cv::INTER_AREA);
  return small;
}

// RGB f32 in [0,1] (grey replicated, alpha dropped): the colour guide of the pairwise term.
Image rgb_f32(const Image& img) {
  Image out(img.width(), img.height(), 3, SampleType::f32);
  const Image f = convert(img, SampleType::f32);
  for (int y = 0; y < img.height(); ++y) {
    const float* s = f.row<float>(y);
    float* d = out.row<float>(y);
    const int c = img.channels();
    for (int x = 0; x < img.width(); ++x)
      for (int k = 0; k < 3; ++k) d[3 * x + k] = s[static_cast<std::size_t>(x) * c + (c < 3 ? 0 : k)];
  }
  return out;
}

// Box mean with the given radius (reflected borders): the guided filter's building block.
cv::Mat box(const cv::Mat& m, int r) {
  cv::Mat out;
  cv::boxFilter(m, out, CV_32F, cv::Size(2 * r + 1, 2 * r + 1), cv::Point(-1, -1), true, cv::BORDER_REFLECT);
  return out;
}

// Guided-filter coefficients (He et al.) of mask p guided by I, both analysis-size f32:
// q = mean_a * I + mean_b. Computing them at analysis size and applying them to the full-size
// guide is the "fast guided filter" (He & Sun 2015); edges of the full-size luminance still snap
// the mask boundary.
void guided_coefficients(const cv::Mat& I, const cv::Mat& p, int r, float eps, cv::Mat& mean_a,
                         cv::Mat& mean_b) {
  // Four planes, filtered in place (temporaries at analysis size cost mostly page faults).
  const cv::Mat mI = box(I, r);
  mean_b = box(p, r);  // mean of p, becomes b, then mean of b
  mean_a = I.mul(p);   // corr(I, p), becomes a, then mean of a
  cv::Mat cII = I.mul(I);
  for (cv::Mat* m : {&mean_a, &cII})
    cv::boxFilter(*m, *m, CV_32F, cv::Size(2 * r + 1, 2 * r + 1), cv::Point(-1, -1), true,
                  cv::BORDER_REFLECT);
  for (int y = 0; y < I.rows; ++y) {
    const float *mi = mI.ptr<float>(y), *ii = cII.ptr<float>(y);
    float *ip = mean_a.ptr<float>(y), *mp = mean_b.ptr<float>(y);
    for (int x = 0; x < I.cols; ++x) {
      const float a = (ip[x] - mi[x] * mp[x]) / (ii[x] - mi[x] * mi[x] + eps);
      ip[x] = a;
      mp[x] = mp[x] - a * mi[x];
    }
  }
  for (cv::Mat* m : {&mean_a, &mean_b})
    cv::boxFilter(*m, *m, CV_32F, cv::Size(2 * r + 1, 2 * r + 1), cv::Point(-1, -1), true,
                  cv::BORDER_REFLECT);
}

// Applies analysis-size coefficients to the full-size photo's luminance, row by row (no
// full-size temporaries: at 24 MP they would cost more in page faults than the arithmetic).
Image apply_guided(const cv::Mat& mean_a, const cv::Mat& mean_b, const Image& full) {
  const int W = full.width(), H = full.height(), w = mean_a.cols, h = mean_a.rows;
  Image out(W, H, 1, SampleType::u8);
  // Pixel-centre aligned bilinear sampling of the coefficient maps.
  std::vector<int> x0(W), x1(W);
  std::vector<float> fx(W);
  const float sx = static_cast<float>(w) / W, sy = static_cast<float>(h) / H;
  for (int x = 0; x < W; ++x) {
    const float u = std::clamp((x + 0.5f) * sx - 0.5f, 0.0f, static_cast<float>(w - 1));
    x0[x] = static_cast<int>(u);
    x1[x] = std::min(x0[x] + 1, w - 1);
    fx[x] = u - x0[x];
  }
  cv::parallel_for_(cv::Range(0, H), [&](const cv::Range& r) {
    std::vector<float> lum(W), ra(w), rb(w);
    for (int y = r.start; y < r.end; ++y) {
      const float v = std::clamp((y + 0.5f) * sy - 0.5f, 0.0f, static_cast<float>(h - 1));
      const int y0 = static_cast<int>(v), y1 = std::min(y0 + 1, h - 1);
      const float fy = v - y0;
      const float *a0 = mean_a.ptr<float>(y0), *a1 = mean_a.ptr<float>(y1);
      const float *b0 = mean_b.ptr<float>(y0), *b1 = mean_b.ptr<float>(y1);
      for (int x = 0; x < w; ++x) {
        ra[x] = a0[x] + fy * (a1[x] - a0[x]);
        rb[x] = b0[x] + fy * (b1[x] - b0[x]);
      }
      luma_row(full, y, lum.data());
      std::uint8_t* o = out.row<std::uint8_t>(y);
      for (int x = 0; x < W; ++x) {
        const float A = ra[x0[x]] + fx[x] * (ra[x1[x]] - ra[x0[x]]);
        const float B = rb[x0[x]] + fx[x] * (rb[x1[x]] - rb[x0[x]]);
        o[x] = A * lum[x] + B >= 0.5f ? 255 : 0;
      }
    }
  });
  return out;
}

Image upsample_with_guide(const Image& mask, const Image& small_luma, const Image& full, int radius,
                          float eps) {
  if (mask.width() == full.width() && mask.height() == full.height()) return mask;
  cv::Mat p;
  detail::as_mat(mask).convertTo(p, CV_32F, 1.0 / 255.0);
  cv::Mat a, b;
  guided_coefficients(detail::as_mat(small_luma), p, std::max(1, radius), eps, a, b);
  return apply_guided(a, b, full);
}

void check_mask(const Image& m, const char* what) {
  if (m.empty() || m.channels() != 1 || m.type() != SampleType::u8)
    usage(std::string(what) + " must be a non-empty 1-channel u8 mask");
}

}  // namespace

// ---- reliability --------------------------------------------------------------------------------

Image rtv_reliability(const Image& image, float sigma, float eps, float contrast_floor) {
  if (image.empty() || image.type() != SampleType::f32 || image.channels() == 2)
    usage("rtv_reliability: the image must be non-empty f32 with 1, 3 or 4 channels");
  if (!(sigma > 0.0f && sigma <= 100.0f))
    usage("rtv_reliability: sigma " + std::to_string(sigma) + " is out of range (0, 100]");
  if (!(eps > 0.0f)) usage("rtv_reliability: epsilon " + std::to_string(eps) + " must be > 0");
  if (!(contrast_floor >= 0.0f))
    usage("rtv_reliability: contrast floor " + std::to_string(contrast_floor) + " must be >= 0");

  const int w = image.width(), h = image.height();
  const int colours = image.channels() == 1 ? 1 : 3;
  const int stride = image.channels();
  const cv::Size ksize(2 * static_cast<int>(std::ceil(3.0f * sigma)) + 1,
                       2 * static_cast<int>(std::ceil(3.0f * sigma)) + 1);
  // Planes are filtered in place and a single channel needs no accumulators: on a 1 MP image each
  // full-size temporary costs more in page faults than the blur itself.
  cv::Mat gx(h, w, CV_32F), gy(h, w, CV_32F), ax(h, w, CV_32F), ay(h, w, CV_32F);
  cv::Mat Dx, Dy, Lx, Ly;  // sums over colour channels, only for colour input
  if (colours > 1)
    for (cv::Mat* m : {&Dx, &Dy, &Lx, &Ly}) *m = cv::Mat(h, w, CV_32F, cv::Scalar(0));
  for (int c = 0; c < colours; ++c) {
    // Forward differences (zero in the last column/row), as in Xu et al.'s RTV.
    for (int y = 0; y < h; ++y) {
      const float* s = image.row<float>(y) + c;
      const float* below = image.row<float>(std::min(y + 1, h - 1)) + c;
      float *px = gx.ptr<float>(y), *py = gy.ptr<float>(y), *qx = ax.ptr<float>(y), *qy = ay.ptr<float>(y);
      for (int x = 0; x < w; ++x) {
        const float v = s[x * stride];
        px[x] = x + 1 < w ? s[(x + 1) * stride] - v : 0.0f;
        py[x] = y + 1 < h ? below[x * stride] - v : 0.0f;
        qx[x] = std::abs(px[x]);
        qy[x] = std::abs(py[x]);
      }
    }
    // Windowed total variation D = g_sigma * |dS| and windowed inherent variation
    // L = |g_sigma * dS| (Xu 2012, eqs. 2-3, as used in the paper's Eq. 1).
    for (cv::Mat* m : {&gx, &gy, &ax, &ay}) cv::GaussianBlur(*m, *m, ksize, sigma, sigma, cv::BORDER_REFLECT);
    if (colours == 1) {
      gx = cv::abs(gx);  // in place: the result has gx's size and type
      gy = cv::abs(gy);
      Dx = ax;
      Dy = ay;
      Lx = gx;
      Ly = gy;
      break;
    }
    for (int y = 0; y < h; ++y) {
      const float *px = gx.ptr<float>(y), *py = gy.ptr<float>(y), *qx = ax.ptr<float>(y),
                  *qy = ay.ptr<float>(y);
      float *dx = Dx.ptr<float>(y), *dy = Dy.ptr<float>(y), *lx = Lx.ptr<float>(y), *ly = Ly.ptr<float>(y);
      for (int x = 0; x < w; ++x) {
        dx[x] += qx[x];
        dy[x] += qy[x];
        lx[x] += std::abs(px[x]);
        ly[x] += std::abs(py[x]);
      }
    }
  }
  Image r(w, h, 1, SampleType::f32);
  const float c4 = contrast_floor * contrast_floor * contrast_floor * contrast_floor;
  for (int y = 0; y < h; ++y) {
    const float *dx = Dx.ptr<float>(y), *dy = Dy.ptr<float>(y), *lx = Lx.ptr<float>(y),
                *ly = Ly.ptr<float>(y);
    float* out = r.row<float>(y);
    for (int x = 0; x < w; ++x) {
      // R = Dx/(Lx+eps) + Dy/(Ly+eps)   (paper, Eq. 1)
      float v = dx[x] / (lx[x] + eps) + dy[x] / (ly[x] + eps);
      if (contrast_floor > 0.0f) {
        // ours: R is contrast-invariant, so sensor noise and JPEG grain in a clear sky
        // (D ~ 0.005) score like grass (D ~ 0.1). Gate by the windowed total variation:
        // R *= 1 / (1 + (c/D)^4) = D^4 / (D^4 + c^4).
        const float d = dx[x] + dy[x];
        const float d4 = (d * d) * (d * d);
        v = d4 > 0.0f ? v * (d4 / (d4 + c4)) : 0.0f;
      }
      out[x] = v;
    }
  }
  return r;
}

// ---- threshold ----------------------------------------------------------------------------------

float iterative_threshold(const Image& reliability, float alpha, float eps, bool log_domain) {
  if (reliability.empty() || reliability.type() != SampleType::f32 || reliability.channels() != 1)
    usage("iterative_threshold: the reliability must be a non-empty 1-channel f32 image");
  if (!(alpha >= 0.0f && alpha <= 1.0f))
    usage("iterative_threshold: alpha " + std::to_string(alpha) + " is out of range 0..1");
  if (!(eps > 0.0f)) usage("iterative_threshold: epsilon " + std::to_string(eps) + " must be > 0");

  const std::size_t n = static_cast<std::size_t>(reliability.width()) * reliability.height();
  const float* r = reliability.row<float>(0);
  std::vector<float> v(n);
  for (std::size_t i = 0; i < n; ++i) {
    const float x = std::isfinite(r[i]) ? std::max(r[i], 0.0f) : 0.0f;
    v[i] = log_domain ? std::log1p(x) : x;
  }
  double t = 0;
  for (float x : v) t += x;
  t /= static_cast<double>(n);
  // R_T' = alpha * mean(R >= R_T) + (1 - alpha) * mean(R < R_T), until |R_T' - R_T| < eps.
  for (int round = 0; round < 1000; ++round) {
    // Branch-free float partial sums in blocks (vectorizes), accumulated in double.
    double hi = 0, total = 0;
    std::size_t nhi = 0;
    const float tf = static_cast<float>(t);
    for (std::size_t b = 0; b < n; b += 4096) {
      const std::size_t e = std::min(n, b + 4096);
      float h = 0, all = 0;
      int c = 0;
      for (std::size_t i = b; i < e; ++i) {
        const bool above = v[i] >= tf;
        h += above ? v[i] : 0.0f;
        all += v[i];
        c += above;
      }
      hi += h;
      total += all;
      nhi += static_cast<std::size_t>(c);
    }
    const double lo = total - hi;
    const std::size_t nlo = n - nhi;
    const double mhi = nhi ? hi / static_cast<double>(nhi) : t;
    const double mlo = nlo ? lo / static_cast<double>(nlo) : t;
    const double next = alpha * mhi + (1.0 - alpha) * mlo;
    const bool done = std::abs(next - t) < eps;
    t = next;
    if (done) break;
  }
  return log_domain ? static_cast<float>(std::expm1(t)) : static_cast<float>(t);
}

// ---- vote ---------------------------------------------------------------------------------------

Image superpixel_vote(const Image& mask, const Superpixels& sp) {
  check_mask(mask, "superpixel_vote: the mask");
  if (sp.labels.width() != mask.width() || sp.labels.height() != mask.height() || sp.labels.channels() != 1 ||
      sp.labels.type() != SampleType::u16 || sp.count < 1)
    usage("superpixel_vote: the super-pixel labels must be u16 and of the mask's size");
  const int w = mask.width(), h = mask.height();
  std::vector<int> on(sp.count, 0), all(sp.count, 0);
  for (int y = 0; y < h; ++y) {
    const std::uint8_t* m = mask.row<std::uint8_t>(y);
    const std::uint16_t* l = sp.labels.row<std::uint16_t>(y);
    for (int x = 0; x < w; ++x) {
      if (l[x] >= sp.count)
        usage("superpixel_vote: label " + std::to_string(l[x]) + " is not below the count");
      ++all[l[x]];
      on[l[x]] += m[x] != 0;
    }
  }
  Image out(w, h, 1, SampleType::u8);
  for (int y = 0; y < h; ++y) {
    const std::uint16_t* l = sp.labels.row<std::uint16_t>(y);
    std::uint8_t* o = out.row<std::uint8_t>(y);
    for (int x = 0; x < w; ++x) o[x] = 2 * on[l[x]] > all[l[x]] ? 255 : 0;  // "more than half"
  }
  return out;
}

// ---- graph cut ----------------------------------------------------------------------------------

Image graph_cut_refine(const Image& reliability, float threshold, const Image& vote, const Image& guide,
                       float step, const TextureOptions& o) {
  check_mask(vote, "graph_cut_refine: the vote");
  const int w = vote.width(), h = vote.height();
  if (reliability.width() != w || reliability.height() != h || reliability.type() != SampleType::f32 ||
      reliability.channels() != 1)
    usage("graph_cut_refine: the reliability must be 1-channel f32 of the vote's size");
  if (guide.width() != w || guide.height() != h)
    usage("graph_cut_refine: the guide must have the vote's size");
  const std::size_t n = static_cast<std::size_t>(w) * h;

  detail::GridCut pb;
  pb.width = w;
  pb.height = h;
  pb.cost0.resize(n);
  pb.cost1.resize(n);
  pb.right.assign(n, 0.0f);
  pb.down.assign(n, 0.0f);

  // Unary: a soft texture probability from how far log R lies above log R_T, plus the vote.
  const float log_t = std::log(std::max(threshold, 1e-12f));
  const float inv_temp = 1.0f / std::max(o.unary_temperature, 1e-3f);
  for (int y = 0; y < h; ++y) {
    const float* r = reliability.row<float>(y);
    const std::uint8_t* v = vote.row<std::uint8_t>(y);
    for (int x = 0; x < w; ++x) {
      const std::size_t p = static_cast<std::size_t>(y) * w + x;
      const float z = (std::log(std::max(r[x], 1e-12f)) - log_t) * inv_temp;
      const float prob = std::clamp(1.0f / (1.0f + std::exp(-z)), 1e-3f, 1.0f - 1e-3f);
      pb.cost1[p] = -std::log(prob) + (v[x] ? 0.0f : o.vote_weight);
      pb.cost0[p] = -std::log(1.0f - prob) + (v[x] ? o.vote_weight : 0.0f);
    }
  }

  // Contrast-sensitive Potts weights on the 8-neighbourhood, exp(-|I_p - I_q|^2 / (2 beta)) with
  // beta = mean squared colour difference of axial neighbours. The 8-neighbourhood with
  // diagonal weights 1/sqrt(2) of the axial ones (Boykov & Kolmogorov 2003) measures boundary
  // length nearly isotropically; with only 4 neighbours, boundaries through smooth areas come out
  // as axis-aligned staircases and blocks. Axial weight s/(1+sqrt 2) makes a straight axis-aligned
  // boundary cost `smoothness` per pixel of length, as it would with 4 neighbours.
  const Image rgb = rgb_f32(guide);
  auto d2 = [](const float* a, const float* b) {
    const float d0 = a[0] - b[0], d1 = a[1] - b[1], dd = a[2] - b[2];
    return d0 * d0 + d1 * d1 + dd * dd;
  };
  pb.down_right.assign(n, 0.0f);
  pb.down_left.assign(n, 0.0f);
  double sum = 0;
  std::size_t pairs = 0;
  for (int y = 0; y < h; ++y) {
    const float* c = rgb.row<float>(y);
    const float* below = y + 1 < h ? rgb.row<float>(y + 1) : nullptr;
    for (int x = 0; x < w; ++x) {
      const std::size_t p = static_cast<std::size_t>(y) * w + x;
      if (x + 1 < w) {
        pb.right[p] = d2(c + 3 * x, c + 3 * x + 3);
        sum += pb.right[p];
        ++pairs;
      }
      if (below) {
        pb.down[p] = d2(c + 3 * x, below + 3 * x);
        sum += pb.down[p];
        ++pairs;
        if (x + 1 < w) pb.down_right[p] = d2(c + 3 * x, below + 3 * x + 3);
        if (x > 0) pb.down_left[p] = d2(c + 3 * x, below + 3 * x - 3);
      }
    }
  }
  const double beta = pairs && sum > 0 ? sum / static_cast<double>(pairs) : 1.0;
  const float k = static_cast<float>(-1.0 / (2.0 * beta));
  const float axial = o.smoothness / (1.0f + std::sqrt(2.0f)), diagonal = axial / std::sqrt(2.0f);
  for (std::size_t p = 0; p < n; ++p) {
    pb.right[p] = axial * std::exp(k * pb.right[p]);
    pb.down[p] = axial * std::exp(k * pb.down[p]);
    pb.down_right[p] = diagonal * std::exp(k * pb.down_right[p]);
    pb.down_left[p] = diagonal * std::exp(k * pb.down_left[p]);
  }

  // The free band: pixels within band_radius * step of the vote boundary.
  std::vector<std::uint8_t> labels(n);
  cv::Mat not_boundary(h, w, CV_8U, cv::Scalar(255));
  for (int y = 0; y < h; ++y) {
    const std::uint8_t* v = vote.row<std::uint8_t>(y);
    const std::uint8_t* vb = y + 1 < h ? vote.row<std::uint8_t>(y + 1) : nullptr;
    for (int x = 0; x < w; ++x) {
      labels[static_cast<std::size_t>(y) * w + x] = v[x] ? 1 : 0;
      if ((x + 1 < w && (v[x] != 0) != (v[x + 1] != 0)) || (vb && (v[x] != 0) != (vb[x] != 0))) {
        not_boundary.at<std::uint8_t>(y, x) = 0;
        if (x + 1 < w) not_boundary.at<std::uint8_t>(y, x + 1) = 0;
        if (vb) not_boundary.at<std::uint8_t>(y + 1, x) = 0;
      }
    }
  }
  cv::Mat dist;
  cv::distanceTransform(not_boundary, dist, cv::DIST_L2, 3);
  const float band = std::max(2.0f, o.band_radius * step);
  pb.free_mask.resize(n);
  for (int y = 0; y < h; ++y) {
    const float* d = dist.ptr<float>(y);
    for (int x = 0; x < w; ++x) pb.free_mask[static_cast<std::size_t>(y) * w + x] = d[x] <= band;
  }

  detail::solve_grid_cut(pb, labels);
  Image out(w, h, 1, SampleType::u8);
  for (int y = 0; y < h; ++y) {
    std::uint8_t* row = out.row<std::uint8_t>(y);
    for (int x = 0; x < w; ++x) row[x] = labels[static_cast<std::size_t>(y) * w + x] ? 255 : 0;
  }
  return out;
}

// ---- upsampling ---------------------------------------------------------------------------------

Image upsample_mask(const Image& mask, const Image& full, int radius, float eps) {
  check_mask(mask, "upsample_mask: the mask");
  if (full.empty()) usage("upsample_mask: the full-size image is empty");
  if (radius < 1 || radius > 100)
    usage("upsample_mask: radius " + std::to_string(radius) + " is out of range 1..100");
  if (!(eps > 0.0f)) usage("upsample_mask: eps " + std::to_string(eps) + " must be > 0");
  if (mask.width() == full.width() && mask.height() == full.height()) return mask;
  // The analysis-size guide is the full luminance reduced the way detect_texture reduces it.
  Image small(mask.width(), mask.height(), full.channels(), full.type());
  cv::Mat dst = detail::as_mat(small);
  cv::resize(detail::as_mat(full), dst, dst.size(), 0, 0, cv::INTER_AREA);
  return upsample_with_guide(mask, luminance(small), full, radius, eps);
}

// ---- pipeline -----------------------------------------------------------------------------------

TextureMaps detect_texture(const Image& photo, const TextureOptions& o, const JobControl& job) {
  const auto t_start = Clock::now();
  if (photo.empty()) usage("detect_texture: the photo is empty");
  if (o.analysis_max_side < 16 || o.analysis_max_side > 16384)
    usage("detect_texture: analysis_max_side " + std::to_string(o.analysis_max_side) +
          " is out of range 16..16384");
  if (!(o.alpha >= 0.0f && o.alpha <= 1.0f))
    usage("detect_texture: alpha " + std::to_string(o.alpha) + " is out of range 0..1");
  if (o.graph_max_side < 16)
    usage("detect_texture: graph_max_side " + std::to_string(o.graph_max_side) + " must be >= 16");
  if (!(o.unary_temperature > 0.0f) || !(o.vote_weight >= 0.0f) || !(o.smoothness >= 0.0f) ||
      !(o.band_radius >= 0.0f))
    usage("detect_texture: graph-cut weights must be >= 0 (temperature > 0)");

  TextureMaps out;
  auto progress = [&](double f) {
    job.check_cancel();
    job.report({.stage = "texture", .fraction = f});
  };
  progress(0.0);

  auto t = Clock::now();
  const Image small = reduce(photo, o.analysis_max_side);
  const Image luma = luminance(small);
  out.ms.prepare = ms_since(t);
  progress(0.1);

  // The working signal is luminance at analysis size: colour textures with flat luma are rare in
  // photos, and one channel is a third of the work of summing the RGB gradients.
  t = Clock::now();
  out.reliability = rtv_reliability(luma, o.sigma, o.epsilon, o.contrast_floor);
  if (o.coarse_scale) {
    // ours: R once more at half resolution (a window of 2 sigma in analysis pixels), keeping the
    // larger of the two. Large regular textures (a close-up brick wall, whose faces are smooth
    // within a sigma = 3 window) are texture only at the coarser scale.
    Image half(std::max(1, luma.width() / 2), std::max(1, luma.height() / 2), 1, SampleType::f32);
    cv::Mat hm = detail::as_mat(half);
    cv::resize(detail::as_mat(luma), hm, hm.size(), 0, 0, cv::INTER_AREA);
    const Image rh = rtv_reliability(half, o.sigma, o.epsilon, o.contrast_floor);
    cv::Mat up;
    cv::resize(detail::as_mat(rh), up, cv::Size(luma.width(), luma.height()), 0, 0, cv::INTER_LINEAR);
    cv::Mat r = detail::as_mat(out.reliability);
    cv::max(r, up, r);
  }
  out.ms.reliability = ms_since(t);
  progress(0.25);

  t = Clock::now();
  out.threshold = iterative_threshold(out.reliability, o.alpha, o.epsilon, o.log_threshold);
  // ours: the paper's rule is relative, so on a photo that is all texture it still splits the
  // texture in two. A monotone signal has D = L, so R <= 2 for any edge or ramp; a threshold above
  // a few times that only splits textures, so it is capped.
  if (o.max_threshold > 0.0f) out.threshold = std::min(out.threshold, o.max_threshold);
  out.tmask_raw = Image(small.width(), small.height(), 1, SampleType::u8);
  for (int y = 0; y < small.height(); ++y) {
    const float* r = out.reliability.row<float>(y);
    std::uint8_t* m = out.tmask_raw.row<std::uint8_t>(y);
    for (int x = 0; x < small.width(); ++x) m[x] = r[x] >= out.threshold ? 255 : 0;
  }
  out.ms.threshold = ms_since(t);
  progress(0.3);

  t = Clock::now();
  out.superpixels = slic(small, {.superpixels = o.superpixels, .compactness = o.compactness}, job);
  out.ms.slic = ms_since(t);
  progress(0.55);

  t = Clock::now();
  out.tmask_vote = superpixel_vote(out.tmask_raw, out.superpixels);
  out.ms.vote = ms_since(t);
  progress(0.6);

  t = Clock::now();
  const float step =
      std::sqrt(static_cast<float>(small.width()) * small.height() / std::max(1, o.superpixels));
  const int analysis_long = std::max(small.width(), small.height());
  if (analysis_long <= o.graph_max_side) {
    out.tmask_cut = graph_cut_refine(out.reliability, out.threshold, out.tmask_vote, small, step, o);
  } else {
    // The cut runs on a coarser grid (its cost grows faster than the pixel count, and Boost's
    // BK keeps ~24 bytes per arc), then comes back to analysis size by the same guided upsampling
    // as the final mask, which re-snaps the boundary to the analysis-size luminance.
    const double s = static_cast<double>(o.graph_max_side) / analysis_long;
    const cv::Size gs(std::max(1, static_cast<int>(std::lround(small.width() * s))),
                      std::max(1, static_cast<int>(std::lround(small.height() * s))));
    auto shrink = [&](const Image& img) {
      Image r(gs.width, gs.height, img.channels(), img.type());
      cv::Mat dst = detail::as_mat(r);
      cv::resize(detail::as_mat(img), dst, gs, 0, 0, cv::INTER_AREA);
      return r;
    };
    const Image guide = shrink(small);
    Image vote = shrink(out.tmask_vote);
    cv::Mat vm = detail::as_mat(vote);
    cv::threshold(vm, vm, 127, 255, cv::THRESH_BINARY);
    const Image cut = graph_cut_refine(shrink(out.reliability), out.threshold, vote, guide,
                                       static_cast<float>(step * s), o);
    out.tmask_cut = upsample_with_guide(cut, luminance(guide), small, o.upsample_radius, o.upsample_eps);
  }
  out.ms.graphcut = ms_since(t);
  progress(0.85);

  t = Clock::now();
  out.tmask = upsample_with_guide(out.tmask_cut, luma, photo, o.upsample_radius, o.upsample_eps);
  out.ms.upsample = ms_since(t);
  out.ms.total = ms_since(t_start);
  progress(1.0);
  return out;
}

}  // namespace retarget
