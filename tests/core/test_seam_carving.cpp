// Seam carving: seam validity and optimality (against a plain reference DP), hard protect/discard,
// energy ordering, source mapping, removal and insertion for every sample type, cancellation.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <random>
#include <set>
#include <stop_token>
#include <vector>

#include "retarget/error.hpp"
#include "retarget/seam_carving.hpp"
#include "support/images.hpp"

using retarget::Error;
using retarget::ErrorKind;
using retarget::Image;
using retarget::Resample;
using retarget::SampleType;
using retarget::Seam;

using retarget::test::filled;
using retarget::test::noise_f32;

namespace {

// An image whose pixel value is its source column, to follow pixels through removals.
Image column_index(int w, int h) {
  Image img(w, h, 1, SampleType::f32);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) img.row<float>(y)[x] = static_cast<float>(x);
  return img;
}

void expect_valid_sequential(const std::vector<Seam>& seams, int w, int h) {
  for (std::size_t i = 0; i < seams.size(); ++i) {
    ASSERT_EQ(seams[i].size(), static_cast<std::size_t>(h));
    for (int y = 0; y < h; ++y) {
      ASSERT_GE(seams[i][y], 0);
      ASSERT_LT(seams[i][y], w - static_cast<int>(i));
      if (y > 0) {
        ASSERT_LE(std::abs(seams[i][y] - seams[i][y - 1]), 1) << "seam " << i << " row " << y;
      }
    }
  }
}

// The reference: forward energy written out plainly over a row-vector image, to check that every
// seam of find_seams (incremental updates included) is a minimum one.
struct Reference {
  std::vector<std::vector<double>> lum, cost;
  double weight = 4.0;

  double cu(int y, int x) const {
    const auto& r = lum[y];
    const int w = static_cast<int>(r.size());
    return std::abs(r[std::min(x + 1, w - 1)] - r[std::max(x - 1, 0)]);
  }
  // Cost of reaching (y, x) from (y-1, x + d).
  double step(int y, int x, int d) const {
    const auto& r = lum[y];
    const int w = static_cast<int>(r.size());
    double e = cu(y, x);
    if (d == -1) e += std::abs(lum[y - 1][x] - r[std::max(x - 1, 0)]);
    if (d == 1) e += std::abs(lum[y - 1][x] - r[std::min(x + 1, w - 1)]);
    return e;
  }
  double best() const {
    const int h = static_cast<int>(lum.size()), w = static_cast<int>(lum[0].size());
    std::vector<double> prev(w), cur(w);
    for (int x = 0; x < w; ++x) prev[x] = cost[0][x] + cu(0, x);
    for (int y = 1; y < h; ++y) {
      for (int x = 0; x < w; ++x) {
        double m = INFINITY;
        for (int d = -1; d <= 1; ++d)
          if (x + d >= 0 && x + d < w) m = std::min(m, prev[x + d] + step(y, x, d));
        cur[x] = m + cost[y][x];
      }
      std::swap(prev, cur);
    }
    return *std::min_element(prev.begin(), prev.end());
  }
  double of(const Seam& s) const {
    double total = cost[0][s[0]] + cu(0, s[0]);
    for (std::size_t y = 1; y < s.size(); ++y)
      total += cost[y][s[y]] + step(static_cast<int>(y), s[y], s[y - 1] - s[y]);
    return total;
  }
  void remove(const Seam& s) {
    for (std::size_t y = 0; y < s.size(); ++y) {
      lum[y].erase(lum[y].begin() + s[y]);
      cost[y].erase(cost[y].begin() + s[y]);
    }
  }
};

}  // namespace

TEST(SeamCarving, RemovesExactlyKConnectedSeams) {
  Image img(64, 48, 3, SampleType::u8);
  std::mt19937 rng(3);
  for (std::size_t i = 0; i < img.size_bytes(); ++i) img.data()[i] = static_cast<std::byte>(rng() & 0xff);
  const Image sig = noise_f32(64, 48, 4, 0.01f, 0.99f);
  const auto seams = retarget::find_seams(img, sig, 25);
  ASSERT_EQ(seams.size(), 25u);
  expect_valid_sequential(seams, 64, 48);
  const Image out = retarget::remove_seams(img, seams);
  EXPECT_EQ(out.width(), 64 - 25);
  EXPECT_EQ(out.height(), 48);
  EXPECT_EQ(out.channels(), 3);
}

TEST(SeamCarving, EverySeamIsAMinimumSeam) {
  // Many seams over a small image exercise the incremental update and the hole compaction.
  const int w = 90, h = 40, k = 80;
  const Image img = noise_f32(w, h, 11);
  const Image sig = noise_f32(w, h, 12, 0.02f, 0.98f);
  const auto seams = retarget::find_seams(img, sig, k);
  expect_valid_sequential(seams, w, h);
  Reference ref;
  for (int y = 0; y < h; ++y) {
    ref.lum.emplace_back(img.row<float>(y), img.row<float>(y) + w);
    std::vector<double> c;
    for (int x = 0; x < w; ++x) c.push_back(4.0 * static_cast<double>(sig.row<float>(y)[x]));
    ref.cost.push_back(c);
  }
  for (int i = 0; i < k; ++i) {
    const double best = ref.best();
    EXPECT_NEAR(ref.of(seams[i]), best, 1e-4 * (1.0 + std::abs(best))) << "seam " << i;
    ref.remove(seams[i]);
  }
}

TEST(SeamCarving, CountMayEqualTheWidth) {
  const Image img = noise_f32(7, 5, 1);
  const auto seams = retarget::find_seams(img, noise_f32(7, 5, 2, 0.1f, 0.9f), 7);
  ASSERT_EQ(seams.size(), 7u);
  for (int y = 0; y < 5; ++y) EXPECT_EQ(seams.back()[y], 0);
  EXPECT_THROW(retarget::remove_seams(img, seams), Error);  // nothing would be left
}

TEST(SeamCarving, HandlesOneRowAndOneColumnImages) {
  const auto single = retarget::find_seams(noise_f32(1, 1, 1), filled(1, 1, 0.5f), 1);
  ASSERT_EQ(single.size(), 1u);
  EXPECT_EQ(single[0], Seam{0});
  Image row = filled(6, 1, 0.5f);
  row.row<float>(0)[4] = 0.1f;  // the cheapest pixel of the row goes first
  const auto seams = retarget::find_seams(noise_f32(6, 1, 2), row, 3, {.significance_weight = 100.0f});
  ASSERT_EQ(seams.size(), 3u);
  EXPECT_EQ(seams[0], Seam{4});
  EXPECT_EQ(retarget::remove_seams(row, seams).width(), 3);
  const auto column = retarget::find_seams(noise_f32(1, 7, 3), filled(1, 7, 0.5f), 1);
  EXPECT_EQ(column[0], Seam(7, 0));
}

TEST(SeamCarving, NeverCrossesAProtectedBlobWhileAnotherPathExists) {
  const int w = 60, h = 40;
  const Image img = noise_f32(w, h, 21);
  Image sig = noise_f32(w, h, 22, 0.0f, 0.05f);  // low significance: the blob would attract seams
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) sig.row<float>(y)[x] = std::max(sig.row<float>(y)[x], 1.0f / 255);
  Image mask(w, h, 1, SampleType::f32);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x)
      if ((x - 30) * (x - 30) + (y - 20) * (y - 20) <= 100) {
        sig.row<float>(y)[x] = 1.0f;
        mask.row<float>(y)[x] = 1.0f;
      }
  // 39 columns never meet the blob, so 39 seams can avoid it.
  const int k = 39;
  const auto seams = retarget::find_seams(img, sig, k);
  for (int i = 0; i < k; ++i) {
    for (int y = 0; y < h; ++y)
      ASSERT_EQ(mask.row<float>(y)[seams[i][y]], 0.0f) << "seam " << i << " row " << y;
    mask = retarget::remove_seams(mask, {seams[i]});
  }
}

TEST(SeamCarving, PassesThroughTheGapsOfProtectedBars) {
  const int w = 40, h = 60;
  const Image img = noise_f32(w, h, 31);
  Image sig = noise_f32(w, h, 32, 0.01f, 0.5f);
  // Three protected bars across the whole width, each with a one-pixel gap a seam can reach.
  const int rows[3] = {10, 30, 50}, gaps[3] = {8, 20, 12};
  for (int b = 0; b < 3; ++b)
    for (int x = 0; x < w; ++x)
      if (x != gaps[b]) sig.row<float>(rows[b])[x] = 1.0f;
  const auto seams = retarget::find_seams(img, sig, 2);
  for (int b = 0; b < 3; ++b) EXPECT_EQ(seams[0][rows[b]], gaps[b]);
  // With the gaps gone no seam avoids the bars: the next crosses each exactly once.
  const Image after = retarget::remove_seams(sig, {seams[0]});
  int crossings = 0;
  for (int y = 0; y < h; ++y) crossings += after.row<float>(y)[seams[1][y]] >= 1.0f;
  EXPECT_EQ(crossings, 3);
}

// Rigid pixels rank above protected ones: with a protected bar across every column, seams cross
// the bar (each once) and never the rigid block, however few of its pixels a crossing would take.
TEST(SeamCarving, CrossesProtectedPixelsBeforeRigidOnes) {
  const int w = 40, h = 30;
  const Image img = noise_f32(w, h, 51);
  Image sig = noise_f32(w, h, 52, 0.01f, 0.5f);
  Image rigid(w, h, 1, SampleType::f32);
  for (int y = 5; y < 25; ++y)
    for (int x = 0; x < w; ++x) sig.row<float>(y)[x] = 1.0f;
  for (int y = 12; y < 14; ++y)
    for (int x = 10; x < 30; ++x) {
      sig.row<float>(y)[x] = retarget::kRigidSignificance;
      rigid.row<float>(y)[x] = 1.0f;
    }
  const int k = 15;  // 20 columns never meet the block
  const auto seams = retarget::find_seams(img, sig, k);
  for (int i = 0; i < k; ++i) {
    for (int y = 0; y < h; ++y)
      ASSERT_EQ(rigid.row<float>(y)[seams[i][y]], 0.0f) << "seam " << i << " row " << y;
    rigid = retarget::remove_seams(rigid, {seams[i]});
  }
}

TEST(SeamCarving, DiscardedStripeVanishesFirst) {
  const int w = 50, h = 30, x0 = 20, stripe = 6;
  const Image img = noise_f32(w, h, 41);
  Image sig = noise_f32(w, h, 42, 0.2f, 0.9f);
  for (int y = 0; y < h; ++y)
    for (int x = x0; x < x0 + stripe; ++x) sig.row<float>(y)[x] = 0.0f;
  const auto seams = retarget::find_seams(img, sig, stripe);
  const Image left = retarget::remove_seams(column_index(w, h), seams);
  ASSERT_EQ(left.width(), w - stripe);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w - stripe; ++x) {
      const float expected = static_cast<float>(x < x0 ? x : x + stripe);
      ASSERT_EQ(left.row<float>(y)[x], expected) << "row " << y;
    }
}

TEST(SeamCarving, FlatHalfGoesBeforeTexturedHalf) {
  const int w = 80, h = 40;
  Image img = noise_f32(w, h, 51);
  Image sig = noise_f32(w, h, 52, 0.4f, 0.9f);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w / 2; ++x) {
      img.row<float>(y)[x] = 0.5f;
      sig.row<float>(y)[x] = 0.02f;
    }
  const auto seams = retarget::find_seams(img, sig, 30);
  for (const Seam& s : retarget::seams_in_source(seams, w))
    for (int y = 0; y < h; ++y) ASSERT_LT(s[y], w / 2);
}

TEST(SeamCarving, WithoutForwardEnergyOnlySignificanceCounts) {
  const int w = 30, h = 20;
  Image sig = filled(w, h, 0.6f);
  for (int y = 0; y < h; ++y) sig.row<float>(y)[17] = 0.1f;
  retarget::SeamOptions opt;
  opt.forward_energy = false;
  const auto seams = retarget::find_seams(noise_f32(w, h, 5), sig, 1, opt);
  for (int y = 0; y < h; ++y) EXPECT_EQ(seams[0][y], 17);
}

TEST(SeamCarving, SeamsInSourceAreDisjointAndMatchRemoval) {
  const int w = 45, h = 25, k = 30;
  const auto seams = retarget::find_seams(noise_f32(w, h, 61), noise_f32(w, h, 62, 0.05f, 0.95f), k);
  const auto source = retarget::seams_in_source(seams, w);
  ASSERT_EQ(source.size(), static_cast<std::size_t>(k));
  const Image kept = retarget::remove_seams(column_index(w, h), seams);
  for (int y = 0; y < h; ++y) {
    std::set<int> removed;
    for (const Seam& s : source) {
      ASSERT_GE(s[y], 0);
      ASSERT_LT(s[y], w);
      EXPECT_TRUE(removed.insert(s[y]).second) << "two seams share pixel " << s[y] << " in row " << y;
    }
    int x = 0;
    for (int sx = 0; sx < w; ++sx)
      if (!removed.count(sx)) {
        EXPECT_EQ(kept.row<float>(y)[x++], static_cast<float>(sx));
      }
  }
}

template <class T>
void check_insertion(SampleType type, int channels, Resample mode) {
  const int w = 12, h = 6;
  Image img(w, h, channels, type);
  std::mt19937 rng(7);
  for (int y = 0; y < h; ++y) {
    T* p = img.row<T>(y);
    for (int i = 0; i < w * channels; ++i)
      p[i] =
          std::is_floating_point_v<T> ? static_cast<T>((rng() % 1000) / 1000.0) : static_cast<T>(rng() % 250);
  }
  const auto seqs = retarget::find_seams(img, filled(w, h, 0.5f), 5);
  const auto source = retarget::seams_in_source(seqs, w);
  const Image out = retarget::insert_seams(img, source, mode);
  ASSERT_EQ(out.width(), w + 5);
  ASSERT_EQ(out.height(), h);
  for (int y = 0; y < h; ++y) {
    std::vector<int> marked(w, 0);
    for (const Seam& s : source) marked[s[y]] = 1;
    int ox = 0;
    for (int x = 0; x < w; ++x) {
      // Every original pixel appears, in order; after a seam pixel comes the new one.
      for (int c = 0; c < channels; ++c)
        ASSERT_EQ(out.row<T>(y)[ox * channels + c], img.row<T>(y)[x * channels + c]);
      ++ox;
      if (!marked[x]) continue;
      const int nx = std::min(x + 1, w - 1);
      for (int c = 0; c < channels; ++c) {
        const double a = img.row<T>(y)[x * channels + c], b = img.row<T>(y)[nx * channels + c];
        const double expected = mode == Resample::nearest ? a : 0.5 * (a + b);
        EXPECT_NEAR(out.row<T>(y)[ox * channels + c], expected, std::is_floating_point_v<T> ? 1e-6 : 0.5);
      }
      ++ox;
    }
  }
}

TEST(SeamCarving, InsertSeamsGrowsByKAndKeepsOriginalsInOrder) {
  check_insertion<std::uint8_t>(SampleType::u8, 3, Resample::linear);
  check_insertion<std::uint8_t>(SampleType::u8, 1, Resample::nearest);
  check_insertion<std::uint16_t>(SampleType::u16, 4, Resample::linear);
  check_insertion<float>(SampleType::f32, 2, Resample::linear);
  check_insertion<float>(SampleType::f32, 3, Resample::nearest);
}

TEST(SeamCarving, InsertionAtTheLastColumnDuplicates) {
  Image img(3, 1, 1, SampleType::u8);
  img.row<std::uint8_t>(0)[0] = 10;
  img.row<std::uint8_t>(0)[1] = 20;
  img.row<std::uint8_t>(0)[2] = 41;
  const Image out = retarget::insert_seams(img, {{2}, {0}}, Resample::linear);
  ASSERT_EQ(out.width(), 5);
  const std::uint8_t expected[5] = {10, 15, 20, 41, 41};
  for (int x = 0; x < 5; ++x) EXPECT_EQ(out.row<std::uint8_t>(0)[x], expected[x]);
}

TEST(SeamCarving, RemoveWorksForEveryTypeAndChannelCount) {
  const int w = 10, h = 4;
  const auto seams = retarget::find_seams(noise_f32(w, h, 8), filled(w, h, 0.5f), 3);
  for (SampleType t : {SampleType::u8, SampleType::u16, SampleType::f32})
    for (int c = 1; c <= 4; ++c) {
      Image img(w, h, c, t);
      const Image out = retarget::remove_seams(img, seams);
      EXPECT_EQ(out.width(), w - 3);
      EXPECT_EQ(out.channels(), c);
      EXPECT_EQ(out.type(), t);
    }
}

TEST(SeamCarving, RejectsBadArguments) {
  const Image img = noise_f32(10, 5, 1);
  const Image sig = filled(10, 5, 0.5f);
  EXPECT_THROW(retarget::find_seams(img, sig, 11), Error);
  EXPECT_THROW(retarget::find_seams(img, sig, -1), Error);
  EXPECT_THROW(retarget::find_seams(img, filled(9, 5, 0.5f), 1), Error);
  EXPECT_THROW(retarget::find_seams(img, Image(10, 5, 1, SampleType::u8), 1), Error);
  try {
    retarget::remove_seams(img, {Seam{0, 2, 2, 2, 2}});  // jumps by two
    FAIL();
  } catch (const Error& e) {
    EXPECT_EQ(e.kind(), ErrorKind::usage);
  }
  EXPECT_THROW(retarget::remove_seams(img, {Seam{0, 0, 0}}), Error);  // wrong length
  EXPECT_THROW(retarget::insert_seams(img, {Seam(5, 3), Seam(5, 3)}, Resample::linear), Error);  // overlap
  EXPECT_THROW(retarget::insert_seams(img, {Seam(5, 10)}, Resample::linear), Error);             // outside
}

TEST(SeamCarving, ReportsProgressAndHonoursCancellation) {
  const Image img = noise_f32(120, 80, 2);
  const Image sig = filled(120, 80, 0.5f);
  std::stop_source stop;
  stop.request_stop();
  try {
    retarget::find_seams(img, sig, 10, {}, {stop.get_token(), {}});
    FAIL();
  } catch (const Error& e) {
    EXPECT_EQ(e.kind(), ErrorKind::cancelled);
  }

  // A stop during the run: the next seam must not be started.
  std::stop_source later;
  int reports = 0;
  double last = 0.0;
  retarget::JobControl job{later.get_token(), [&](const retarget::Progress& p) {
                             EXPECT_EQ(p.stage, "seams");
                             ++reports;
                             last = p.fraction;
                             if (p.iteration >= 5) later.request_stop();
                           }};
  try {
    retarget::find_seams(img, sig, 100, {}, job);
    FAIL();
  } catch (const Error& e) {
    EXPECT_EQ(e.kind(), ErrorKind::cancelled);
  }
  EXPECT_EQ(reports, 5);
  EXPECT_NEAR(last, 0.05, 1e-9);

  reports = 0;
  retarget::find_seams(img, sig, 50, {}, {std::stop_token{}, [&](const retarget::Progress& p) {
                                            ++reports;
                                            last = p.fraction;
                                          }});
  EXPECT_GE(reports, 10);
  EXPECT_DOUBLE_EQ(last, 1.0);
}
