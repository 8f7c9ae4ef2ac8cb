// Tests of SLIC super-pixels: count, connectivity, contiguity, compactness, edge adherence,
// determinism and input validation.
#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <opencv2/core.hpp>
#include <random>
#include <stop_token>
#include <thread>
#include <vector>

#include "retarget/error.hpp"
#include "retarget/slic.hpp"
#include "support/cpu_time.hpp"

namespace retarget {
namespace {

// A colourful test picture: smooth colour ramps, a few discs and mild noise, seeded.
Image synthetic_photo(int w, int h, unsigned seed = 1) {
  Image img(w, h, 3, SampleType::u8);
  std::mt19937 rng(seed);
  std::normal_distribution<float> noise(0.0f, 4.0f);
  for (int y = 0; y < h; ++y) {
    auto* row = img.row<std::uint8_t>(y);
    for (int x = 0; x < w; ++x) {
      float r = 255.0f * x / w, g = 255.0f * y / h, b = 128.0f + 100.0f * std::sin(0.02f * (x + y));
      for (int k = 0; k < 4; ++k) {
        const float cx = w * (0.2f + 0.2f * k), cy = h * (0.3f + 0.15f * k), rad = 0.1f * h + 5 * k;
        if ((x - cx) * (x - cx) + (y - cy) * (y - cy) < rad * rad) {
          r = 40.0f * k;
          g = 250.0f - 50.0f * k;
          b = 30.0f;
        }
      }
      row[3 * x] = static_cast<std::uint8_t>(std::clamp(r + noise(rng), 0.0f, 255.0f));
      row[3 * x + 1] = static_cast<std::uint8_t>(std::clamp(g + noise(rng), 0.0f, 255.0f));
      row[3 * x + 2] = static_cast<std::uint8_t>(std::clamp(b + noise(rng), 0.0f, 255.0f));
    }
  }
  return img;
}

int label_at(const Superpixels& sp, int x, int y) {
  return sp.labels.row<std::uint16_t>(y)[x];
}

// Checks that labels are exactly 0..count-1 and that each label is one 4-connected component.
void expect_contiguous_and_connected(const Superpixels& sp) {
  const int w = sp.labels.width(), h = sp.labels.height();
  ASSERT_GT(sp.count, 0);
  std::vector<int> seen(sp.count, 0);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      const int l = label_at(sp, x, y);
      ASSERT_LT(l, sp.count);
      ++seen[l];
    }
  for (int l = 0; l < sp.count; ++l) EXPECT_GT(seen[l], 0) << "label " << l << " is unused";

  // Flood each label from its first pixel; the flood must reach all of its pixels.
  std::vector<std::uint8_t> visited(static_cast<std::size_t>(w) * h, 0);
  std::vector<int> components(sp.count, 0);
  std::vector<int> stack;
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      if (visited[y * w + x]) continue;
      const int l = label_at(sp, x, y);
      ++components[l];
      stack.assign(1, y * w + x);
      visited[y * w + x] = 1;
      while (!stack.empty()) {
        const int i = stack.back();
        stack.pop_back();
        const int px = i % w, py = i / w;
        const int nb[4][2] = {{px - 1, py}, {px + 1, py}, {px, py - 1}, {px, py + 1}};
        for (const auto& q : nb) {
          if (q[0] < 0 || q[1] < 0 || q[0] >= w || q[1] >= h) continue;
          const int j = q[1] * w + q[0];
          if (!visited[j] && label_at(sp, q[0], q[1]) == l) {
            visited[j] = 1;
            stack.push_back(j);
          }
        }
      }
    }
  int split = 0;
  for (int l = 0; l < sp.count; ++l) split += components[l] != 1;
  EXPECT_EQ(split, 0) << split << " labels have more than one connected component";
}

TEST(Slic, CountNearRequestedAndLabelsConnected) {
  const Image img = synthetic_photo(500, 333);
  for (int m : {100, 500, 1000}) {
    SCOPED_TRACE(m);
    const Superpixels sp = slic(img, {.superpixels = m});
    EXPECT_EQ(sp.labels.width(), 500);
    EXPECT_EQ(sp.labels.height(), 333);
    EXPECT_EQ(sp.labels.channels(), 1);
    EXPECT_EQ(sp.labels.type(), SampleType::u16);
    EXPECT_GE(sp.count, 0.7 * m);
    EXPECT_LE(sp.count, 1.3 * m);
    expect_contiguous_and_connected(sp);
  }
}

TEST(Slic, CompactOnFlatImage) {
  Image flat(400, 300, 3, SampleType::u8);
  std::fill(flat.data(), flat.data() + flat.size_bytes(), std::byte{128});
  const int m = 300;
  const Superpixels sp = slic(flat, {.superpixels = m});
  const double s = std::sqrt(400.0 * 300.0 / m);
  std::vector<int> x0(sp.count, 1 << 30), x1(sp.count, -1), y0(sp.count, 1 << 30), y1(sp.count, -1);
  for (int y = 0; y < 300; ++y)
    for (int x = 0; x < 400; ++x) {
      const int l = label_at(sp, x, y);
      x0[l] = std::min(x0[l], x);
      x1[l] = std::max(x1[l], x);
      y0[l] = std::min(y0[l], y);
      y1[l] = std::max(y1[l], y);
    }
  int too_big = 0;
  for (int l = 0; l < sp.count; ++l)
    too_big += (x1[l] - x0[l] + 1 > 2.5 * s) || (y1[l] - y0[l] + 1 > 2.5 * s);
  EXPECT_EQ(too_big, 0) << "of " << sp.count << " super-pixels, S = " << s;
  expect_contiguous_and_connected(sp);
}

TEST(Slic, BoundariesFollowStrongStepEdge) {
  // A noisy step at a column that no seed grid line falls on.
  const int w = 400, h = 300, edge = 173;
  Image img(w, h, 3, SampleType::u8);
  std::mt19937 rng(7);
  std::normal_distribution<float> noise(0.0f, 6.0f);
  for (int y = 0; y < h; ++y) {
    auto* row = img.row<std::uint8_t>(y);
    for (int x = 0; x < w; ++x)
      for (int c = 0; c < 3; ++c) {
        const float base = x < edge ? (c == 0 ? 200.0f : 60.0f) : (c == 2 ? 210.0f : 50.0f);
        row[3 * x + c] = static_cast<std::uint8_t>(std::clamp(base + noise(rng), 0.0f, 255.0f));
      }
  }
  const Superpixels sp = slic(img, {.superpixels = 300});
  std::vector<int> left(sp.count, 0), right(sp.count, 0);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) (x < edge ? left : right)[label_at(sp, x, y)]++;
  int straddling = 0;
  for (int l = 0; l < sp.count; ++l) straddling += std::min(left[l], right[l]) > 0;
  EXPECT_LE(straddling, 1) << "of " << sp.count << " super-pixels";
}

TEST(Slic, DeterministicWhateverTheThreadCount) {
  const Image img = synthetic_photo(320, 240, 3);
  const Superpixels a = slic(img, {.superpixels = 200});
  const int threads = cv::getNumThreads();
  cv::setNumThreads(1);
  const Superpixels b = slic(img, {.superpixels = 200});
  cv::setNumThreads(threads);
  ASSERT_EQ(a.count, b.count);
  EXPECT_TRUE(std::equal(a.labels.data(), a.labels.data() + a.labels.size_bytes(), b.labels.data()));
}

TEST(Slic, AcceptsGreyU16AndTinyImages) {
  Image grey(64, 48, 1, SampleType::u16);
  for (int y = 0; y < 48; ++y)
    for (int x = 0; x < 64; ++x)
      grey.row<std::uint16_t>(y)[x] = static_cast<std::uint16_t>(x < 30 ? 1000 : 60000);
  const Superpixels sp = slic(grey, {.superpixels = 20});
  EXPECT_GE(sp.count, 14);
  EXPECT_LE(sp.count, 26);
  expect_contiguous_and_connected(sp);

  // More super-pixels than pixels: at most one per pixel.
  const Superpixels tiny = slic(Image(3, 2, 3, SampleType::f32), {.superpixels = 100});
  EXPECT_GE(tiny.count, 1);
  EXPECT_LE(tiny.count, 6);
  expect_contiguous_and_connected(tiny);
}

TEST(Slic, RejectsBadArguments) {
  const Image img = synthetic_photo(32, 32);
  EXPECT_THROW(slic(Image{}), Error);
  EXPECT_THROW(slic(img, {.superpixels = 0}), Error);
  EXPECT_THROW(slic(img, {.superpixels = 100000}), Error);
  EXPECT_THROW(slic(img, {.compactness = -1.0f}), Error);
  EXPECT_THROW(slic(img, {.iterations = 0}), Error);
  try {
    slic(img, {.superpixels = 0});
  } catch (const Error& e) {
    EXPECT_EQ(e.kind(), ErrorKind::usage);
  }
}

TEST(Slic, StopsWithinAnIteration) {
  // A 2048x1365 photo takes ~0.1-0.3 s per k-means iteration on the 2-core machine; a stop requested
  // before the call ends it at once, one requested during it within about an iteration.
  const Image image = synthetic_photo(2048, 1365, 3);
  std::stop_source stopped;
  stopped.request_stop();
  EXPECT_THROW(slic(image, {}, JobControl{stopped.get_token(), {}}), Error);

  std::stop_source stop;
  std::chrono::steady_clock::time_point stopped_at;
  double stopped_cpu_ms = 0;
  std::jthread canceller([&] {
    std::this_thread::sleep_for(std::chrono::milliseconds(300));
    stopped_at = std::chrono::steady_clock::now();
    stopped_cpu_ms = retarget::test::process_cpu_ms();
    stop.request_stop();
  });
  bool cancelled = false;
  try {
    slic(image, {.superpixels = 1000, .compactness = 10.0f, .iterations = 1000},
         JobControl{stop.get_token(), {}});
  } catch (const Error& e) {
    cancelled = e.kind() == ErrorKind::cancelled;
  }
  const auto returned_at = std::chrono::steady_clock::now();
  const double returned_cpu_ms = retarget::test::process_cpu_ms();
  canceller.join();
  EXPECT_TRUE(cancelled);
  const double latency = std::chrono::duration<double, std::milli>(returned_at - stopped_at).count();
  // About an iteration of work after the request, as processor time, which a loaded machine does
  // not inflate (1000 iterations would take minutes).
  EXPECT_LT(returned_cpu_ms - stopped_cpu_ms, 1000.0);
  std::printf("slic stop latency %.1f ms (%.1f ms of processor time)\n", latency,
              returned_cpu_ms - stopped_cpu_ms);
}

}  // namespace
}  // namespace retarget
