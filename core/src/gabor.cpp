// The Gabor bank of the texture saliency: separable complex filtering on an octave pyramid, and
// per-super-pixel mean and spread of the magnitudes (the paper's 48-D texture feature, section 3.3).
#include "retarget/gabor.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <numbers>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>
#include <string>

#include "cv_bridge.hpp"
#include "retarget/error.hpp"

namespace retarget {

namespace {

// Envelope sigma (pixels) of a Gaussian whose spectrum has a half-peak radial bandwidth of
// `octaves` around `frequency`: the half-peak points f -+ d satisfy (f + d) / (f - d) = 2^octaves.
float envelope_sigma(float frequency, float octaves) {
  const double r = std::pow(2.0, static_cast<double>(octaves));
  const double d = frequency * (r - 1.0) / (r + 1.0);  // half-width at half peak, cycles/pixel
  const double sigma_f = d / std::sqrt(2.0 * std::log(2.0));
  return static_cast<float>(1.0 / (2.0 * std::numbers::pi * sigma_f));
}

// The 1-D factors of a complex Gabor along one axis, g(t) cos(w t) and g(t) sin(w t) for
// t = -radius..radius, with g a Gaussian of unit sum scaled by sqrt(2) so that the 2-D product
// responds to a matched sinusoid of amplitude a with magnitude a (its matched half carries a/2).
// The even factor is symmetric and the odd one antisymmetric, so only t >= 0 is stored.
struct AxisKernel {
  std::vector<float> even, odd;  // index t = 0..radius
  bool has_odd = false;          // false when w = 0 (the odd factor vanishes)
  double even_sum = 0.0, gauss_sum = 0.0;
  cv::Mat gauss;  // the full scaled Gaussian, for OpenCV
};

AxisKernel make_axis_kernel(float sigma, double omega, int radius) {
  AxisKernel k;
  k.even.resize(static_cast<std::size_t>(radius) + 1);
  k.odd.resize(static_cast<std::size_t>(radius) + 1);
  k.gauss.create(2 * radius + 1, 1, CV_32F);
  const double s2 = static_cast<double>(sigma) * sigma;
  double sum = 0.0;
  for (int t = -radius; t <= radius; ++t) sum += std::exp(-0.5 * t * t / s2);
  const double scale = std::sqrt(2.0) / sum;
  for (int t = -radius; t <= radius; ++t) {
    const double g = scale * std::exp(-0.5 * t * t / s2);
    k.gauss.at<float>(t + radius) = static_cast<float>(g);
    k.gauss_sum += g;
    k.even_sum += g * std::cos(omega * t);
    if (t >= 0) {
      k.even[static_cast<std::size_t>(t)] = static_cast<float>(g * std::cos(omega * t));
      k.odd[static_cast<std::size_t>(t)] = static_cast<float>(g * std::sin(omega * t));
    }
  }
  k.has_odd = std::abs(omega) > 1e-9;
  return k;
}

// Orientations that share their separable passes: `first` uses the kernels as built, `second`
// (or -1) is its mirror pi - theta, whose x-frequency has the opposite sign.
struct OrientationGroup {
  int first = 0, second = -1;
  AxisKernel kx, ky;
  double dc = 0.0;
};

// Per-thread buffers, reused from task to task. The row pass is done in strips of output rows
// (plus the kernel's reach above and below), so the intermediates stay in cache and large images
// do not page-fault on whole-image temporaries.
struct FilterScratch {
  std::vector<float> a, b;                 // row passes of a strip: even and odd x-factor
  std::vector<float> pad, ac, as, bc, bs;  // one padded row; the four column sums of a row
};

constexpr int kStripRows = 32;

// Reflect-101 index into 0..n-1 (n >= 1), as OpenCV's default border.
inline int reflect101(int i, int n) {
  if (n == 1) return 0;
  while (i < 0 || i >= n) i = i < 0 ? -i : 2 * n - 2 - i;
  return i;
}

// Complex separable filtering of one level with a group's kernels. Row pass: A = I * cx,
// B = I * sx. Column pass, four sums Ac = A * cy, As = A * sy, Bc = B * cy, Bs = B * sy; then
// (cx + i sx)(cy + i sy) gives re = Ac - Bs, im = As + Bc, and the mirror orientation (sx -> -sx)
// re = Ac + Bs, im = As - Bc, each magnitude times its scale[] into the preallocated outputs.
// Loops run over x innermost so the compiler vectorizes them.
void filter_group(const cv::Mat& level, const cv::Mat& blurred, const OrientationGroup& g,
                  const float scale[2], FilterScratch& s, cv::Mat& mag_first, cv::Mat& mag_second) {
  const int w = level.cols, h = level.rows, r = static_cast<int>(g.kx.even.size()) - 1;
  const bool odd_x = g.kx.has_odd, odd_y = g.ky.has_odd;
  const float dc = static_cast<float>(g.dc);
  const std::size_t ws = static_cast<std::size_t>(w);
  s.a.resize(ws * (kStripRows + 2 * r));
  s.b.resize(ws * (kStripRows + 2 * r));
  s.pad.resize(ws + 2 * static_cast<std::size_t>(r));
  s.ac.resize(ws);
  s.as.resize(ws);
  s.bc.resize(ws);
  s.bs.resize(ws);
  float* ac = s.ac.data();
  float* as = s.as.data();
  float* bc = s.bc.data();
  float* bs = s.bs.data();
  for (int y0 = 0; y0 < h; y0 += kStripRows) {
    const int y1 = std::min(h, y0 + kStripRows);
    // Row pass for rows y0 - r .. y1 + r - 1 (reflected into the image); strip row j is y0 - r + j.
    for (int j = 0; j < y1 - y0 + 2 * r; ++j) {
      const float* src = level.ptr<float>(reflect101(y0 - r + j, h));
      float* p = s.pad.data() + r;
      for (int x = -r; x < w + r; ++x) p[x] = src[reflect101(x, w)];
      float* a = s.a.data() + ws * j;
      float* b = s.b.data() + ws * j;
      const float c0 = g.kx.even[0];
      for (int x = 0; x < w; ++x) a[x] = c0 * p[x], b[x] = 0.0f;
      for (int t = 1; t <= r; ++t) {
        const float c = g.kx.even[static_cast<std::size_t>(t)], sn = g.kx.odd[static_cast<std::size_t>(t)];
        const float* pp = p + t;
        const float* pm = p - t;
        for (int x = 0; x < w; ++x) a[x] += c * (pp[x] + pm[x]);
        if (odd_x)
          for (int x = 0; x < w; ++x) b[x] += sn * (pp[x] - pm[x]);
      }
    }
    for (int y = y0; y < y1; ++y) {
      const std::size_t centre = ws * (y - y0 + r);
      const float c0 = g.ky.even[0];
      const float* a0 = s.a.data() + centre;
      const float* b0 = s.b.data() + centre;
      for (int x = 0; x < w; ++x) ac[x] = c0 * a0[x], bc[x] = c0 * b0[x], as[x] = 0.0f, bs[x] = 0.0f;
      for (int t = 1; t <= r; ++t) {
        const float c = g.ky.even[static_cast<std::size_t>(t)], sn = g.ky.odd[static_cast<std::size_t>(t)];
        const float* ap = a0 + ws * t;
        const float* am = a0 - ws * t;
        for (int x = 0; x < w; ++x) ac[x] += c * (ap[x] + am[x]);
        if (odd_y)
          for (int x = 0; x < w; ++x) as[x] += sn * (ap[x] - am[x]);
        if (odd_x) {
          const float* bp = b0 + ws * t;
          const float* bm = b0 - ws * t;
          for (int x = 0; x < w; ++x) bc[x] += c * (bp[x] + bm[x]);
          if (odd_y)
            for (int x = 0; x < w; ++x) bs[x] += sn * (bp[x] - bm[x]);
        }
      }
      const float* bl = blurred.ptr<float>(y);
      float* m1 = mag_first.ptr<float>(y);
      for (int x = 0; x < w; ++x) {
        const float re = ac[x] - bs[x] - dc * bl[x], im = as[x] + bc[x];
        m1[x] = scale[0] * std::sqrt(re * re + im * im);
      }
      if (g.second >= 0) {
        float* m2 = mag_second.ptr<float>(y);
        for (int x = 0; x < w; ++x) {
          const float re = ac[x] + bs[x] - dc * bl[x], im = as[x] - bc[x];
          m2[x] = scale[1] * std::sqrt(re * re + im * im);
        }
      }
    }
  }
}

// Gain of one cv::pyrDown (the 5-tap binomial, response cos^4(pi f) per axis) at the frequency
// vector (fx, fy) in cycles per pixel of the finer level.
double pyr_down_gain(double fx, double fy) {
  const double cx = std::cos(std::numbers::pi * fx), cy = std::cos(std::numbers::pi * fy);
  return cx * cx * cx * cx * cy * cy * cy * cy;
}

void validate_bank(const GaborBank& bank) {
  if (bank.frequencies.empty() || bank.orientations.empty())
    throw Error(ErrorKind::usage, "Gabor bank has no filters");
  for (std::size_t k = 1; k < bank.frequencies.size(); ++k)
    if (std::abs(bank.frequencies[k] * 2.0f - bank.frequencies[k - 1]) > 1e-4f * bank.frequencies[k - 1])
      throw Error(ErrorKind::usage, "Gabor bank frequencies must be octave spaced (f_k = f_0 / 2^k)");
}

}  // namespace

float GaborBank::sigma(int frequency) const {
  return envelope_sigma(frequencies.at(static_cast<std::size_t>(frequency)), bandwidth_octaves);
}

GaborBank make_gabor_bank(int frequencies, int orientations, float max_frequency, float bandwidth_octaves) {
  if (frequencies < 1 || frequencies > 8)
    throw Error(ErrorKind::usage,
                "Gabor frequency count " + std::to_string(frequencies) + " is out of range 1..8");
  if (orientations < 1 || orientations > 16)
    throw Error(ErrorKind::usage,
                "Gabor orientation count " + std::to_string(orientations) + " is out of range 1..16");
  if (!(max_frequency > 0.0f && max_frequency <= 0.4f))
    throw Error(ErrorKind::usage, "Gabor max frequency " + std::to_string(max_frequency) +
                                      " is out of range (0, 0.4] cycles/pixel");
  if (!(bandwidth_octaves >= 0.5f && bandwidth_octaves <= 3.0f))
    throw Error(ErrorKind::usage,
                "Gabor bandwidth " + std::to_string(bandwidth_octaves) + " is out of range 0.5..3 octaves");
  GaborBank bank;
  bank.bandwidth_octaves = bandwidth_octaves;
  for (int k = 0; k < frequencies; ++k)
    bank.frequencies.push_back(max_frequency / static_cast<float>(1 << k));
  for (int o = 0; o < orientations; ++o)
    bank.orientations.push_back(static_cast<float>(std::numbers::pi * o / orientations));
  return bank;
}

void GaborResponses::sample_row(int i, int y, float* out) const {
  const Image& m = maps.at(static_cast<std::size_t>(i));
  const int k = octave.at(static_cast<std::size_t>(i));
  if (k == 0) {
    std::copy_n(m.row<float>(y), width, out);
    return;
  }
  const int step = 1 << k;
  const float inv = 1.0f / static_cast<float>(step);
  const int y0 = std::min(y >> k, m.height() - 1), y1 = std::min(y0 + 1, m.height() - 1);
  const float fy = static_cast<float>(y - (y0 << k)) * inv;
  const float* r0 = m.row<float>(y0);
  const float* r1 = m.row<float>(y1);
  const int wl = m.width();
  for (int x0 = 0; x0 < wl; ++x0) {
    const int x1 = std::min(x0 + 1, wl - 1);
    const float left = r0[x0] + fy * (r1[x0] - r0[x0]);
    const float right = r0[x1] + fy * (r1[x1] - r0[x1]);
    const int end = std::min(width, (x0 + 1) << k);
    for (int x = x0 << k, j = 0; x < end; ++x, ++j)
      out[x] = left + (right - left) * (static_cast<float>(j) * inv);
  }
}

Image GaborResponses::full_size(int i) const {
  Image img(width, height, 1, SampleType::f32);
  for (int y = 0; y < height; ++y) sample_row(i, y, img.row<float>(y));
  return img;
}

GaborResponses gabor_filter(const Image& grey, const GaborBank& bank, const JobControl& job) {
  if (grey.empty() || grey.channels() != 1 || grey.type() != SampleType::f32)
    throw Error(ErrorKind::usage, "Gabor filtering needs a non-empty 1-channel f32 image");
  validate_bank(bank);
  const int nf = static_cast<int>(bank.frequencies.size());
  const int no = static_cast<int>(bank.orientations.size());

  // Octave pyramid: frequency k at level k is bank.frequencies[0] in that level's pixels, so every
  // level uses the same kernels. pyrDown's output sample i sits on input sample 2i.
  std::vector<cv::Mat> levels(static_cast<std::size_t>(nf));
  levels[0] = detail::as_mat(grey);
  for (int k = 1; k < nf; ++k) cv::pyrDown(levels[k - 1], levels[k]);
  job.check_cancel();

  const float f0 = bank.frequencies[0];
  const float sigma = envelope_sigma(f0, bank.bandwidth_octaves);
  const int radius = static_cast<int>(std::ceil(3.0f * sigma));

  // Orientation o and no - o have opposite x-frequencies and the same y-frequency, so they share
  // both separable passes (only signs differ when the four partial sums are combined): filter the
  // groups {0}, {1, no-1}, {2, no-2}, ... once each.
  std::vector<OrientationGroup> groups;
  for (int o = 0; 2 * o <= no; ++o) {
    OrientationGroup g;
    g.first = o;
    g.second = (o > 0 && no - o != o) ? no - o : -1;
    const double theta = bank.orientations[static_cast<std::size_t>(o)];
    g.kx = make_axis_kernel(sigma, 2.0 * std::numbers::pi * f0 * std::cos(theta), radius);
    g.ky = make_axis_kernel(sigma, 2.0 * std::numbers::pi * f0 * std::sin(theta), radius);
    // DC response of the real part, sum(cx) * sum(cy) in units of the (scaled) Gaussian's, removed
    // below: with a wide bandwidth the even part of a Gabor is not zero-mean.
    g.dc = g.kx.even_sum * g.ky.even_sum / (g.kx.gauss_sum * g.ky.gauss_sum);
    groups.push_back(std::move(g));
  }
  const AxisKernel gauss = make_axis_kernel(sigma, 0.0, radius);

  GaborResponses out;
  out.width = grey.width();
  out.height = grey.height();
  for (int k = 0; k < nf; ++k)
    for (int o = 0; o < no; ++o) {
      out.maps.emplace_back(levels[k].cols, levels[k].rows, 1, SampleType::f32);
      out.octave.push_back(k);
    }

  // The Gaussian-blurred levels (for the DC removal).
  std::vector<cv::Mat> blurred(static_cast<std::size_t>(nf));
  cv::parallel_for_(cv::Range(0, nf), [&](const cv::Range& range) {
    for (int k = range.start; k < range.end; ++k)
      cv::sepFilter2D(levels[k], blurred[k], CV_32F, gauss.gauss, gauss.gauss, cv::Point(-1, -1), 0.0,
                      cv::BORDER_REFLECT101);
  });

  // One task per (level, orientation group), largest first so the two cores finish together.
  const int ng = static_cast<int>(groups.size());
  cv::parallel_for_(cv::Range(0, nf * ng), [&](const cv::Range& range) {
    FilterScratch scratch;
    for (int task = range.start; task < range.end; ++task) {
      if (job.stop_requested()) return;
      const int k = task / ng;
      const OrientationGroup& g = groups[static_cast<std::size_t>(task % ng)];
      // Undo the attenuation of the pyrDowns at each filter's centre frequency, so that a matched
      // sinusoid gives the same magnitude at every scale.
      float scale[2] = {1.0f, 1.0f};
      for (int which = 0; which < 2; ++which) {
        const int o = which == 0 ? g.first : g.second;
        if (o < 0) continue;
        const double theta = bank.orientations[static_cast<std::size_t>(o)];
        double gain = 1.0;
        for (int l = 0; l < k; ++l) {
          const double f = f0 / static_cast<double>(1 << (k - l));  // in level-l pixels
          gain *= pyr_down_gain(f * std::cos(theta), f * std::sin(theta));
        }
        scale[which] = static_cast<float>(1.0 / gain);
      }
      cv::Mat first = detail::as_mat(out.maps[static_cast<std::size_t>(bank.index(k, g.first))]);
      cv::Mat second;
      if (g.second >= 0) second = detail::as_mat(out.maps[static_cast<std::size_t>(bank.index(k, g.second))]);
      filter_group(levels[k], blurred[k], g, scale, scratch, first, second);
    }
  });
  job.check_cancel();
  return out;
}

std::vector<Image> gabor_responses(const Image& grey, const GaborBank& bank, const JobControl& job) {
  const GaborResponses r = gabor_filter(grey, bank, job);
  std::vector<Image> out;
  for (int i = 0; i < r.size(); ++i) out.push_back(r.full_size(i));
  return out;
}

std::vector<PatchFeatures> gabor_patch_features(const GaborResponses& responses,
                                                const std::vector<const Superpixels*>& scales,
                                                const Image& mask) {
  if (responses.maps.empty() || responses.octave.size() != responses.maps.size())
    throw Error(ErrorKind::usage, "Gabor features need at least one response map");
  const int w = responses.width, h = responses.height;
  for (std::size_t i = 0; i < responses.maps.size(); ++i) {
    const Image& r = responses.maps[i];
    const int k = responses.octave[i];
    if (r.channels() != 1 || r.type() != SampleType::f32 || k < 0 || k > 16 || w < 1 || h < 1 ||
        r.width() != ((w - 1) >> k) + 1 || r.height() != ((h - 1) >> k) + 1)
      throw Error(ErrorKind::usage, "Gabor response map " + std::to_string(i) +
                                        " is not a 1-channel f32 map of level " + std::to_string(k) +
                                        " of a " + std::to_string(w) + "x" + std::to_string(h) + " image");
  }
  for (const Superpixels* sp : scales) {
    if (!sp || sp->labels.empty() || sp->labels.channels() != 1 || sp->labels.type() != SampleType::u16 ||
        sp->count < 1)
      throw Error(ErrorKind::usage,
                  "Gabor features need super-pixel labels (1-channel u16) and a count >= 1");
    if (sp->labels.width() != w || sp->labels.height() != h)
      throw Error(ErrorKind::usage, "Gabor responses " + std::to_string(w) + "x" + std::to_string(h) +
                                        " do not match the " + std::to_string(sp->labels.width()) + "x" +
                                        std::to_string(sp->labels.height()) + " super-pixel labels");
  }
  const bool masked = !mask.empty();
  if (masked &&
      (mask.width() != w || mask.height() != h || mask.channels() != 1 || mask.type() != SampleType::u8))
    throw Error(ErrorKind::usage, "Gabor feature mask must be 1-channel u8 of the labels' size");

  const int n = responses.size();
  const std::size_t ns = scales.size();
  std::vector<PatchFeatures> out(ns);
  for (std::size_t s = 0; s < ns; ++s) {
    PatchFeatures& f = out[s];
    f.count = scales[s]->count;
    f.dims = 2 * n;
    f.values.assign(static_cast<std::size_t>(f.count) * f.dims, 0.0f);
    f.pixels.assign(static_cast<std::size_t>(f.count), 0);
    for (int y = 0; y < h; ++y) {
      const std::uint16_t* l = scales[s]->labels.row<std::uint16_t>(y);
      const std::uint8_t* m = masked ? mask.row<std::uint8_t>(y) : nullptr;
      for (int x = 0; x < w; ++x)
        if ((!m || m[x]) && l[x] < f.count) ++f.pixels[l[x]];
    }
  }
  // Runs of masked pixels with one label, per scale and row.
  struct Run {
    int x0, x1, label;
  };
  std::vector<std::vector<std::vector<Run>>> runs(ns,
                                                  std::vector<std::vector<Run>>(static_cast<std::size_t>(h)));
  for (std::size_t s = 0; s < ns; ++s)
    for (int y = 0; y < h; ++y) {
      const std::uint16_t* l = scales[s]->labels.row<std::uint16_t>(y);
      const std::uint8_t* m = masked ? mask.row<std::uint8_t>(y) : nullptr;
      auto& row_runs = runs[s][static_cast<std::size_t>(y)];
      for (int x = 0; x < w;) {
        if ((m && !m[x]) || l[x] >= out[s].count) {
          ++x;
          continue;
        }
        const int start = x;
        while (x < w && l[x] == l[start] && (!m || m[x])) ++x;
        row_runs.push_back({start, x, l[start]});
      }
    }
  // One map per task with its own accumulators (so threads never share a cache line of sums); each
  // row of a map is interpolated once and accumulated into every scale.
  cv::parallel_for_(cv::Range(0, n), [&](const cv::Range& range) {
    std::vector<std::vector<double>> sum(ns), sq(ns);
    std::vector<float> row(static_cast<std::size_t>(w));
    for (int i = range.start; i < range.end; ++i) {
      for (std::size_t s = 0; s < ns; ++s) {
        sum[s].assign(static_cast<std::size_t>(out[s].count), 0.0);
        sq[s].assign(static_cast<std::size_t>(out[s].count), 0.0);
      }
      for (int y = 0; y < h; ++y) {
        responses.sample_row(i, y, row.data());
        for (std::size_t s = 0; s < ns; ++s) {
          double* su = sum[s].data();
          double* sqr = sq[s].data();
          // A row crosses few super-pixels: sum each run in float (at most one row long), then
          // add it to the label's double accumulators.
          for (const Run& r : runs[s][static_cast<std::size_t>(y)]) {
            // Four independent partial sums, so the adds do not wait on each other.
            float a1[4] = {0.0f, 0.0f, 0.0f, 0.0f}, a2[4] = {0.0f, 0.0f, 0.0f, 0.0f};
            const float* v = row.data() + r.x0;
            const int len = r.x1 - r.x0;
            int x = 0;
            for (; x + 4 <= len; x += 4)
              for (int k = 0; k < 4; ++k) a1[k] += v[x + k], a2[k] += v[x + k] * v[x + k];
            for (; x < len; ++x) a1[0] += v[x], a2[0] += v[x] * v[x];
            su[r.label] += (a1[0] + a1[1]) + (a1[2] + a1[3]);
            sqr[r.label] += (a2[0] + a2[1]) + (a2[2] + a2[3]);
          }
        }
      }
      for (std::size_t s = 0; s < ns; ++s) {
        PatchFeatures& f = out[s];
        for (int p = 0; p < f.count; ++p) {
          const int np = f.pixels[static_cast<std::size_t>(p)];
          if (np == 0) continue;
          const double mean = sum[s][static_cast<std::size_t>(p)] / np;
          const double var = std::max(0.0, sq[s][static_cast<std::size_t>(p)] / np - mean * mean);
          f[p][i] = static_cast<float>(mean);
          f[p][n + i] = static_cast<float>(std::sqrt(var));
        }
      }
    }
  });
  return out;
}

PatchFeatures gabor_patch_features(const GaborResponses& responses, const Superpixels& sp,
                                   const Image& mask) {
  return std::move(gabor_patch_features(responses, std::vector<const Superpixels*>{&sp}, mask).front());
}

}  // namespace retarget
