// Tests of RTV structure smoothing: texture removed while a step edge survives, agreement with an
// independent direct solve of the same linear systems, flat input, types and channels, monotone
// iterations, progress, cancellation, reduced-size smoothing and real sample photos.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>
#include <random>
#include <stop_token>
#include <vector>

// Eigen is a private dependency of the core, so its include directory does not reach the tests.
#include <eigen3/Eigen/Sparse>
#include <eigen3/Eigen/SparseCholesky>

#include "cv_bridge.hpp"
#include "retarget/error.hpp"
#include "retarget/image.hpp"
#include "retarget/io.hpp"
#include "retarget/smoothing.hpp"
#include "support/samples.hpp"

namespace retarget {
namespace {

constexpr float kLeft = 0.3f, kRight = 0.7f;  // the two flat levels of the step image

// Two flat halves (a vertical step edge at x = w/2) with strong fine texture: a 2-px checkerboard
// of amplitude ±0.1 plus seeded noise of ±0.04. Per channel the levels are shifted a little so that
// colour images are not grey. Returned as f32 in [0,1].
Image textured_step(int w, int h, int channels = 1, unsigned seed = 7) {
  Image img(w, h, channels, SampleType::f32);
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> noise(-0.04f, 0.04f);
  for (int y = 0; y < h; ++y) {
    float* row = img.row<float>(y);
    for (int x = 0; x < w; ++x) {
      const float base = x < w / 2 ? kLeft : kRight;
      const float checker = ((x / 2 + y / 2) % 2 == 0) ? 0.1f : -0.1f;
      for (int c = 0; c < channels; ++c) row[x * channels + c] = base + 0.05f * c + checker + noise(rng);
    }
  }
  return img;
}

// The same step with a less regular texture: seeded Gaussian noise blurred to a grain of about 2 px,
// of standard deviation 0.08. Harder than the checkerboard, so its removal goes on over the
// iterations instead of being complete after the first two.
Image grainy_step(int w, int h) {
  cv::Mat grain(h, w, CV_32F);
  cv::RNG rng(3);
  rng.fill(grain, cv::RNG::NORMAL, 0.0, 1.0);
  cv::GaussianBlur(grain, grain, cv::Size(0, 0), 0.7);
  cv::Scalar mean, sd;
  cv::meanStdDev(grain, mean, sd);
  Image img(w, h, 1, SampleType::f32);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x)
      img.row<float>(y)[x] =
          std::clamp((x < w / 2 ? kLeft : kRight) + 0.08f * grain.at<float>(y, x) / static_cast<float>(sd[0]),
                     0.0f, 1.0f);
  return img;
}

// Converts any image to a one-channel f32 cv::Mat (channel c).
cv::Mat channel(const Image& img, int c = 0) {
  cv::Mat all;
  detail::as_mat(img).convertTo(all, CV_MAKETYPE(CV_32F, img.channels()),
                                img.type() == SampleType::u8    ? 1.0 / 255
                                : img.type() == SampleType::u16 ? 1.0 / 65535
                                                                : 1.0);
  cv::Mat one;
  cv::extractChannel(all, one, c);
  return one;
}

// High-pass variance (the image minus its 5x5 mean) inside both flat regions, away from the edge
// and the border: the energy of the fine texture.
double texture_energy(const Image& img, int c = 0) {
  const cv::Mat m = channel(img, c);
  cv::Mat low;
  cv::blur(m, low, cv::Size(5, 5), cv::Point(-1, -1), cv::BORDER_REFLECT_101);
  const cv::Mat high = m - low;
  const int w = m.cols, h = m.rows, margin = 8;
  double sum = 0.0, sum2 = 0.0;
  long count = 0;
  for (int y = margin; y < h - margin; ++y)
    for (int x = margin; x < w - margin; ++x) {
      if (std::abs(x - w / 2) < margin) continue;
      const double v = high.at<float>(y, x);
      sum += v;
      sum2 += v * v;
      ++count;
    }
  const double mean = sum / count;
  return sum2 / count - mean * mean;
}

// Contrast of the step measured right at the edge: mean of the 3 columns after it minus the mean of
// the 3 columns before it (rows away from the border). A blur that removes the texture by
// spreading the edge fails this; an edge-preserving smoother keeps it close to kRight - kLeft.
double step_contrast(const Image& img, int c = 0) {
  const cv::Mat m = channel(img, c);
  const int e = m.cols / 2;
  double left = 0.0, right = 0.0;
  int count = 0;
  for (int y = 8; y < m.rows - 8; ++y, ++count)
    for (int k = 1; k <= 3; ++k) {
      left += m.at<float>(y, e - k);
      right += m.at<float>(y, e + k - 1);
    }
  return (right - left) / (3.0 * count);
}

double mean_gradient_magnitude(const Image& img) {
  double total = 0.0;
  for (int c = 0; c < std::min(img.channels(), 3); ++c) {
    const cv::Mat m = channel(img, c);
    cv::Mat gx, gy, mag;
    cv::Sobel(m, gx, CV_32F, 1, 0, 3, 1.0 / 8);
    cv::Sobel(m, gy, CV_32F, 0, 1, 3, 1.0 / 8);
    cv::magnitude(gx, gy, mag);
    total += cv::mean(mag)[0];
  }
  return total;
}

void expect_unit_range(const Image& img) {
  ASSERT_EQ(img.type(), SampleType::f32);
  const float* v = reinterpret_cast<const float*>(img.data());
  const std::size_t n = static_cast<std::size_t>(img.width()) * img.height() * img.channels();
  for (std::size_t i = 0; i < n; ++i) {
    ASSERT_TRUE(std::isfinite(v[i])) << "sample " << i;
    ASSERT_GE(v[i], 0.0f) << "sample " << i;
    ASSERT_LE(v[i], 1.0f) << "sample " << i;
  }
}

// An independent reference of the same RTV iterations, in double precision with Eigen's direct
// sparse Cholesky solve on an assembled matrix: weights as in the authors' reference code
// (u = 1/max(|∂(G_σ∗S)|, 1e-3), w = 1/max(|∇S|, ε_s), channel averages, λ/2, σ halved down to 0.5).
cv::Mat reference_rtv(const cv::Mat& input /*CV_64FC(C)*/, const SmoothingOptions& o) {
  const int w = input.cols, h = input.rows, nc = input.channels(), n = w * h;
  cv::Mat s = input.clone();
  double sigma = o.sigma;
  for (int it = 0; it < o.iterations; ++it) {
    const int ksize = std::max(3, static_cast<int>(std::lround(5.0 * sigma)) | 1);
    cv::Mat g;
    cv::GaussianBlur(s, g, cv::Size(ksize, ksize), sigma, sigma, cv::BORDER_REFLECT_101);
    auto at = [&](const cv::Mat& m, int x, int y, int c) {
      return m.ptr<double>(std::min(y, h - 1))[std::min(x, w - 1) * nc + c];
    };
    std::vector<Eigen::Triplet<double>> t;
    std::vector<double> diag(n, 1.0);
    for (int y = 0; y < h; ++y)
      for (int x = 0; x < w; ++x) {
        double grad = 0, ux = 0, uy = 0;
        for (int c = 0; c < nc; ++c) {
          const double fx = at(s, x + 1, y, c) - at(s, x, y, c), fy = at(s, x, y + 1, c) - at(s, x, y, c);
          grad += std::sqrt(fx * fx + fy * fy);
          ux += std::abs(at(g, x + 1, y, c) - at(g, x, y, c));
          uy += std::abs(at(g, x, y + 1, c) - at(g, x, y, c));
        }
        const double wt = 0.5 * o.lambda / std::max(grad / nc, static_cast<double>(o.sharpness));
        const int p = y * w + x;
        if (x + 1 < w) {
          const double cx = wt / std::max(ux / nc, 1e-3);
          t.emplace_back(p, p + 1, -cx);
          t.emplace_back(p + 1, p, -cx);
          diag[p] += cx;
          diag[p + 1] += cx;
        }
        if (y + 1 < h) {
          const double cy = wt / std::max(uy / nc, 1e-3);
          t.emplace_back(p, p + w, -cy);
          t.emplace_back(p + w, p, -cy);
          diag[p] += cy;
          diag[p + w] += cy;
        }
      }
    for (int p = 0; p < n; ++p) t.emplace_back(p, p, diag[p]);
    Eigen::SparseMatrix<double> a(n, n);
    a.setFromTriplets(t.begin(), t.end());
    Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>> ldlt(a);
    EXPECT_EQ(ldlt.info(), Eigen::Success);
    cv::Mat next(input.size(), input.type());
    for (int c = 0; c < nc; ++c) {
      Eigen::VectorXd b(n);
      for (int p = 0; p < n; ++p) b[p] = input.ptr<double>(0)[p * nc + c];
      const Eigen::VectorXd xs = ldlt.solve(b);
      for (int p = 0; p < n; ++p) next.ptr<double>(0)[p * nc + c] = xs[p];
    }
    s = next;
    sigma = std::max(0.5, sigma / 2);
  }
  return s;
}

double max_abs_difference(const Image& a, const cv::Mat& ref) {
  cv::Mat a64;
  detail::as_mat(a).convertTo(a64, CV_MAKETYPE(CV_64F, a.channels()));
  return cv::norm(a64, ref, cv::NORM_INF);
}

double mean_abs_difference(const Image& a, const Image& b) {
  return cv::norm(detail::as_mat(a), detail::as_mat(b), cv::NORM_L1) /
         (static_cast<double>(a.width()) * a.height() * a.channels());
}

TEST(Smoothing, RemovesTextureAndKeepsTheStepEdge) {
  const Image in = textured_step(160, 120);
  const Image out = smooth_structure(in);
  ASSERT_EQ(out.width(), in.width());
  ASSERT_EQ(out.height(), in.height());
  // Measured: the texture energy drops by about 4e5 and the contrast is 0.395 of 0.4.
  const double before = texture_energy(in), after = texture_energy(out);
  EXPECT_GT(before / after, 100.0) << "texture energy " << before << " -> " << after;
  const double contrast = step_contrast(out);
  EXPECT_GT(contrast, 0.85 * (kRight - kLeft)) << "edge contrast " << contrast;
  // The flat levels themselves are kept (texture averages out to them).
  EXPECT_NEAR(channel(out).at<float>(60, 30), kLeft, 0.05);
  EXPECT_NEAR(channel(out).at<float>(60, 130), kRight, 0.05);
}

// The two criteria above are not trivially met: a Gaussian blur strong enough to remove as much
// texture spreads the edge and fails the contrast test, and the identity fails the texture test.
TEST(Smoothing, CriteriaRejectBlurAndIdentity) {
  const Image in = textured_step(160, 120);
  Image blurred(in.width(), in.height(), 1, SampleType::f32);
  cv::Mat dst = detail::as_mat(blurred);
  cv::GaussianBlur(detail::as_mat(in), dst, cv::Size(0, 0), 2.0);
  EXPECT_GT(texture_energy(in) / texture_energy(blurred), 5.0);
  EXPECT_LT(step_contrast(blurred), 0.7 * (kRight - kLeft));
  EXPECT_LT(texture_energy(in) / texture_energy(in), 5.0);
}

TEST(Smoothing, ColourImageKeepsEdgeInEveryChannel) {
  const Image in = textured_step(120, 90, 3);
  const Image out = smooth_structure(in);
  ASSERT_EQ(out.channels(), 3);
  for (int c = 0; c < 3; ++c) {
    EXPECT_GT(texture_energy(in, c) / texture_energy(out, c), 5.0) << "channel " << c;
    EXPECT_GT(step_contrast(out, c), 0.7 * (kRight - kLeft)) << "channel " << c;
  }
}

// Our MIC-preconditioned lockstep CG against Eigen's direct solve of independently assembled systems.
TEST(Smoothing, MatchesDirectSolveOfTheSameSystems) {
  for (int channels : {1, 3}) {
    const Image in = textured_step(37, 29, channels, 3);
    cv::Mat in64;
    detail::as_mat(in).convertTo(in64, CV_MAKETYPE(CV_64F, channels));
    for (int iterations : {1, 4}) {
      SmoothingOptions o;
      o.iterations = iterations;
      o.cg_tolerance = 1e-6f;
      const double err = max_abs_difference(smooth_structure(in, o), reference_rtv(in64, o));
      EXPECT_LT(err, 2e-3) << channels << " channels, " << iterations << " iterations";
    }
  }
}

// The reference's loose tolerance (0.1) is enough: with the MIC preconditioner the result is close
// to the exact one (measured: 3e-4 here, 3-5e-3 on the sample photos, about 1/255).
TEST(Smoothing, DefaultToleranceIsCloseToExact) {
  const Image in = textured_step(160, 120, 3);
  SmoothingOptions exact;
  exact.cg_tolerance = 1e-6f;
  const Image loose = smooth_structure(in), tight = smooth_structure(in, exact);
  EXPECT_LT(mean_abs_difference(loose, tight), 0.003);
}

TEST(Smoothing, FlatImageStaysFlat) {
  for (int channels : {1, 3}) {
    Image in(64, 48, channels, SampleType::u8);
    std::memset(in.data(), 102, in.size_bytes());  // 0.4
    const Image out = smooth_structure(in);
    const float* v = reinterpret_cast<const float*>(out.data());
    for (std::size_t i = 0; i < static_cast<std::size_t>(64 * 48 * channels); ++i)
      ASSERT_NEAR(v[i], 0.4f, 1e-5f) << "sample " << i;
  }
}

TEST(Smoothing, AllTypesAndChannelCounts) {
  const Image base = textured_step(50, 40, 4, 11);  // RGBA-sized source; channel subsets below
  for (SampleType type : {SampleType::u8, SampleType::u16, SampleType::f32})
    for (int channels = 1; channels <= 4; ++channels) {
      Image src(50, 40, channels, SampleType::f32);
      for (int y = 0; y < 40; ++y)
        for (int x = 0; x < 50; ++x)
          for (int c = 0; c < channels; ++c)
            src.row<float>(y)[x * channels + c] = base.row<float>(y)[x * 4 + c];
      const Image in = convert(src, type);
      const Image out = smooth_structure(in);
      SCOPED_TRACE(testing::Message() << channels << " channels, type " << static_cast<int>(type));
      ASSERT_EQ(out.width(), 50);
      ASSERT_EQ(out.height(), 40);
      ASSERT_EQ(out.channels(), channels);
      expect_unit_range(out);
      EXPECT_GT(texture_energy(in) / texture_energy(out), 3.0);
      if (in.has_alpha()) {  // alpha is carried over, not smoothed
        const cv::Mat a_in = channel(in, channels - 1), a_out = channel(out, channels - 1);
        EXPECT_LT(cv::norm(a_in, a_out, cv::NORM_INF), 1e-6);
      }
    }
}

TEST(Smoothing, FloatInputIsClampedAndNonFiniteIsRejected) {
  Image in = textured_step(40, 30);
  in.row<float>(3)[3] = 7.0f;
  in.row<float>(4)[4] = -2.0f;
  expect_unit_range(smooth_structure(in));
  in.row<float>(5)[5] = std::nanf("");
  try {
    smooth_structure(in);
    FAIL() << "NaN input was accepted";
  } catch (const Error& e) {
    EXPECT_EQ(e.kind(), ErrorKind::bad_input);
  }
}

TEST(Smoothing, TinyAndThinImages) {
  for (auto [w, h] : {std::pair{1, 1}, {1, 17}, {23, 1}, {2, 2}}) {
    Image in(w, h, 3, SampleType::u8);
    for (std::size_t i = 0; i < in.size_bytes(); ++i)
      reinterpret_cast<std::uint8_t*>(in.data())[i] = (i * 37) % 256;
    const Image out = smooth_structure(in);
    EXPECT_EQ(out.width(), w);
    EXPECT_EQ(out.height(), h);
    expect_unit_range(out);
  }
}

TEST(Smoothing, MoreIterationsAreSmoother) {
  // Measured texture energy: 4.5e-3 in, then 2.4e-5, 2.3e-6, 8.2e-7, 4.6e-7 after 1..4 iterations.
  const Image in = grainy_step(160, 120);
  double previous = texture_energy(in);
  for (int iterations = 1; iterations <= 4; ++iterations) {
    SmoothingOptions o;
    o.iterations = iterations;
    const double e = texture_energy(smooth_structure(in, o));
    EXPECT_LT(e, 0.9 * previous) << iterations << " iterations";
    EXPECT_GT(step_contrast(smooth_structure(in, o)), 0.85 * (kRight - kLeft)) << iterations << " iterations";
    previous = e;
  }
}

TEST(Smoothing, ZeroIterationsReturnsTheInputAsFloat) {
  const Image in = convert(textured_step(30, 20), SampleType::u16);
  SmoothingOptions o;
  o.iterations = 0;
  const Image out = smooth_structure(in, o);
  EXPECT_LT(mean_abs_difference(out, convert(in, SampleType::f32)), 1e-7);
}

TEST(Smoothing, IsDeterministic) {
  const Image in = textured_step(97, 61, 3);
  const Image a = smooth_structure(in), b = smooth_structure(in);
  ASSERT_EQ(a.size_bytes(), b.size_bytes());
  EXPECT_EQ(std::memcmp(a.data(), b.data(), a.size_bytes()), 0);
}

// Partial sums are added in a fixed order, so the thread count does not change a single bit.
TEST(Smoothing, IsIndependentOfThreadCount) {
  const Image in = textured_step(97, 61, 3);
  const int threads = cv::getNumThreads();
  cv::setNumThreads(1);
  const Image one = smooth_structure(in);
  cv::setNumThreads(threads);
  const Image all = smooth_structure(in);
  EXPECT_EQ(std::memcmp(one.data(), all.data(), one.size_bytes()), 0);
}

TEST(Smoothing, ReportsProgressPerIteration) {
  std::vector<Progress> seen;
  JobControl job;
  job.on_progress = [&](const Progress& p) { seen.push_back(p); };
  smooth_structure(textured_step(40, 30), {}, job);
  ASSERT_EQ(seen.size(), 4u);
  for (int i = 0; i < 4; ++i) {
    EXPECT_EQ(seen[i].stage, "smoothing");
    EXPECT_EQ(seen[i].iteration, i + 1);
    EXPECT_DOUBLE_EQ(seen[i].fraction, (i + 1) / 4.0);
  }
}

TEST(Smoothing, TriggeredStopTokenCancels) {
  std::stop_source stop;
  stop.request_stop();
  JobControl job;
  job.stop = stop.get_token();
  try {
    smooth_structure(textured_step(40, 30), {}, job);
    FAIL() << "not cancelled";
  } catch (const Error& e) {
    EXPECT_EQ(e.kind(), ErrorKind::cancelled);
  }
}

TEST(Smoothing, StopDuringTheRunCancelsBeforeTheNextIteration) {
  std::stop_source stop;
  int reports = 0;
  JobControl job;
  job.stop = stop.get_token();
  job.on_progress = [&](const Progress&) {
    ++reports;
    stop.request_stop();
  };
  try {
    smooth_structure(textured_step(80, 60, 3), {}, job);
    FAIL() << "not cancelled";
  } catch (const Error& e) {
    EXPECT_EQ(e.kind(), ErrorKind::cancelled);
  }
  EXPECT_EQ(reports, 1);
}

TEST(Smoothing, RejectsBadOptions) {
  const Image in = textured_step(20, 20);
  auto expect_usage = [&](SmoothingOptions o, const char* what) {
    try {
      smooth_structure(in, o);
      ADD_FAILURE() << what << " was accepted";
    } catch (const Error& e) {
      EXPECT_EQ(e.kind(), ErrorKind::usage) << what;
      EXPECT_EQ(std::string(e.what()).find('\n'), std::string::npos) << what;
    }
  };
  expect_usage({.lambda = -0.1f}, "negative lambda");
  expect_usage({.lambda = std::nanf("")}, "NaN lambda");
  expect_usage({.sigma = 0.0f}, "zero sigma");
  expect_usage({.sharpness = 0.0f}, "zero sharpness");
  expect_usage({.iterations = -1}, "negative iterations");
  expect_usage({.iterations = 21}, "21 iterations");
  expect_usage({.cg_tolerance = 0.0f}, "zero tolerance");
  expect_usage({.cg_tolerance = 1.0f}, "tolerance 1");
  expect_usage({.max_side = -5}, "negative max_side");
  expect_usage({.max_side = 8}, "max_side 8");
  try {
    smooth_structure(Image{});
    ADD_FAILURE() << "empty image was accepted";
  } catch (const Error& e) {
    EXPECT_EQ(e.kind(), ErrorKind::usage);
  }
}

// Reduced-size smoothing returns the input's size and stays close to the full-size result.
TEST(Smoothing, MaxSideApproximatesFullSize) {
  const Image in = textured_step(320, 240, 3);
  SmoothingOptions reduced;
  reduced.max_side = 160;
  const Image full = smooth_structure(in), half = smooth_structure(in, reduced);
  ASSERT_EQ(half.width(), 320);
  ASSERT_EQ(half.height(), 240);
  expect_unit_range(half);
  EXPECT_GT(texture_energy(in) / texture_energy(half), 5.0);
  EXPECT_LT(mean_abs_difference(full, half), 0.005);  // measured 9e-4
  SmoothingOptions larger;                            // max_side above the image size changes nothing
  larger.max_side = 400;
  const Image same = smooth_structure(in, larger);
  EXPECT_EQ(std::memcmp(same.data(), full.data(), full.size_bytes()), 0);
}

// reduced_output returns the reduced copy's smoothing itself: upsampled bilinearly it is what the
// upsampling path gives.
TEST(Smoothing, ReducedOutputIsTheReducedSmoothing) {
  const Image in = textured_step(320, 240, 3);
  SmoothingOptions upsampled;
  upsampled.max_side = 160;
  SmoothingOptions reduced = upsampled;
  reduced.reduced_output = true;
  const Image small = smooth_structure(in, reduced), big = smooth_structure(in, upsampled);
  ASSERT_EQ(small.width(), 160);
  ASSERT_EQ(small.height(), 120);
  ASSERT_EQ(small.channels(), 3);
  expect_unit_range(small);
  cv::Mat up;
  cv::resize(retarget::detail::as_mat(small), up, cv::Size(320, 240), 0, 0, cv::INTER_LINEAR);
  EXPECT_LT(mean_abs_difference(retarget::detail::to_image(up), big), 1e-4);
  SmoothingOptions small_photo = reduced;  // a photo within max_side is smoothed at its size
  small_photo.max_side = 400;
  EXPECT_EQ(smooth_structure(in, small_photo).width(), 320);
}

// Measured ratios of the mean gradient magnitude, out/in: grass 0.24, dandelions 0.40 (whose
// background is already out of focus, so there is less texture to remove).
TEST(Smoothing, RealSamplesLoseMostOfTheirGradient) {
  for (auto [name, bound] : {std::pair{"grass.png", 0.35}, {"dandelions.jpg", 0.5}}) {
    const std::filesystem::path path = test::sample_path(name);
    const Image in = load_photo(path).pixels;
    const Image out = smooth_structure(in);
    ASSERT_EQ(out.channels(), in.channels());
    const double before = mean_gradient_magnitude(in), after = mean_gradient_magnitude(out);
    EXPECT_LT(after, bound * before) << name << ": mean gradient " << before << " -> " << after;
  }
}

}  // namespace
}  // namespace retarget
