// App: window, main loop, UI pass, commands and files (see app.hpp). Canvas and textures are in
// app_canvas.cpp.
#include "app.hpp"

#include <epoxy/gl.h>
// GLFW after epoxy: epoxy provides the GL declarations.
#include <GLFW/glfw3.h>
#include <imgui.h>
#include <imgui_impl_glfw.h>
#include <imgui_impl_opengl3.h>
#include <sys/resource.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <type_traits>
#include <utility>

#include "render/gl_resources.hpp"
#include "resources.hpp"
#include "retarget/error.hpp"
#include "retarget/stop_signals.hpp"
#include "shortcuts.hpp"
#include "stroke_overlay.hpp"

// Sanitizer builds (RETARGET_SANITIZE): LeakSanitizer's interface, for ForeignLeaksIgnored.
#if defined(__SANITIZE_ADDRESS__)
#include <sanitizer/lsan_interface.h>
#define RETARGET_LSAN 1
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
#include <sanitizer/lsan_interface.h>
#define RETARGET_LSAN 1
#endif
#endif

namespace studio {
namespace {

// Mesa 22.3's GL front end (llvmpipe and softpipe alike) leaks two 56-byte blocks on the first
// draw of Dear ImGui's OpenGL3 backend: the stock ImGui GLFW/OpenGL3 example leaks the same.
// Mesa has no frame pointers, so LeakSanitizer keeps no stack that a suppression could match;
// in sanitizer builds the ImGui draw is exempted instead (none of our allocations happen in it).
struct ForeignLeaksIgnored {
#ifdef RETARGET_LSAN
  ForeignLeaksIgnored() {
    __lsan_disable();
  }
  ~ForeignLeaksIgnored() {
    __lsan_enable();
  }
#else
  ForeignLeaksIgnored() = default;
#endif
  ForeignLeaksIgnored(const ForeignLeaksIgnored&) = delete;
  ForeignLeaksIgnored& operator=(const ForeignLeaksIgnored&) = delete;
};

void glfw_error(int code, const char* text) {
  std::fprintf(stderr, "retarget-studio: GLFW error %d: %s\n", code, text);
}

void drop_callback(GLFWwindow* window, int count, const char** paths) {
  if (auto* app = static_cast<App*>(glfwGetWindowUserPointer(window))) app->on_drop(count, paths);
}

void key_callback(GLFWwindow* window, int key, int scancode, int action, int mods) {
  if (auto* app = static_cast<App*>(glfwGetWindowUserPointer(window)))
    app->on_key(key, scancode, action, mods);
}

void cursor_callback(GLFWwindow* window, double x, double y) {
  if (auto* app = static_cast<App*>(glfwGetWindowUserPointer(window))) app->on_cursor(x, y);
}

// Buttons, wheel and text go to ImGui's handlers as before; the App only notes that input came.
void mouse_button_callback(GLFWwindow* window, int button, int action, int mods) {
  if (auto* app = static_cast<App*>(glfwGetWindowUserPointer(window))) app->on_input();
  ImGui_ImplGlfw_MouseButtonCallback(window, button, action, mods);
}

void scroll_callback(GLFWwindow* window, double dx, double dy) {
  if (auto* app = static_cast<App*>(glfwGetWindowUserPointer(window))) app->on_input();
  ImGui_ImplGlfw_ScrollCallback(window, dx, dy);
}

void char_callback(GLFWwindow* window, unsigned int c) {
  if (auto* app = static_cast<App*>(glfwGetWindowUserPointer(window))) app->on_input();
  ImGui_ImplGlfw_CharCallback(window, c);
}

void resize_callback(GLFWwindow* window, int, int) {
  if (auto* app = static_cast<App*>(glfwGetWindowUserPointer(window))) app->on_input();
}

// SIGINT or SIGTERM, set by a process-wide handler (so whichever thread the kernel picks, those
// of libraries included, only sets it); the main loop, which wakes at least every 0.5 s, quits.
volatile std::sig_atomic_t stop_signal = 0;

void on_stop_signal(int sig) {
  stop_signal = sig;
}

// Called on worker and task threads: glfwPostEmptyEvent is one of GLFW's thread-safe functions.
void wake_ui() {
  glfwPostEmptyEvent();
}

// CPU time of this thread: with the machine shared, wall time alone cannot tell our own cost from
// waiting for a core.
double thread_cpu_ms() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return ts.tv_sec * 1e3 + ts.tv_nsec / 1e6;
}

bool is_session_file(const std::filesystem::path& p) {
  return p.extension() == ".json";
}

template <class... F>
struct Overloaded : F... {
  using F::operator()...;
};
template <class... F>
Overloaded(F...) -> Overloaded<F...>;

}  // namespace

App::App(CliArgs args, std::filesystem::path executable, BackendOffer backends)
    : args_(std::move(args)), backends_(std::move(backends)), executable_(std::move(executable)) {
#ifdef RETARGET_SOURCE_DIR
  resource_dirs_ = resource_dirs(executable_, std::filesystem::path(RETARGET_SOURCE_DIR) / "resources");
#else
  resource_dirs_ = resource_dirs(executable_, {});
#endif
  if (args_.view) editor_.view = *args_.view;
  export_quality_ = args_.jpeg_quality;
}

App::~App() {
  shutdown();
}

bool App::init(std::string& error) {
  glfwSetErrorCallback(glfw_error);
  if (!glfwInit()) {
    error = "cannot initialize GLFW (no display? set DISPLAY or run under xvfb-run)";
    return false;
  }
  glfwWindowHint(GLFW_CONTEXT_VERSION_MAJOR, 3);
  glfwWindowHint(GLFW_CONTEXT_VERSION_MINOR, 3);
  glfwWindowHint(GLFW_OPENGL_PROFILE, GLFW_OPENGL_CORE_PROFILE);
  glfwWindowHint(GLFW_OPENGL_FORWARD_COMPAT, GLFW_TRUE);
  window_ = glfwCreateWindow(args_.window_width, args_.window_height, "Retarget Studio", nullptr, nullptr);
  if (!window_) {
    error = "cannot create an OpenGL 3.3 core window";
    return false;
  }
  glfwMakeContextCurrent(window_);
  // --stats measures what a frame costs, so it must not include waiting for the display's refresh.
  glfwSwapInterval(args_.stats ? 0 : 1);
  glfwSetWindowUserPointer(window_, this);
  glfwSetDropCallback(window_, drop_callback);

  IMGUI_CHECKVERSION();
  ImGui::CreateContext();
  ImGuiIO& io = ImGui::GetIO();
  io.IniFilename = nullptr;  // the layout is fixed; nothing to remember between runs
  ImGui::StyleColorsDark();
  ImGuiStyle& style = ImGui::GetStyle();
  style.WindowRounding = 0;
  style.FrameRounding = 3;
  style.GrabRounding = 3;
  for (const char* font :
       {"/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf", "/usr/share/fonts/TTF/DejaVuSans.ttf"}) {
    std::error_code ec;
    if (std::filesystem::exists(font, ec) && io.Fonts->AddFontFromFileTTF(font, 15.0f)) break;
  }
  ImGui_ImplGlfw_InitForOpenGL(window_, true);
  // Input callbacks go through the App (which forwards to ImGui's handlers): keys need the
  // release deferral of on_key, and any input lifts the frame pacing of pace_frames().
  glfwSetKeyCallback(window_, key_callback);
  glfwSetCursorPosCallback(window_, cursor_callback);
  glfwSetMouseButtonCallback(window_, mouse_button_callback);
  glfwSetScrollCallback(window_, scroll_callback);
  glfwSetCharCallback(window_, char_callback);
  glfwSetFramebufferSizeCallback(window_, resize_callback);
  ImGui_ImplOpenGL3_Init("#version 330 core");
  imgui_ready_ = true;

  gl_ = std::make_unique<GlResources>();
  if (std::string err = gl_->canvas.init(); !err.empty()) {
    error = "canvas shaders: " + err;
    return false;
  }

  if (auto dir = config_dir(std::getenv("XDG_CONFIG_HOME"), std::getenv("HOME"))) {
    recent_file_ = *dir / "recent.json";
    recent_.load(*recent_file_);
  }
  if (auto dir = recovery_dir(std::getenv("XDG_STATE_HOME"), std::getenv("HOME"))) recovery_.emplace(*dir);

  if (args_.session) {
    open_path(*args_.session);
  } else if (args_.photo) {
    open_path(*args_.photo);
  } else if (auto sample = find_resource(resource_dirs_, "samples/dandelions.jpg")) {
    open_path(*sample);
  } else {
    messages_.error("No photo", "The bundled sample photo was not found; open a photo with Ctrl+O.");
  }
  return true;
}

void App::shutdown() {
  // Order matters: engines (their workers call wake_ui) and tasks finish before GLFW goes; GL
  // objects go before the context.
  if (engine_) engine_->cancel();
  engine_.reset();
  loading_.reset();
  overlay_task_.reset();
  export_stop_.request_stop();  // a full-resolution export stops within ~100 ms
  exporting_.reset();
  retiring_.clear();
  gl_.reset();
  if (imgui_ready_) {
    ImGui_ImplOpenGL3_Shutdown();
    ImGui_ImplGlfw_Shutdown();
    ImGui::DestroyContext();
    imgui_ready_ = false;
  }
  if (window_) {
    glfwDestroyWindow(window_);
    window_ = nullptr;
    glfwTerminate();
  }
}

int App::run() {
  std::string error;
  retarget::install_stop_signals(on_stop_signal);
  if (!init(error)) {
    std::fprintf(stderr, "retarget-studio: %s\n", error.c_str());
    shutdown();
    return 1;
  }
  last_stats_print_ = opened_at_ = std::chrono::steady_clock::now();
  while (!quit_) {
    if (stop_signal != 0) {
      // Nobody to ask: the unsaved changes are in the recovery copy already (autosave).
      std::fprintf(stderr, "retarget-studio: stopped by signal %d%s\n", static_cast<int>(stop_signal),
                   doc_ && doc_->modified() ? "; the unsaved changes are kept for recovery" : "");
      exit_code_ = 128 + stop_signal;
      break;
    }
    // The window's close button asks like Ctrl+Q does.
    if (glfwWindowShouldClose(window_)) {
      glfwSetWindowShouldClose(window_, GLFW_FALSE);
      request_quit();
      if (quit_) break;
    }
    // Sleep when nothing moves: the engine, the tasks and input all wake us up.
    if (wants_continuous_frames())
      glfwPollEvents();
    else
      glfwWaitEventsTimeout(0.5);
    pace_frames();
    frame();
  }
  if (args_.stats) {
    std::printf("stats: wall: %s\n", frames_.report().c_str());
    std::printf("stats: UI thread CPU: %s\n", cpu_frames_.report().c_str());
    const FrameSummary sk = sketch_times_.all();
    if (sk.frames > 0)
      std::printf(
          "stats: sketches while dragging: %zu, submission to arrival mean %.1f ms, p95 %.1f ms, max %.1f "
          "ms\n",
          sk.frames, sk.mean_ms, sk.p95_ms, sk.max_ms);
  }
  shutdown();
  return exit_code_;
}

void App::pace_frames() {
  // Engine progress and previews arrive many times a second. 30 redraws a second show them as
  // smooth motion, and on a 2-core machine every frame not drawn is CPU the engine gets. Input
  // always draws at once.
  constexpr auto kMinInterval = std::chrono::milliseconds(33);
  while (!input_seen_ && !quit_ && !glfwWindowShouldClose(window_)) {
    const auto since = std::chrono::steady_clock::now() - last_frame_start_;
    if (since >= kMinInterval) break;
    // A size slider's sketch shows the moment it arrives: the drag waits for it.
    if (engine_ && engine_->sketch().running && engine_->poll() && !engine_->sketch().running) break;
    glfwWaitEventsTimeout(std::chrono::duration<double>(kMinInterval - since).count());
  }
  input_seen_ = false;
}

bool App::scripted() const {
  return args_.screenshot || args_.quit_after_export;
}

void App::request_quit() {
  if (doc_ && doc_->modified() && !scripted())
    messages_.ask("Quit and lose the strokes and settings since the last save? (Ctrl+S saves the session.)",
                  Action::quit_discarding_changes, "Quit");
  else
    quit_ = true;
}

bool App::wants_continuous_frames() const {
  if (extra_frames_ > 0 || loading_ || exporting_ || overlay_task_ || !retiring_.empty()) return true;
  if (canvas_.dragging() || ImGui::IsAnyMouseDown()) return true;
  if (args_.screenshot || args_.export_path) return true;
  const GlResources& g = *gl_;
  for (const GlTexture* t :
       {&g.photo, &g.tmask, &g.heat, &g.initial, &g.preview, &g.result, &g.sketch, &g.strokes})
    if (t->pending()) return true;
  return false;
}

void App::frame() {
  const auto start = last_frame_start_ = std::chrono::steady_clock::now();
  const double cpu_start = thread_cpu_ms();
  poll_tasks();
  if (engine_) {
    engine_->poll();
    report_result();  // both print once per new result or sketch
    note_sketch();
  }
  rebuild_overlay_if_needed();

  ImGui_ImplOpenGL3_NewFrame();
  ImGui_ImplGlfw_NewFrame();
  ImGui::NewFrame();
  const ImGuiIO& io = ImGui::GetIO();
  // After input ImGui settles hover and active states over a couple of frames. Engine news needs
  // only the frame that shows it (the worker's wake brings the next one).
  if (io.MouseDelta.x != 0 || io.MouseDelta.y != 0 || io.MouseWheel != 0 || ImGui::IsAnyMouseDown() ||
      io.InputQueueCharacters.Size > 0)
    extra_frames_ = 3;
  else if (extra_frames_ > 0)
    --extra_frames_;

  const PanelContext ctx = make_context();
  draw_ui(ctx);
  handle_shortcuts();
  CommandQueue queue;
  queue.swap(commands_);
  for (Command& c : queue) execute(c);
  autosave();
  // A size drag is about the result: from a photo view it shows the result view.
  if (editor_.size_dragging && !was_dragging_ && is_photo_view(editor_.view)) editor_.view = View::result;
  if (!editor_.size_dragging && was_dragging_ && drag_sketches_ >= 3) {
    // The next drag's sketches at the size this machine can draw in time.
    sketch_side_ = next_sketch_side(sketch_side_, drag_sketch_ms_ / drag_sketches_);
    drag_sketch_ms_ = 0;
    drag_sketches_ = 0;
  }
  was_dragging_ = editor_.size_dragging;
  if (args_.stats && doc_ && !layout_printed_ && target_panel_.width_slider.w > 0) {
    const Rect& r = target_panel_.width_slider;
    std::printf("layout: width slider at %.0f %.0f, %.0f x %.0f\n", r.x, r.y, r.w, r.h);
    std::fflush(stdout);
    layout_printed_ = true;
  }
  submit_if_needed();
  update_textures();

  ImGui::Render();
  int fb_w = 0, fb_h = 0;
  glfwGetFramebufferSize(window_, &fb_w, &fb_h);
  glViewport(0, 0, fb_w, fb_h);
  glClearColor(0.11f, 0.11f, 0.12f, 1.0f);  // = CanvasFrame::background, around the images
  glClear(GL_COLOR_BUFFER_BIT);
  draw_canvas(fb_w, fb_h);
  {
    [[maybe_unused]] ForeignLeaksIgnored mesa_leaks_ignored;
    ImGui_ImplOpenGL3_RenderDrawData(ImGui::GetDrawData());
  }
  if (args_.screenshot) take_screenshot(fb_w, fb_h);
  const auto before_swap = std::chrono::steady_clock::now();
  glfwSwapBuffers(window_);
  swap_ms_ =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - before_swap).count();
  // This frame has seen the keys pressed before it: now ImGui may hear about their release.
  for (const KeyEvent& k : deferred_releases_)
    ImGui_ImplGlfw_KeyCallback(window_, k.key, k.scancode, k.action, k.mods);
  deferred_releases_.clear();
  pressed_this_frame_.clear();

  const double ms =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
  // A full-resolution export counts as engine work: its frames are the ones that must stay smooth.
  const bool busy = (engine_ && engine_->busy()) || (exporting_ && export_progress_);
  // Start-up frames (font atlas, the drivers' first shader compilation, the photo's first upload)
  // are one-offs: reported once, kept out of the steady-state figures.
  if (warmup_frames_ > 0) {
    if (gl_->photo.ready() && --warmup_frames_ == 0 && args_.stats)
      std::printf(
          "startup: photo on screen %.0f ms after the window opened\n",
          std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - opened_at_).count());
  } else {
    frames_.record(ms, busy);
    cpu_frames_.record(thread_cpu_ms() - cpu_start, busy);
  }
  if (args_.stats && start - last_stats_print_ > std::chrono::seconds(1)) {
    const FrameSummary r = frames_.recent(), c = cpu_frames_.recent();
    std::printf(
        "frame: mean %.2f ms, max %.2f ms over %zu frames (UI thread CPU: mean %.2f ms, max %.2f ms; "
        "last swap %.2f ms)%s\n",
        r.mean_ms, r.max_ms, r.frames, c.mean_ms, c.max_ms, swap_ms_, busy ? " (engine running)" : "");
    std::fflush(stdout);
    last_stats_print_ = start;
  }
  const std::string title =
      (doc_ ? doc_->photo_path.filename().string() + (doc_->modified() ? "*" : "") + " - " : "") +
      "Retarget Studio (" + title_state() + ")";
  if (title != title_) {
    glfwSetWindowTitle(window_, title.c_str());
    title_ = title;
  }
  automate();
}

// ---- UI pass ----------------------------------------------------------------------------------

PanelContext App::make_context() const {
  PanelContext c;
  c.doc = doc_ ? &*doc_ : nullptr;
  c.engine = engine_.get();
  c.recent = &recent_;
  c.frames = &frames_;
  c.loading = loading_ ? loading_name_ : std::string();
  c.exporting = exporting_ ? exporting_path_.filename().string() : std::string();
  c.analysis_current = analysis_current();
  c.result_current = result_current();
  if (engine_) {
    const auto& r = engine_->state().results;
    c.has_result = r.result != nullptr;
    c.has_initial = r.initial != nullptr;
    c.has_preview = engine_->state().preview.image != nullptr || !r.levels.empty();
  }
  c.cuda_available = backends_.cuda_available;
  c.cuda_note = backends_.cuda_note;
  c.cursor_world = canvas_info_.cursor_world;
  c.cursor_on_canvas = canvas_info_.hovered;
  c.status = status_text();
  return c;
}

void App::draw_ui(const PanelContext& ctx) {
  const float menu_h = menu_.draw(ctx, editor_, help_.visible, commands_);
  const ImGuiViewport* vp = ImGui::GetMainViewport();
  const float status_h = StatusBar::height();
  const float left_w = 300, right_w = 330;
  const float top = vp->WorkPos.y, height = vp->WorkSize.y - status_h;
  (void)menu_h;  // WorkPos already starts below the main menu bar
  const ImGuiWindowFlags side = ImGuiWindowFlags_NoMove | ImGuiWindowFlags_NoResize |
                                ImGuiWindowFlags_NoCollapse | ImGuiWindowFlags_NoSavedSettings |
                                ImGuiWindowFlags_NoBringToFrontOnFocus;

  ImGui::SetNextWindowPos(ImVec2(vp->WorkPos.x, top));
  ImGui::SetNextWindowSize(ImVec2(left_w, height));
  if (ImGui::Begin("Edit##left", nullptr, side | ImGuiWindowFlags_NoTitleBar)) {
    if (ImGui::CollapsingHeader("Brush", ImGuiTreeNodeFlags_DefaultOpen))
      tools_.draw(ctx, editor_, commands_);
    if (ImGui::CollapsingHeader("View", ImGuiTreeNodeFlags_DefaultOpen)) views_.draw(ctx, editor_, commands_);
  }
  ImGui::End();

  ImGui::SetNextWindowPos(ImVec2(vp->WorkPos.x + vp->WorkSize.x - right_w, top));
  ImGui::SetNextWindowSize(ImVec2(right_w, height));
  // The scrollbar always takes its place: a panel whose widgets change width as the engine panel
  // grows would move a size slider's value under a mouse held still.
  if (ImGui::Begin("Engine##right", nullptr,
                   side | ImGuiWindowFlags_NoTitleBar | ImGuiWindowFlags_AlwaysVerticalScrollbar)) {
    if (ImGui::CollapsingHeader("Target and run", ImGuiTreeNodeFlags_DefaultOpen))
      target_panel_.draw(ctx, doc_ ? &*doc_ : nullptr, editor_, commands_);
    if (ImGui::CollapsingHeader("Engine", ImGuiTreeNodeFlags_DefaultOpen)) engine_panel_.draw(ctx);
  }
  ImGui::End();

  canvas_area_ = {vp->WorkPos.x + left_w, top, std::max(1.0f, vp->WorkSize.x - left_w - right_w),
                  std::max(1.0f, height)};
  if (editor_.fit_pending && doc_) {
    editor_.transform.fit(fit_rect(), {canvas_area_.w, canvas_area_.h});
    if (args_.zoom > 0) editor_.transform.set_zoom_at({canvas_area_.w / 2, canvas_area_.h / 2}, args_.zoom);
    editor_.fit_pending = false;
  }

  CanvasGeometry g;
  g.photo = photo_rect();
  g.compare = united(photo_rect(), result_rect());
  g.can_paint = doc_ && is_photo_view(editor_.view) && !messages_.open();
  g.split = editor_.view == View::split && ctx.has_result;
  const bool busy = engine_ && engine_->busy();
  if (!doc_) {
    g.hint =
        loading_ ? "Opening " + loading_name_ + "..." : "Open a photo (Ctrl+O) or drop one on the window";
  } else if (editor_.view == View::tmask || editor_.view == View::saliency) {
    const bool have = engine_ && (editor_.view == View::tmask ? engine_->state().results.tmask
                                                              : engine_->state().results.significance);
    if (doc_->method == retarget::ResizeMethod::scale && !have)
      g.hint = "The scale method uses no T-mask or significance";
    else if (!have)
      g.hint = busy ? "Analysing the photo..." : "No analysis yet";
    else if (!ctx.analysis_current)
      g.badge = busy ? "Updating..." : "Out of date";
  } else if (!is_photo_view(editor_.view) && sketch_shown()) {
    g.badge = editor_.size_dragging ? "Live sketch"
              : busy                ? "Sketch; synthesizing..."
                                    : "Sketch: press R to synthesize";
  } else if (!is_photo_view(editor_.view)) {
    const bool have = editor_.view == View::initial ? ctx.has_initial
                      : editor_.view == View::live  ? ctx.has_preview || ctx.has_initial
                                                    : ctx.has_result;
    if (!have)
      g.hint = busy ? "Running... (the live view shows the synthesis as it converges)" : "Press R to run";
    else if (editor_.view == View::live && engine_->state().preview.image)
      g.badge = "level " + std::to_string(engine_->state().preview.level + 1) + "/" +
                std::to_string(engine_->state().preview.levels) + ", iteration " +
                std::to_string(engine_->state().preview.iteration + 1) + (busy ? "" : " (finished)");
    else if (!ctx.result_current)
      g.badge = busy ? "Updating..." : "Out of date: press R";
  }
  if (doc_ && engine_) g.resolution = view_resolution();
  if (doc_ && overlay_.state_id != doc_->history.state_id() && overlay_.count <= doc_->history.undo_steps() &&
      doc_->history.state_id_at(overlay_.count) == overlay_.state_id)
    g.pending = doc_->history.applied().subspan(overlay_.count);
  canvas_info_ = canvas_.draw(canvas_area_, g, editor_, commands_, cursor_trail_);
  cursor_trail_.clear();

  status_bar_.draw(ctx, editor_);
  help_.draw();
  if (auto choice = browser_.draw()) {
    switch (choice->purpose) {
      case FileBrowser::Purpose::open_photo:
      case FileBrowser::Purpose::open_session: post(commands_, OpenPath{choice->path}); break;
      case FileBrowser::Purpose::save_session:
        post(commands_, SaveSessionTo{choice->path, choice->overwrite});
        break;
      case FileBrowser::Purpose::export_photo: export_dialog_.open(choice->path, export_quality_); break;
    }
  }
  if (export_dialog_.draw(ctx, commands_)) {
    const std::filesystem::path p = last_export_path_ ? *last_export_path_ : doc_->default_export_path();
    browser_.open(FileBrowser::Purpose::export_photo, p.parent_path(), p.filename().string());
  }
  messages_.draw(commands_);
}

void App::handle_shortcuts() {
  std::vector<KeyChord> chords;
  chords.swap(chords_);
  const ImGuiIO& io = ImGui::GetIO();
  // Typing in a text field must never paint, run or quit; dialogs own the keyboard while open.
  if (io.WantTextInput || messages_.open() || browser_.is_open() || export_dialog_.is_open()) return;
  for (const KeyChord& chord : chords) {
    const bool repeatable = chord.key == GLFW_KEY_LEFT_BRACKET || chord.key == GLFW_KEY_RIGHT_BRACKET;
    if (std::count(pressed_this_frame_.begin(), pressed_this_frame_.end(), chord.key) == 0 && !repeatable)
      continue;
    if (auto c = shortcut_for(chord)) post(commands_, std::move(*c));
  }
}

void App::execute(Command& c) {
  std::visit(Overloaded{
                 [&](Action a) { execute(a); },
                 [&](OpenPath& o) {
                   // Opening another document replaces this one: ask before its edits are lost
                   // (one question at a time: a file dropped while one is open waits for nothing).
                   if (messages_.open() && !o.discard_changes) return;
                   if (doc_ && doc_->modified() && !o.discard_changes && !scripted()) {
                     OpenPath yes = o;
                     yes.discard_changes = true;
                     messages_.ask("Open " + o.path.filename().string() +
                                       " and lose the strokes and settings since the last save? (Ctrl+S "
                                       "saves the session.)",
                                   std::move(yes), "Open");
                   } else {
                     if (o.discard_changes) drop_recovery();
                     open_path(o.path);
                   }
                 },
                 [&](SaveSessionTo& s) { save_session(s.path, s.overwrite); },
                 [&](ExportTo& e) {
                   std::error_code ec;
                   if (!e.overwrite && std::filesystem::exists(e.path, ec)) {
                     ExportTo yes = e;
                     yes.overwrite = true;
                     messages_.ask(e.path.string() + " exists. Replace it?", std::move(yes));
                   } else {
                     start_export(e.path, e.quality, e.overwrite);
                   }
                 },
                 [&](CommitStroke& s) {
                   if (doc_) doc_->history.push(std::move(s.stroke));
                 },
                 [&](ShowView& v) { editor_.view = v.view; },
             },
             c);
}

void App::execute(Action a) {
  using retarget::StrokeTool;
  const std::filesystem::path folder = doc_ ? doc_->photo_path.parent_path() : std::filesystem::path();
  switch (a) {
    case Action::open_photo_dialog:
      if (!loading_) browser_.open(FileBrowser::Purpose::open_photo, folder);
      break;
    case Action::open_session_dialog:
      if (!loading_) browser_.open(FileBrowser::Purpose::open_session, folder);
      break;
    case Action::save_session: {
      if (!doc_) break;
      const std::filesystem::path p = doc_->default_session_path();
      std::error_code ec;
      // The sidecar of a photo opened without its session may be an older session: ask first.
      if (!doc_->session_path && std::filesystem::exists(p, ec))
        messages_.ask(p.string() + " exists (an earlier session of this photo?). Replace it?",
                      SaveSessionTo{p, true});
      else
        save_session(p, true);
      break;
    }
    case Action::save_session_as_dialog:
      if (doc_) {
        const std::filesystem::path p = doc_->default_session_path();
        browser_.open(FileBrowser::Purpose::save_session, p.parent_path(), p.filename().string());
      }
      break;
    case Action::export_dialog:
      if (!doc_) break;
      if (!engine_ || !engine_->state().results.result)
        messages_.error("Nothing to export yet", "Run the retargeting first (R), then export the result.");
      else if (!exporting_)
        export_dialog_.open(last_export_path_ ? *last_export_path_ : doc_->default_export_path(),
                            export_quality_);
      break;
    case Action::undo:
      if (doc_) doc_->history.undo();
      break;
    case Action::redo:
      if (doc_) doc_->history.redo();
      break;
    case Action::run: run_full(); break;
    case Action::cancel:
      if (engine_ && engine_->busy()) engine_->cancel();
      if (exporting_ && export_progress_) export_stop_.request_stop();
      break;
    case Action::fit: editor_.fit_pending = true; break;
    case Action::zoom_actual:
      editor_.transform.set_zoom_at({canvas_area_.w / 2, canvas_area_.h / 2}, 1.0f);
      break;
    case Action::cycle_overlay: editor_.view = next_overlay(editor_.view); break;
    case Action::cycle_overlay_back: editor_.view = next_overlay(editor_.view, true); break;
    case Action::brush_smaller: editor_.brush.smaller(); break;
    case Action::brush_larger: editor_.brush.larger(); break;
    case Action::tool_tmask_add: editor_.brush.tool = StrokeTool::tmask_add; break;
    case Action::tool_tmask_remove: editor_.brush.tool = StrokeTool::tmask_remove; break;
    case Action::tool_protect: editor_.brush.tool = StrokeTool::protect; break;
    case Action::tool_discard: editor_.brush.tool = StrokeTool::discard; break;
    case Action::quit: request_quit(); break;
    case Action::quit_discarding_changes:
      drop_recovery();
      quit_ = true;
      break;
    case Action::restore_recovered:
      if (doc_ && recovered_) {
        restore_session(*doc_, *recovered_);
        std::printf("retarget-studio: restored %zu stroke(s) of unsaved changes\n",
                    doc_->history.undo_steps());
        std::fflush(stdout);
        recovered_.reset();
      }
      break;
  }
}

void App::on_input() {
  input_seen_ = true;
  extra_frames_ = 3;
}

void App::on_key(int key, int scancode, int action, int mods) {
  on_input();
  if (action == GLFW_PRESS || action == GLFW_REPEAT) {
    chords_.push_back(
        {key, (mods & GLFW_MOD_CONTROL) != 0, (mods & GLFW_MOD_SHIFT) != 0, (mods & GLFW_MOD_ALT) != 0});
    if (action == GLFW_PRESS) pressed_this_frame_.push_back(key);
  } else if (action == GLFW_RELEASE && std::find(pressed_this_frame_.begin(), pressed_this_frame_.end(),
                                                 key) != pressed_this_frame_.end()) {
    deferred_releases_.push_back({key, scancode, action, mods});
    return;
  }
  ImGui_ImplGlfw_KeyCallback(window_, key, scancode, action, mods);
}

void App::on_cursor(double x, double y) {
  cursor_trail_.push_back({static_cast<float>(x), static_cast<float>(y)});
  on_input();
}

void App::on_drop(int count, const char** paths) {
  // One document at a time: the first dropped file wins.
  if (count > 0 && paths[0]) post(commands_, OpenPath{paths[0]});
  on_input();
}

// ---- Files ------------------------------------------------------------------------------------

void App::open_path(const std::filesystem::path& path) {
  if (loading_) {
    messages_.error("Busy", "Still opening " + loading_name_ + "; try again in a moment.");
    return;
  }
  if (is_session_file(path)) {
    // A session is small: read it here, so a malformed one is reported before anything changes.
    try {
      retarget::Session s = retarget::load_session(path);
      LoadRequest req{s.photo, std::move(s), path};
      if (args_.photo && args_.session && path == *args_.session) req.photo = *args_.photo;
      start_load(std::move(req));
    } catch (const std::exception& e) {
      messages_.error("Cannot open the session", e.what());
      std::fprintf(stderr, "retarget-studio: %s\n", e.what());
      if (args_.screenshot || args_.quit_after_export) {
        exit_code_ = 1;
        quit_ = true;
      }
    }
    return;
  }
  start_load({path, std::nullopt, std::nullopt});
}

void App::start_load(LoadRequest request) {
  loading_name_ = request.photo.filename().string();
  // The task owns its request and a plain function pointer for waking us: nothing of the UI.
  loading_.emplace([req = std::move(request), backends = backends_.factory]() mutable {
#ifdef __linux__
    // This throwaway thread creates the PipelineWorker, whose thread (and the threads it starts)
    // inherit its priority: a lower one lets the UI thread win a busy machine's cores.
    setpriority(PRIO_PROCESS, static_cast<id_t>(gettid()), 5);
#endif
    LoadedDocument d = load_document(std::move(req), wake_ui, std::move(backends));
    wake_ui();
    return d;
  });
}

void App::poll_tasks() {
  if (loading_ && loading_->ready()) {
    try {
      LoadedDocument d = loading_->take();
      loading_.reset();
      if (engine_) {
        // The old worker joins in its destructor (up to ~100 ms): let a task wait for it.
        retiring_.emplace_back([old = std::move(engine_)]() mutable { old.reset(); });
      }
      doc_ = std::move(d.doc);
      engine_ = std::move(d.engine);
      reported_result_.reset();
      full_requested_ = args_.run || (args_.view && !is_photo_view(*args_.view));
      if (args_.width || args_.height || args_.method || args_.backend) {
        // The command line's parameters apply to the first document only.
        doc_->target.apply(args_.width, args_.height);
        if (args_.method) doc_->method = retarget::parse_resize_method(*args_.method);
        if (args_.backend) doc_->backend = retarget::parse_backend(*args_.backend);
        args_.width.reset();
        args_.height.reset();
        args_.method.reset();
        args_.backend.reset();
      }
      last_params_ = doc_->params();
      autosaved_.reset();
      offer_recovery();
      overlay_ = {};
      editor_.fit_pending = true;
      remember_recent(doc_->session_path ? *doc_->session_path : doc_->photo_path);
      std::printf("retarget-studio: opened %s (%dx%d, %zu stroke(s))\n", doc_->photo_path.string().c_str(),
                  doc_->photo_width(), doc_->photo_height(), doc_->history.undo_steps());
      std::fflush(stdout);
      for (GlTexture* t :
           {&gl_->photo, &gl_->tmask, &gl_->heat, &gl_->initial, &gl_->preview, &gl_->result, &gl_->strokes})
        t->set(nullptr);
    } catch (const std::exception& e) {
      loading_.reset();
      messages_.error("Cannot open " + loading_name_, e.what());
      std::fprintf(stderr, "retarget-studio: %s\n", e.what());
      if (args_.screenshot || args_.quit_after_export) {
        exit_code_ = 1;
        quit_ = true;
      }
    }
  }
  if (exporting_ && exporting_->ready()) {
    std::string err;
    try {
      err = exporting_->take();
    } catch (const std::exception& e) {
      err = e.what();
    }
    exporting_.reset();
    if (export_progress_ && err == "cancelled") {
      notice_ = "Export cancelled";
      std::printf("retarget-studio: export cancelled\n");
      std::fflush(stdout);
    } else if (err.empty()) {
      notice_ = "Exported " + exporting_path_.string();
      std::printf("retarget-studio: exported %s\n", exporting_path_.string().c_str());
      std::fflush(stdout);
    } else {
      messages_.error("Export failed", err);
      std::fprintf(stderr, "retarget-studio: export failed: %s\n", err.c_str());
      exit_code_ = 1;
    }
    notice_at_ = std::chrono::steady_clock::now();
    if (auto_export_started_ && !auto_export_done_) {
      auto_export_done_ = true;
      if (args_.quit_after_export) quit_ = true;
    }
  }
  if (overlay_task_ && overlay_task_->ready()) {
    overlay_ = overlay_task_->take();
    overlay_task_.reset();
  }
  std::erase_if(retiring_, [](BackgroundTask<void>& t) { return t.ready(); });
}

void App::save_session(const std::filesystem::path& path, bool overwrite) {
  if (!doc_) return;
  try {
    retarget::save_session(path, to_session(*doc_), overwrite);
    doc_->session_path = path;
    doc_->mark_saved();
    drop_recovery();
    notice_ = "Saved session " + path.string();
    notice_at_ = std::chrono::steady_clock::now();
    remember_recent(path);
    std::printf("retarget-studio: saved session %s\n", path.string().c_str());
    std::fflush(stdout);
  } catch (const std::exception& e) {
    messages_.error("Cannot save the session", e.what());
    std::fprintf(stderr, "retarget-studio: cannot save the session: %s\n", e.what());
  }
}

void App::autosave() {
  if (!recovery_ || !doc_ || scripted()) return;  // a scripted run edits nothing
  if (recovered_) {
    // On offer: nothing overwrites it. Declined (the question closed without a restore): the
    // file stays until this document has changes of its own.
    if (!messages_.open()) recovered_.reset();
    return;
  }
  if (!doc_->modified()) {
    if (autosaved_) drop_recovery();
    return;
  }
  // The job key names the session's content exactly (strokes, size, method, backend, seed), so a
  // frame without a change costs a comparison, not a serialization.
  const JobKey key = doc_->job_key();
  if (autosaved_ == key) return;
  if (std::string err = recovery_->save(doc_->photo_path, to_session(*doc_)); !err.empty()) {
    if (!autosave_failed_)
      std::fprintf(stderr, "retarget-studio: cannot keep a recovery copy of the unsaved changes: %s\n",
                   err.c_str());
    autosave_failed_ = true;
    return;
  }
  autosave_failed_ = false;
  autosaved_ = key;
}

void App::offer_recovery() {
  recovered_.reset();
  if (!recovery_ || !doc_ || scripted()) return;  // nobody is there to answer
  std::optional<retarget::Session> found = recovery_->load(doc_->photo_path);
  if (!found) return;
  if (retarget::session_to_json(*found) == retarget::session_to_json([&] {
        retarget::Session now = to_session(*doc_);
        now.photo = found->photo;
        return now;
      }())) {
    drop_recovery();  // nothing more than what was opened
    return;
  }
  std::error_code ec;
  const auto when = std::filesystem::last_write_time(recovery_->path_for(doc_->photo_path), ec);
  std::string at;
  if (!ec) {
    const std::time_t t = std::chrono::system_clock::to_time_t(std::chrono::file_clock::to_sys(when));
    char buf[32];
    if (std::strftime(buf, sizeof buf, " from %Y-%m-%d %H:%M", std::localtime(&t))) at = buf;
  }
  messages_.ask("Unsaved changes to " + doc_->photo_path.filename().string() + at + " (" +
                    std::to_string(found->strokes.size()) +
                    " stroke(s)) were kept when the editor last closed without saving them. Restore them? "
                    "(Cancel keeps the recovery copy until you change this photo.)",
                Action::restore_recovered, "Restore", true);
  std::printf("retarget-studio: found unsaved changes (%zu stroke(s)) in %s\n", found->strokes.size(),
              recovery_->path_for(doc_->photo_path).string().c_str());
  std::fflush(stdout);
  recovered_ = std::move(found);
}

void App::drop_recovery() {
  if (recovery_ && doc_) recovery_->remove(doc_->photo_path);
  autosaved_.reset();
  recovered_.reset();
}

void App::start_export(const std::filesystem::path& path, int quality, bool overwrite) {
  if (!doc_ || !engine_ || !engine_->state().results.result || exporting_) return;
  last_export_path_ = path;
  export_quality_ = quality;
  exporting_path_ = path;
  if (engine_->scale() < 1.0) {
    // The views show the proxy's result: the export renders the photo itself, on its own thread.
    export_stop_ = std::stop_source();
    export_progress_ = std::make_shared<ExportProgress>();
    FullExport job{doc_->photo,
                   doc_->job_key(),
                   doc_->history.applied_copy(),
                   result_current() ? engine_->state().results.plan : nullptr,
                   backends_.factory,
                   path,
                   quality,
                   overwrite,
                   engine_->scale()};
    exporting_.emplace([job = std::move(job), stop = export_stop_.get_token(),
                        progress = export_progress_]() -> std::string {
#ifdef __linux__
      setpriority(PRIO_PROCESS, static_cast<id_t>(gettid()), 5);  // the UI thread wins the cores
#endif
      std::string err = export_full_resolution(job, stop, *progress);
      wake_ui();
      return err;
    });
    std::printf("retarget-studio: exporting %s at full resolution (%dx%d)\n", path.string().c_str(),
                doc_->target.width_px(), doc_->target.height_px());
    std::fflush(stdout);
    return;
  }
  export_progress_.reset();
  // The task owns shared, immutable inputs: the loaded photo (ICC, EXIF) and the result image.
  exporting_.emplace([photo = doc_->photo, result = engine_->state().results.result, path, quality,
                      overwrite]() -> std::string {
    std::string err;
    try {
      retarget::SaveOptions opt;
      opt.jpeg_quality = quality;
      opt.overwrite = overwrite;
      retarget::save_photo(path, retarget::result_photo(*photo, *result), opt);
    } catch (const std::exception& e) {
      err = e.what();
    }
    wake_ui();
    return err;
  });
}

std::string App::view_resolution() const {
  // Which pixels the view shows: the photo's, the proxy's masks over it, or a (proxy) result.
  const double s = engine_->scale();
  const auto size = [](int w, int h) { return std::to_string(w) + "x" + std::to_string(h); };
  const std::string photo = "photo " + size(doc_->photo_width(), doc_->photo_height());
  const std::string masks =
      s < 1.0 ? ", masks at " + size(to_proxy(doc_->photo_width(), s), to_proxy(doc_->photo_height(), s))
              : "";
  const auto& r = engine_->state().results;
  const retarget::Image* shown = editor_.view == View::initial ? r.initial.get() : r.result.get();
  const SketchState& sketch = engine_->sketch();
  const std::string result =
      sketch_shown() ? "sketch " + size(sketch.image->width(), sketch.image->height()) + " (the export " +
                           size(sketch.key->target_width, sketch.key->target_height) + ")"
      : !shown  ? ""
      : s < 1.0 ? "preview " + size(shown->width(), shown->height()) + " (the export " +
                      size(doc_->target.width_px(), doc_->target.height_px()) + ")"
                : "result " + size(shown->width(), shown->height());
  switch (editor_.view) {
    case View::original: return photo;
    case View::tmask:
    case View::saliency: return photo + masks;
    case View::split: return result.empty() ? photo : photo + " | " + result;
    default: return result;
  }
}

void App::report_result() {
  const EngineState& s = engine_->state();
  if (s.status != EngineStatus::finished || !s.results.result || !result_current() ||
      reported_result_ == s.results.result)
    return;
  reported_result_ = s.results.result;
  // A line per new result (the end-to-end tests see when the view updated).
  std::printf("retarget-studio: %s %dx%d ready in %.1f s\n", engine_->scale() < 1.0 ? "preview" : "result",
              s.results.result->width(), s.results.result->height(), s.elapsed_ms / 1000.0);
  std::fflush(stdout);
}

void App::remember_recent(const std::filesystem::path& path) {
  recent_.add(path);
  if (recent_file_) recent_.save(*recent_file_);  // best effort: a read-only config is no error
}

// ---- Engine -----------------------------------------------------------------------------------

bool App::analysis_current() const {
  return doc_ && engine_ && engine_->analysis_key() &&
         engine_->analysis_key()->same_analysis(doc_->job_key());
}

bool App::result_current() const {
  return doc_ && engine_ && engine_->result_key() && *engine_->result_key() == doc_->job_key();
}

bool App::sketch_shown() const {
  if (!doc_ || !engine_ || result_current()) return false;
  const SketchState& s = engine_->sketch();
  const JobKey key = doc_->job_key();
  // While the slider moves the latest one, a step behind at most; afterwards only one of this size.
  return s.image && s.key && s.key->strokes_id == key.strokes_id && s.key->method == key.method &&
         (editor_.size_dragging ||
          (s.key->target_width == key.target_width && s.key->target_height == key.target_height));
}

void App::note_sketch() {
  const SketchState& s = engine_->sketch();
  if (!s.image || s.image == seen_sketch_) return;
  seen_sketch_ = s.image;
  if (!editor_.size_dragging) return;  // a warm-up, not a frame of a drag
  sketch_times_.record(s.ms, true);
  drag_sketch_ms_ += s.ms;
  ++drag_sketches_;
  if (args_.stats) {
    std::printf("retarget-studio: sketch %dx%d of %dx%d in %.0f ms\n", s.image->width(), s.image->height(),
                s.key->target_width, s.key->target_height, s.ms);
    std::fflush(stdout);
  }
}

void App::run_full() {
  if (!doc_ || !engine_) return;
  full_requested_ = true;
  engine_->submit(doc_->job_key(), doc_->history.applied_copy(), retarget::Stage::merge);
}

void App::submit_if_needed() {
  if (!doc_ || !engine_) return;
  const auto now = std::chrono::steady_clock::now();
  const DocumentParams p = doc_->params();
  if (!(p == last_params_)) {
    last_params_ = p;
    params_changed_at_ = now;
  }
  const JobKey key = doc_->job_key();
  // A size slider being dragged: a multi-operator sketch follows every change, one in flight at a
  // time, and the run waits until the size has rested for 300 ms (or the slider is let go).
  const bool resting = now - params_changed_at_ >= std::chrono::milliseconds(300);
  const auto sketched = [&] { return engine_->sketch().running || engine_->sketch_submitted() == key; };
  if (editor_.size_dragging && !resting) {
    if (!sketched()) engine_->submit_sketch(key, doc_->history.applied_copy(), sketch_side_);
    return;
  }
  // A sketch in flight finishes first (a frame's work at most): a drag that rests then shows its
  // own size's sketch while the synthesis runs, not the one of a size it passed.
  if (engine_->sketch().running) return;
  if (editor_.size_dragging && !sketched()) {
    engine_->submit_sketch(key, doc_->history.applied_copy(), sketch_side_);
    return;
  }
  // Before the first Run only the analysis follows the edits (it is what the mask views show);
  // after it, with "re-run after edits" on, the whole result does.
  const retarget::Stage want =
      full_requested_ && editor_.live_update ? retarget::Stage::merge : retarget::Stage::significance;
  const auto& sent = engine_->submitted_key();
  if (sent && *sent == key && engine_->submitted_last() >= want) {  // asked for already (or cancelled)
    // Idle: a sketch of this size makes a drag's first frame as quick as the others (the sketch's
    // reduced analysis and the plan's palette are made once), and stands in for a result before
    // the first Run.
    if (!engine_->busy() && analysis_current() && !sketched())
      engine_->submit_sketch(key, doc_->history.applied_copy(), sketch_side_);
    return;
  }
  // A size being typed changes at every keystroke: wait until it settles. A stroke goes at once.
  if (sent && !(*sent == key) && sent->same_analysis(key) && !resting) return;
  engine_->submit(key, doc_->history.applied_copy(), want);
}

std::string App::title_state() const {
  if (loading_) return "opening";
  if (!engine_) return "no photo";
  const EngineState& s = engine_->state();
  switch (s.status) {
    case EngineStatus::running: return s.last == retarget::Stage::significance ? "analysing" : "running";
    case EngineStatus::failed: return "failed";
    case EngineStatus::cancelled: return "cancelled";
    default: break;
  }
  if (result_current()) return "result ready";
  if (analysis_current()) return "analysis ready";
  return "idle";
}

std::string App::status_text() const {
  if (exporting_) {
    if (!export_progress_) return "Exporting " + exporting_path_.filename().string() + "...";
    const std::string p = export_progress_->text();
    return "Exporting " + exporting_path_.filename().string() + " at full resolution" +
           (p.empty() ? "" : ": " + p) + " (Esc cancels)";
  }
  if (!notice_.empty() && std::chrono::steady_clock::now() - notice_at_ < std::chrono::seconds(6))
    return notice_;
  if (loading_) return "Opening " + loading_name_ + "...";
  if (!engine_) return "No photo open";
  const EngineState& s = engine_->state();
  char buf[256];
  if (editor_.size_dragging && sketch_shown()) {
    const SketchState& sk = engine_->sketch();
    std::snprintf(buf, sizeof buf, "Live sketch %dx%d in %.0f ms; the synthesis follows when the size rests",
                  sk.image->width(), sk.image->height(), sk.ms);
    return buf;
  }
  switch (s.status) {
    case EngineStatus::running: {
      const char* what = s.last == retarget::Stage::significance ? "Analysing" : "Running";
      if (s.preview.image && s.progress.stage == "synthesis")
        std::snprintf(buf, sizeof buf, "%s: synthesis level %d/%d, iteration %d", what, s.preview.level + 1,
                      s.preview.levels, s.preview.iteration + 1);
      else
        std::snprintf(buf, sizeof buf, "%s: %s %.0f%%", what,
                      s.progress.stage.empty() ? "starting" : s.progress.stage.c_str(),
                      s.progress.fraction * 100);
      return buf;
    }
    case EngineStatus::failed: return "Failed: " + s.error;
    case EngineStatus::cancelled: return "Cancelled";
    default: break;
  }
  if (result_current()) {
    if (engine_->scale() < 1.0 && s.results.result)
      std::snprintf(buf, sizeof buf, "Preview ready at %dx%d (%.1f s); the export renders %dx%d",
                    s.results.result->width(), s.results.result->height(), s.elapsed_ms / 1000.0,
                    doc_->target.width_px(), doc_->target.height_px());
    else
      std::snprintf(buf, sizeof buf, "Result ready (%.1f s)", s.elapsed_ms / 1000.0);
    return buf;
  }
  if (analysis_current()) return "Analysis ready: paint corrections, set a size, press R";
  return "Idle";
}

}  // namespace studio
