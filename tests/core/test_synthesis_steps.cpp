// The steps of synthesize() on their own (core/src/synthesis_steps.hpp): the level plan, the T and
// T' regions, the sites of a level and the penalty groups, on the bundled sample photo.
#include <gtest/gtest.h>

#include <cstdint>
#include <filesystem>
#include <opencv2/imgproc.hpp>
#include <vector>

#include "cv_bridge.hpp"
#include "retarget/error.hpp"
#include "retarget/io.hpp"
#include "support/samples.hpp"
#include "synthesis_steps.hpp"

namespace retarget {
namespace {

using detail::CheckedInputs;
using detail::Level;
using detail::LevelPlan;
using detail::Regions;

Image sample_f32() {
  const Photo p = load_photo(test::sample_path("dandelions.jpg"));
  return convert(p.pixels, SampleType::f32);
}

// The photo scaled to tw x th as the initial result, with the BackwardMap of that scaling.
SynthesisInput scaled(const Image& photo, int tw, int th) {
  SynthesisInput in;
  in.exemplar = photo;
  Image initial(tw, th, 3, SampleType::f32);
  cv::Mat init = detail::as_mat(initial);
  cv::resize(detail::as_mat(photo), init, cv::Size(tw, th), 0, 0, cv::INTER_LINEAR);
  in.initial = std::move(initial);
  Image map(tw, th, 2, SampleType::f32);
  const float sx = static_cast<float>(photo.width()) / tw, sy = static_cast<float>(photo.height()) / th;
  for (int y = 0; y < th; ++y)
    for (int x = 0; x < tw; ++x) {
      map.row<float>(y)[2 * x] = (x + 0.5f) * sx - 0.5f;
      map.row<float>(y)[2 * x + 1] = (y + 0.5f) * sy - 0.5f;
    }
  in.backward_map = std::move(map);
  return in;
}

// 255 in the rows [y0, y1) of a w x h mask.
Image rows_mask(int w, int h, int y0, int y1) {
  Image m(w, h, 1, SampleType::u8);
  for (int y = y0; y < y1; ++y) std::fill_n(m.row<std::uint8_t>(y), w, 255);
  return m;
}

TEST(SynthesisSteps, ThePhotoSizeOfThePaperRunsItsThreeLevelsAndNoRefinement) {
  const Image photo = sample_f32();
  ASSERT_EQ(photo.width(), 500);
  const LevelPlan plan = detail::plan_levels(photo.width(), photo.height(), SynthesisOptions{});
  EXPECT_EQ(plan.levels, 3);
  EXPECT_EQ(plan.refine, 0);
  EXPECT_EQ(plan.total, 3);
  EXPECT_EQ(plan.first_option, 0);
  EXPECT_EQ(plan.shift(0), 2);
  EXPECT_FALSE(plan.refining(2));
  // Shares of sites x iterations: 8 iterations at 1/16 of the sites, 5 at 1/4, 3 at all of them.
  ASSERT_EQ(plan.progress_from.size(), 4u);
  EXPECT_DOUBLE_EQ(plan.progress_from[0], 0.0);
  EXPECT_DOUBLE_EQ(plan.progress_from[1], 0.5 / 4.75);
  EXPECT_DOUBLE_EQ(plan.progress_from[2], 1.75 / 4.75);
  EXPECT_DOUBLE_EQ(plan.progress_from[3], 1.0);
}

TEST(SynthesisSteps, A2048PxPhotoGetsRefinementLevelsAboveA512PxWorkingResolution) {
  const LevelPlan plan = detail::plan_levels(2048, 1364, SynthesisOptions{});
  EXPECT_EQ(plan.levels, 3);
  EXPECT_EQ(plan.refine, 2);
  EXPECT_EQ(plan.total, 5);
  EXPECT_EQ(detail::level_size(2048, plan.shift(2)), 512);  // the paper's finest level
  EXPECT_FALSE(plan.refining(2));
  EXPECT_TRUE(plan.refining(3));
  EXPECT_EQ(plan.option_index(3), 3);  // options.levels + 0
  for (int l = 0; l < plan.total; ++l) EXPECT_LT(plan.progress_from[l], plan.progress_from[l + 1]);
  EXPECT_DOUBLE_EQ(plan.progress_from.back(), 1.0);
}

TEST(SynthesisSteps, LevelsUnderTwoPatchesASideAreDroppedFromTheCoarseEnd) {
  SynthesisOptions o;
  // 60x40: the coarsest level would be 15x10, under 2 x 7 pixels high.
  LevelPlan plan = detail::plan_levels(60, 40, o);
  EXPECT_EQ(plan.levels, 2);
  EXPECT_EQ(plan.first_option, 1);  // the options of the two finest levels
  EXPECT_EQ(plan.option_index(0), 1);
  plan = detail::plan_levels(20, 20, o);
  EXPECT_EQ(plan.levels, 1);
  EXPECT_EQ(plan.total, 1);
}

TEST(SynthesisSteps, RegionsFollowTheMaskAndTheWholeImageRule) {
  const Image photo = sample_f32();
  const int w = photo.width(), h = photo.height();
  SynthesisInput input = scaled(photo, w / 2, h);
  input.exemplar_mask = rows_mask(w, h, h / 2, h);  // the lower half: texture
  input.initial_mask = rows_mask(w / 2, h, h / 2, h);
  SynthesisOptions o;
  const CheckedInputs in(input, o, {});
  EXPECT_EQ(in.ew, w);
  EXPECT_EQ(in.w, w / 2);

  Regions r = detail::synthesis_regions(input, in, o.whole_image_threshold, {});
  EXPECT_NEAR(r.t_fraction, static_cast<double>(h - h / 2) / h, 1e-12);
  EXPECT_FALSE(r.whole_image);
  EXPECT_FALSE(r.nothing_to_synthesize);
  ASSERT_FALSE(r.exemplar.empty());
  EXPECT_EQ(r.exemplar.row<std::uint8_t>(0)[0], 0);
  EXPECT_EQ(r.exemplar.row<std::uint8_t>(h - 1)[0], 255);

  // Under a threshold below the T fraction everything is synthesized but the kept pixels.
  input.initial_keep = rows_mask(w / 2, h, 0, 10);
  r = detail::synthesis_regions(input, in, 0.4f, {});
  EXPECT_TRUE(r.whole_image);
  EXPECT_TRUE(r.exemplar.empty());  // no exemplar pixel is kept: everything may be copied
  ASSERT_FALSE(r.output.empty());
  EXPECT_EQ(r.output.row<std::uint8_t>(5)[3], 0);
  EXPECT_EQ(r.output.row<std::uint8_t>(10)[3], 255);

  // A T' with no pixel leaves the initial result as it is.
  input.initial_keep = Image();
  input.initial_mask = rows_mask(w / 2, h, 0, 0);
  EXPECT_TRUE(detail::synthesis_regions(input, in, o.whole_image_threshold, {}).nothing_to_synthesize);

  input.exemplar_mask = rows_mask(w, h, 0, 0);
  EXPECT_THROW(detail::synthesis_regions(input, in, o.whole_image_threshold, {}), Error);
}

TEST(SynthesisSteps, SitesCoverEveryTPrimePixelAndOnlyTouchT) {
  const Image photo = sample_f32();
  const int w = photo.width(), h = photo.height();
  SynthesisInput input = scaled(photo, w / 2, h);
  input.exemplar_mask = rows_mask(w, h, h / 3, h);
  input.initial_mask = rows_mask(w / 2, h, h / 3, h);
  const SynthesisOptions o;
  const CheckedInputs in(input, o, {});
  const Regions regions = detail::synthesis_regions(input, in, o.whole_image_threshold, {});
  const LevelPlan plan = detail::plan_levels(in.ew, in.eh, o);
  const Level lv(in, regions, plan, plan.total - 1, {});  // the finest level: the target size
  ASSERT_EQ(lv.w, w / 2);
  ASSERT_EQ(lv.h, h);
  const detail::Sites sites = detail::make_sites(lv, o, {});
  ASSERT_FALSE(sites.list.empty());
  std::vector<int> covered(static_cast<std::size_t>(lv.w) * lv.h, 0);
  for (std::size_t i = 0; i < sites.list.size(); ++i) {
    const PatchSite& s = sites.list[i];
    bool touches = false;
    for (int dy = s.y0; dy <= s.y1; ++dy)
      for (int dx = s.x0; dx <= s.x1; ++dx) {
        const std::size_t p = static_cast<std::size_t>(s.y + dy) * lv.w + s.x + dx;
        ++covered[p];
        touches = touches || lv.mask[p];
      }
    EXPECT_TRUE(touches) << "site " << i;
    // The whole exemplar as far as the patch fits.
    EXPECT_EQ(sites.full[i].x0, -s.x0);
    EXPECT_EQ(sites.full[i].x1, lv.ew - 1 - s.x1);
  }
  // The grid finds every site again, once.
  std::vector<int> listed(sites.list.size(), 0);
  for (std::int32_t g : sites.grid)
    if (g >= 0) ++listed[static_cast<std::size_t>(g)];
  for (std::size_t i = 0; i < listed.size(); ++i) EXPECT_EQ(listed[i], 1) << "site " << i;
  for (std::size_t p = 0; p < covered.size(); ++p)
    if (lv.mask[p]) {
      ASSERT_GT(covered[p], 0) << "T' pixel " << p << " has no patch";
    }
}

TEST(SynthesisSteps, PenaltyGroupsPartitionTheSitesBySeed) {
  const Image photo = sample_f32();
  SynthesisInput input = scaled(photo, photo.width() / 2, photo.height());
  const SynthesisOptions o;
  const CheckedInputs in(input, o, {});
  const Regions regions = detail::synthesis_regions(input, in, o.whole_image_threshold, {});
  const LevelPlan plan = detail::plan_levels(in.ew, in.eh, o);
  const Level lv(in, regions, plan, 0, {});
  const detail::Sites sites = detail::make_sites(lv, o, {});
  const auto groups = detail::penalty_groups(sites, 16, o.spacing, 1);
  ASSERT_EQ(groups.size(), 16u);
  std::vector<int> seen(sites.list.size(), 0);
  for (const auto& g : groups)
    for (std::size_t i : g) ++seen[i];
  for (std::size_t i = 0; i < seen.size(); ++i) EXPECT_EQ(seen[i], 1) << "site " << i;
  EXPECT_EQ(detail::penalty_groups(sites, 16, o.spacing, 1), groups);
  EXPECT_NE(detail::penalty_groups(sites, 16, o.spacing, 2), groups);
}

}  // namespace
}  // namespace retarget
