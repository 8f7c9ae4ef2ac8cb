// The preview pipe without a window: proxy sizes and strokes, an engine on a proxy whose results
// come at the proxy's scale for the document's key, and the full-resolution export (its size, its
// stop, its progress).
#include <gtest/gtest.h>

#include <cstring>
#include <filesystem>
#include <memory>
#include <stop_token>

#include "document_loader.hpp"
#include "full_export.hpp"
#include "gui/engine_wait.hpp"
#include "proxy.hpp"
#include "retarget/io.hpp"
#include "retarget/multiop.hpp"
#include "retarget/op_plan.hpp"
#include "support/samples.hpp"
#include "support/temp_dir.hpp"

namespace {

using studio::to_proxy;
using studio::test::wait_idle;

retarget::Stroke protect_at(float x, float y, float radius) {
  retarget::Stroke s;
  s.tool = retarget::StrokeTool::protect;
  s.radius = radius;
  s.points = {{x, y}};
  return s;
}

// The dandelions sample at its 500x281, shared as the editor's document shares its photo.
std::shared_ptr<const retarget::Photo> dandelions() {
  return std::make_shared<const retarget::Photo>(
      retarget::load_photo(retarget::test::sample_path("dandelions.jpg")));
}

}  // namespace

TEST(Proxy, ScaleSizesAndStrokes) {
  EXPECT_EQ(studio::proxy_scale(1280, 720), 1.0);
  EXPECT_DOUBLE_EQ(studio::proxy_scale(6000, 4000), 1280.0 / 6000);
  EXPECT_DOUBLE_EQ(studio::proxy_scale(3000, 5120), 0.25);
  EXPECT_EQ(to_proxy(3000, 0.25), 750);
  EXPECT_EQ(to_proxy(1, 0.25), 1);  // never zero
  // A photo's pixel centre maps to the proxy's pixel centre over the same place.
  const auto strokes = to_proxy(std::vector<retarget::Stroke>{protect_at(3.5f, 7.5f, 8)}, 0.25);
  ASSERT_EQ(strokes.size(), 1u);
  EXPECT_FLOAT_EQ(strokes[0].radius, 2.0f);
  EXPECT_FLOAT_EQ(strokes[0].points[0].x, 0.5f);
  EXPECT_FLOAT_EQ(strokes[0].points[0].y, 1.5f);
  const auto same = to_proxy(std::vector<retarget::Stroke>{protect_at(3.5f, 7.5f, 8)}, 1.0);
  EXPECT_EQ(same[0], protect_at(3.5f, 7.5f, 8));
}

TEST(Proxy, SketchesGrowWhereTheyAreQuickAndComeBackWhereTheyAreNot) {
  EXPECT_EQ(studio::next_sketch_side(480, 20.0), 720);
  EXPECT_EQ(studio::next_sketch_side(960, 10.0), 1280);  // never above the proxy
  EXPECT_EQ(studio::next_sketch_side(1280, 10.0), 1280);
  EXPECT_EQ(studio::next_sketch_side(720, 40.0), 720);
  EXPECT_EQ(studio::next_sketch_side(720, 90.0), 480);
  EXPECT_EQ(studio::next_sketch_side(480, 90.0), 480);  // never below the start
}

TEST(Proxy, MakeProxyKeepsTheMetadata) {
  const retarget::Photo photo = retarget::load_photo(retarget::test::sample_path("chelsea_cat.png"));
  const retarget::Photo proxy = studio::make_proxy(photo, 0.5);
  EXPECT_EQ(proxy.pixels.width(), 250);
  EXPECT_EQ(proxy.pixels.height(), 167);
  EXPECT_EQ(proxy.icc, photo.icc);
  EXPECT_EQ(studio::make_proxy(photo, 1.0).pixels.width(), 500);
}

// A document loaded with a 250-px proxy limit: the engine works on the proxy, the keys and
// strokes stay in the photo's pixels, and the result comes at the proxy's scale.
TEST(Proxy, TheEngineOfALargePhotoWorksOnItsProxy) {
  studio::LoadRequest req{retarget::test::sample_path("dandelions.jpg"), std::nullopt, std::nullopt, 250};
  studio::LoadedDocument d = studio::load_document(std::move(req), {}, retarget::cpu_only_backends());
  ASSERT_DOUBLE_EQ(d.engine->scale(), 0.5);
  EXPECT_EQ(d.doc.photo_width(), 500);  // the document keeps the photo
  d.doc.target.set_width_px(300);
  studio::JobKey key = d.doc.job_key();
  EXPECT_EQ(key.target_width, 300);
  d.engine->submit(key, {protect_at(250, 140, 20)});
  wait_idle(*d.engine);
  ASSERT_EQ(d.engine->state().status, studio::EngineStatus::finished) << d.engine->state().error;
  const auto& r = d.engine->state().results;
  ASSERT_TRUE(r.result);
  EXPECT_EQ(r.result->width(), 150);
  EXPECT_EQ(r.result->height(), 141);
  // The protect stroke landed where it was painted, at the proxy's scale.
  ASSERT_TRUE(r.significance);
  EXPECT_EQ(r.significance->row<float>(70)[125], 1.0f);
  ASSERT_TRUE(d.engine->result_key());
  EXPECT_EQ(*d.engine->result_key(), key);  // what the views compare with the document
}

TEST(Proxy, TheFullResolutionExportWritesThePhotosSize) {
  retarget::test::TempDir dir{"retarget-proxy"};
  const auto photo = dandelions();
  studio::JobKey key;
  key.target_width = 300;
  key.target_height = 281;
  key.method = retarget::ResizeMethod::multiop;
  studio::FullExport job{
      photo, key,  {protect_at(250, 140, 20)}, nullptr, retarget::cpu_only_backends(), dir.path() / "out.png",
      95,    false};
  studio::ExportProgress progress;
  ASSERT_EQ(studio::export_full_resolution(job, {}, progress), "");
  const retarget::Photo out = retarget::load_photo(job.path);
  EXPECT_EQ(out.pixels.width(), 300);
  EXPECT_EQ(out.pixels.height(), 281);
  EXPECT_NE(progress.text(), "");
  // An existing file is refused unless overwriting; the file stays as it was.
  EXPECT_NE(studio::export_full_resolution(job, {}, progress), "");
  job.overwrite = true;
  EXPECT_EQ(studio::export_full_resolution(job, {}, progress), "");
}

// The export of a proxy's result takes the proxy's plan: the same operators, scaled (the crop
// window and the seam count), so that it shows what the preview showed.
TEST(Proxy, TheExportFollowsTheProxysPlan) {
  studio::LoadRequest req{retarget::test::sample_path("dandelions.jpg"), std::nullopt, std::nullopt, 250};
  studio::LoadedDocument d = studio::load_document(std::move(req), {}, retarget::cpu_only_backends());
  d.doc.target.set_width_px(300);
  d.doc.method = retarget::ResizeMethod::multiop;
  d.engine->submit(d.doc.job_key(), {});
  wait_idle(*d.engine);
  const auto proxy_plan = d.engine->state().results.plan;
  ASSERT_TRUE(proxy_plan);
  retarget::test::TempDir dir{"retarget-proxy"};
  studio::FullExport job{
      d.doc.photo, d.doc.job_key(), {}, proxy_plan, retarget::cpu_only_backends(), dir.path() / "out.png", 95,
      false};
  studio::ExportProgress progress;
  ASSERT_EQ(studio::export_full_resolution(job, {}, progress), "");
  EXPECT_EQ(retarget::load_photo(job.path).pixels.width(), 300);
  // The same plan at full size: the guided plan's operators are the proxy's, doubled.
  retarget::MultiOpOptions guided;
  guided.guide = proxy_plan;
  const retarget::Image px = retarget::convert(d.doc.photo->pixels, retarget::SampleType::f32);
  const retarget::Image flat(px.width(), px.height(), 1, retarget::SampleType::f32);
  const retarget::OpPlan full =
      retarget::plan_retarget(px, flat, 300, 281, retarget::Method::multiop, guided);
  int proxy_crop = 0, full_crop = 0, proxy_seams = 0, full_seams = 0;
  for (const auto& op : proxy_plan->ops) {
    if (const auto* c = std::get_if<retarget::CropOp>(&op)) proxy_crop = 250 - c->width;
    if (const auto* s = std::get_if<retarget::SeamOp>(&op)) proxy_seams += static_cast<int>(s->seams.size());
  }
  for (const auto& op : full.ops) {
    if (const auto* c = std::get_if<retarget::CropOp>(&op)) full_crop = 500 - c->width;
    if (const auto* s = std::get_if<retarget::SeamOp>(&op)) full_seams += static_cast<int>(s->seams.size());
  }
  EXPECT_EQ(full_crop, 2 * proxy_crop);
  EXPECT_EQ(full_seams, 2 * proxy_seams);
  EXPECT_GT(proxy_crop + proxy_seams, 0) << "the sample's plan should crop or carve";
  // A guide for another target is refused.
  EXPECT_THROW(retarget::plan_retarget(px, flat, 400, 281, retarget::Method::multiop, guided),
               retarget::Error);
}

// Asked for before the preview of the key came, the export makes the proxy's plan itself: the
// file is the one the preview's plan gives.
TEST(Proxy, AnExportWithoutTheProxysPlanMakesItFirst) {
  studio::LoadRequest req{retarget::test::sample_path("dandelions.jpg"), std::nullopt, std::nullopt, 250};
  studio::LoadedDocument d = studio::load_document(std::move(req), {}, retarget::cpu_only_backends());
  d.doc.target.set_width_px(300);
  d.doc.method = retarget::ResizeMethod::multiop;
  const std::vector<retarget::Stroke> strokes = {protect_at(120, 140, 30)};
  d.engine->submit(d.doc.job_key(), strokes);
  wait_idle(*d.engine);
  ASSERT_TRUE(d.engine->state().results.plan);
  retarget::test::TempDir dir{"retarget-proxy"};
  studio::FullExport with_plan{d.doc.photo,
                               d.doc.job_key(),
                               strokes,
                               d.engine->state().results.plan,
                               retarget::cpu_only_backends(),
                               dir.path() / "with_plan.png",
                               95,
                               false,
                               d.engine->scale()};
  studio::FullExport without = with_plan;
  without.plan = nullptr;
  without.path = dir.path() / "without.png";
  studio::FullExport replanned = without;  // the full resolution's own plan, as before
  replanned.proxy_scale = 1.0;
  replanned.path = dir.path() / "replanned.png";
  studio::ExportProgress progress;
  for (const studio::FullExport* job : {&with_plan, &without, &replanned})
    ASSERT_EQ(studio::export_full_resolution(*job, {}, progress), "") << job->path;
  const retarget::Image a = retarget::load_photo(with_plan.path).pixels;
  const retarget::Image b = retarget::load_photo(without.path).pixels;
  const retarget::Image c = retarget::load_photo(replanned.path).pixels;
  ASSERT_EQ(a.size_bytes(), b.size_bytes());
  EXPECT_EQ(std::memcmp(a.data(), b.data(), a.size_bytes()), 0);
  // Which the full-resolution plan alone need not give (else this test would show nothing).
  EXPECT_TRUE(c.size_bytes() != a.size_bytes() || std::memcmp(a.data(), c.data(), a.size_bytes()) != 0);
}

TEST(Proxy, AStoppedExportLeavesNoFile) {
  retarget::test::TempDir dir{"retarget-proxy"};
  const auto photo = dandelions();
  studio::JobKey key;
  key.target_width = 250;
  key.target_height = 281;
  studio::FullExport job{photo, key,  {}, nullptr, retarget::cpu_only_backends(), dir.path() / "out.png",
                         95,    false};
  std::stop_source stop;
  stop.request_stop();
  studio::ExportProgress progress;
  EXPECT_EQ(studio::export_full_resolution(job, stop.get_token(), progress), "cancelled");
  EXPECT_FALSE(std::filesystem::exists(job.path));
  EXPECT_TRUE(dir.listing().empty());
}
