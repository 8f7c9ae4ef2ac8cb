// App, canvas side: which textures hold what, streaming them in within a per-frame budget, the
// geometry of each view, the GL draw, and the command-line automation (--screenshot, --export).
#include <epoxy/gl.h>
#include <imgui.h>

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "app.hpp"
#include "render/gl_resources.hpp"
#include "render/screenshot.hpp"
#include "stroke_overlay.hpp"

namespace studio {
namespace {

// Bytes uploaded per frame. llvmpipe (CI) converts about 1 GB/s on one core; 12 MB keeps an
// upload frame near 10 ms there and far below on a GPU, while a 12 MP photo still arrives in a few
// frames.
constexpr std::size_t kUploadBudget = 12u << 20;

}  // namespace

Rect App::photo_rect() const {
  if (!doc_) return {};
  return {0, 0, static_cast<float>(doc_->photo_width()), static_cast<float>(doc_->photo_height())};
}

Rect App::target_rect(int w, int h) const {
  // Target-sized images are centred on the photo's frame, pixel for pixel, so a zoomed-in detail
  // stays in place when switching between the photo and the result.
  const Rect p = photo_rect();
  return {std::round((p.w - w) / 2), std::round((p.h - h) / 2), static_cast<float>(w), static_cast<float>(h)};
}

Rect App::result_rect() const {
  if (engine_) {
    const auto& r = engine_->state().results;
    if (r.result) return shown_rect(r.result->width(), r.result->height());
    if (r.initial) return shown_rect(r.initial->width(), r.initial->height());
  }
  if (doc_) return target_rect(doc_->target.width_px(), doc_->target.height_px());
  return {};
}

Rect App::shown_rect(int w, int h) const {
  // A proxy's result is shown at the size the export will have, so that zoom and pixel positions
  // mean the same in every view.
  const double s = engine_ ? engine_->scale() : 1.0;
  if (s >= 1.0) return target_rect(w, h);
  return target_rect(static_cast<int>(std::lround(w / s)), static_cast<int>(std::lround(h / s)));
}

Rect App::fit_rect() const {
  switch (editor_.view) {
    case View::original:
    case View::tmask:
    case View::saliency: return photo_rect();
    case View::split: return united(photo_rect(), result_rect());
    default: return result_rect();
  }
}

void App::rebuild_overlay_if_needed() {
  if (!doc_ || overlay_task_ || overlay_.state_id == doc_->history.state_id()) return;
  if (overlay_.image && overlay_.state_id == doc_->history.state_id()) return;
  // A copy of the strokes goes to the task; the history may change while it runs (it then
  // simply runs again for the newer state).
  overlay_task_.emplace([strokes = doc_->history.applied_copy(), id = doc_->history.state_id(),
                         w = doc_->photo_width(), h = doc_->photo_height()]() {
    Overlay o;
    o.image = std::make_shared<const retarget::Image>(stroke_overlay(strokes, w, h));
    o.state_id = id;
    o.count = strokes.size();
    return o;
  });
}

void App::update_textures() {
  GlResources& g = *gl_;
  if (doc_) g.photo.set(std::shared_ptr<const retarget::Image>(doc_->photo, &doc_->photo->pixels), true);
  if (engine_) {
    const EngineState& s = engine_->state();
    g.tmask.set(s.results.tmask);
    g.heat.set(s.results.significance);
    g.initial.set(s.results.initial);
    g.result.set(s.results.result);
    g.sketch.set(engine_->sketch().image);
    // The last preview, or after a run the finest level's final estimate.
    g.preview.set(s.preview.image            ? s.preview.image
                  : s.results.levels.empty() ? nullptr
                                             : s.results.levels.back());
  }
  g.strokes.set(overlay_.image);
  // What the current view shows goes first; the streamed preview always, as it is small.
  std::vector<GlTexture*> order = {&g.sketch, &g.preview, &g.strokes, &g.photo};
  switch (editor_.view) {
    case View::tmask: order.push_back(&g.tmask); break;
    case View::saliency: order.push_back(&g.heat); break;
    case View::initial: order.push_back(&g.initial); break;
    default: order.push_back(&g.result); break;
  }
  for (GlTexture* t : {&g.tmask, &g.heat, &g.result, &g.initial}) order.push_back(t);
  std::size_t budget = kUploadBudget;
  for (GlTexture* t : order)
    while (budget > 0 && t->pending()) budget -= std::min(budget, t->upload_step(budget));
}

void App::draw_canvas(int fb_w, int fb_h) {
  if (!doc_ || fb_w <= 0 || fb_h <= 0) return;
  GlResources& g = *gl_;
  const ImVec2 scale = ImGui::GetIO().DisplayFramebufferScale;
  CanvasFrame f;
  f.framebuffer_width = fb_w;
  f.framebuffer_height = fb_h;
  f.canvas = {canvas_area_.x * scale.x, canvas_area_.y * scale.y, canvas_area_.w * scale.x,
              canvas_area_.h * scale.y};
  f.transform = editor_.transform.scaled(scale.x);
  f.opacity = editor_.overlay_opacity;
  const Rect photo = photo_rect();
  const auto rect_of = [&](const GlTexture& t) { return shown_rect(t.width(), t.height()); };
  f.tmask = {&g.tmask, photo};
  f.heat = {&g.heat, photo};
  if (editor_.show_strokes && is_photo_view(editor_.view)) f.strokes = {&g.strokes, photo};
  f.strokes.world = photo;
  switch (editor_.view) {
    case View::original: f.image = {&g.photo, photo}; break;
    case View::tmask:
      f.mode = CanvasFrame::Mode::tmask;
      f.image = {&g.photo, photo};
      break;
    case View::saliency:
      f.mode = CanvasFrame::Mode::heat;
      f.image = {&g.photo, photo};
      break;
    case View::initial: f.image = {&g.initial, rect_of(g.initial)}; break;
    case View::live:
      // The preview is a pyramid level, smaller than the target: stretch it over the result's place.
      if (g.preview.ready())
        f.image = {&g.preview, result_rect()};
      else
        f.image = {&g.initial, rect_of(g.initial)};
      break;
    case View::result: f.image = {&g.result, rect_of(g.result)}; break;
    case View::split: {
      f.mode = CanvasFrame::Mode::split;
      f.image = {&g.photo, photo};
      f.after = {&g.result, rect_of(g.result)};
      const Rect compare = united(photo, result_rect());
      f.split_x = compare.x + editor_.split * compare.w;
      break;
    }
  }
  // While a size slider moves (and until the result of the new size comes) its sketch stands in
  // for every target-sized image, stretched to the size it sketches.
  if (sketch_shown() && g.sketch.ready() && !is_photo_view(editor_.view)) {
    const JobKey& k = *engine_->sketch().key;
    const CanvasLayer sketch{&g.sketch, target_rect(k.target_width, k.target_height)};
    if (editor_.view == View::split)
      f.after = sketch;
    else
      f.image = sketch;
  }
  if (!f.strokes.texture) f.strokes.world = photo;
  if (canvas_info_.show_brush) {
    f.brush = true;
    f.brush_center = canvas_info_.cursor_world;
    f.brush_radius = editor_.brush.radius;
    f.brush_hardness = editor_.brush.hardness;
  }
  g.canvas.draw(f);
}

bool App::view_ready() const {
  if (!doc_ || !engine_ || loading_ || overlay_task_ || engine_->busy()) return false;
  const GlResources& g = *gl_;
  for (const GlTexture* t : {&g.photo, &g.tmask, &g.heat, &g.initial, &g.preview, &g.result, &g.strokes})
    if (t->pending()) return false;
  if (!g.photo.ready()) return false;
  switch (editor_.view) {
    case View::original: return analysis_current() || doc_->method == retarget::ResizeMethod::scale;
    case View::tmask: return analysis_current() && g.tmask.ready();
    case View::saliency: return analysis_current() && g.heat.ready();
    case View::initial: return result_current() && g.initial.ready();
    case View::live: return result_current() && (g.preview.ready() || g.initial.ready());
    case View::result:
    case View::split: return result_current() && g.result.ready();
  }
  return false;
}

void App::take_screenshot(int fb_w, int fb_h) {
  // A few ready frames in a row: ImGui lays out new windows over two frames.
  ready_frames_ = view_ready() ? ready_frames_ + 1 : 0;
  if (ready_frames_ < 3) return;
  try {
    retarget::save_png(*args_.screenshot, read_framebuffer(fb_w, fb_h));
    std::printf("retarget-studio: screenshot %s (%s view, %dx%d)\n", args_.screenshot->string().c_str(),
                view_name(editor_.view), fb_w, fb_h);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "retarget-studio: screenshot failed: %s\n", e.what());
    exit_code_ = 1;
  }
  args_.screenshot.reset();
  quit_ = true;
}

void App::automate() {
  // A run that failed can never become ready: report it instead of waiting forever.
  if ((args_.screenshot || (args_.export_path && !auto_export_done_)) && engine_ &&
      engine_->state().status == EngineStatus::failed) {
    std::fprintf(stderr, "retarget-studio: the engine failed: %s\n", engine_->state().error.c_str());
    exit_code_ = 1;
    if (args_.screenshot || args_.quit_after_export) quit_ = true;
    args_.screenshot.reset();
    auto_export_done_ = true;
  }
  if (args_.export_path && !auto_export_started_ && result_current() && engine_->state().results.result &&
      !engine_->busy()) {
    auto_export_started_ = true;
    std::error_code ec;
    if (!args_.overwrite && std::filesystem::exists(*args_.export_path, ec)) {
      std::fprintf(stderr, "retarget-studio: %s exists (pass --overwrite to replace it)\n",
                   args_.export_path->string().c_str());
      messages_.error("Export refused",
                      args_.export_path->string() + " exists (pass --overwrite to replace it)");
      exit_code_ = 1;
      auto_export_done_ = true;
      if (args_.quit_after_export) quit_ = true;
      return;
    }
    start_export(*args_.export_path, args_.jpeg_quality, args_.overwrite);
  }
}

}  // namespace studio
