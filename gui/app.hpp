// The editor application: the GLFW window and GL context, the ImGui frame, the open document and
// its engine session, the panels, and the commands they queue. Everything here runs on the one
// UI/GL thread; blocking work goes to BackgroundTasks and the PipelineWorker, whose results are
// collected once per frame (the UI never waits on them).
//
// Frame: collect finished tasks and engine events -> panels and shortcuts queue commands ->
// commands run -> a job is submitted if the document changed -> textures stream in within a byte
// budget -> canvas quad + ImGui drawn -> optional screenshot -> swap.
#pragma once

#include <chrono>
#include <cstdint>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "background_task.hpp"
#include "cli_args.hpp"
#include "commands.hpp"
#include "document.hpp"
#include "document_loader.hpp"
#include "editor_state.hpp"
#include "engine_backends.hpp"
#include "engine_session.hpp"
#include "frame_stats.hpp"
#include "full_export.hpp"
#include "panels/canvas_panel.hpp"
#include "panels/engine_panel.hpp"
#include "panels/export_dialog.hpp"
#include "panels/file_browser.hpp"
#include "panels/help_panel.hpp"
#include "panels/menu_bar.hpp"
#include "panels/message_box.hpp"
#include "panels/panel_context.hpp"
#include "panels/status_bar.hpp"
#include "panels/target_panel.hpp"
#include "panels/tools_panel.hpp"
#include "panels/view_panel.hpp"
#include "proxy.hpp"
#include "recent_files.hpp"
#include "recovery.hpp"
#include "shortcuts.hpp"

struct GLFWwindow;

namespace studio {

struct GlResources;  // canvas renderer and textures: created and destroyed with the GL context

class App {
 public:
  App(CliArgs args, std::filesystem::path executable, BackendOffer backends);
  ~App();
  App(const App&) = delete;
  App& operator=(const App&) = delete;

  // Opens the window and runs until quit; returns the process exit code.
  int run();

  // GLFW callbacks land here (through the window's user pointer), on the UI thread.
  void on_drop(int count, const char** paths);
  void on_key(int key, int scancode, int action, int mods);
  void on_cursor(double x, double y);
  void on_input();  // any other input (buttons, wheel, text, resize): draw the next frame at once

 private:
  bool init(std::string& error);
  void shutdown();
  void frame();
  bool wants_continuous_frames() const;
  void pace_frames();

  // UI pass
  PanelContext make_context() const;
  void draw_ui(const PanelContext& ctx);
  void handle_shortcuts();
  void execute(Command& c);
  void execute(Action a);
  // Quits, or asks first when the document has changes a quit would lose.
  void request_quit();
  bool scripted() const;  // a screenshot or export run: nobody is there to answer questions

  // Files
  void open_path(const std::filesystem::path& path);
  void start_load(LoadRequest request);
  void save_session(const std::filesystem::path& path, bool overwrite);
  // Crash recovery (recovery.hpp): after every change the unsaved state goes to the photo's
  // recovery file, which goes once nothing is unsaved; a document opened with one asks first.
  void autosave();
  void offer_recovery();
  void drop_recovery();
  void start_export(const std::filesystem::path& path, int quality, bool overwrite);
  void report_result();                 // prints a line when a new result of the current job arrives
  std::string view_resolution() const;  // the canvas corner's note of what size the view shows
  void poll_tasks();
  void remember_recent(const std::filesystem::path& path);

  // Engine
  void submit_if_needed();
  void run_full();
  bool analysis_current() const;
  bool result_current() const;
  // The size slider's sketch stands in for the result: it matches the document's strokes and
  // method, and no result of the current size is there yet.
  bool sketch_shown() const;
  void note_sketch();  // a new sketch arrived: --stats figures
  std::string status_text() const;
  std::string title_state() const;

  // Canvas
  void update_textures();
  void rebuild_overlay_if_needed();
  Rect photo_rect() const;
  Rect target_rect(int w, int h) const;
  Rect shown_rect(int w, int h) const;  // a target-sized image (of the proxy or not) at its export size
  Rect result_rect() const;
  Rect fit_rect() const;
  void draw_canvas(int fb_w, int fb_h);
  bool view_ready() const;
  void take_screenshot(int fb_w, int fb_h);
  void automate();

  CliArgs args_;
  BackendOffer backends_;
  std::filesystem::path executable_;
  std::vector<std::filesystem::path> resource_dirs_;
  GLFWwindow* window_ = nullptr;
  bool imgui_ready_ = false;
  std::unique_ptr<GlResources> gl_;

  // The document and its engine. The engine is replaced with the document; the old one is
  // retired on a task because its destructor joins the worker thread.
  std::optional<Document> doc_;
  std::unique_ptr<EngineSession> engine_;
  bool full_requested_ = false;  // Run was pressed for this document: keep the result current
  DocumentParams last_params_;
  std::chrono::steady_clock::time_point params_changed_at_{};
  bool was_dragging_ = false;                           // a size slider was held last frame
  std::shared_ptr<const retarget::Image> seen_sketch_;  // the last sketch counted
  FrameStats sketch_times_;                             // submission to arrival, per sketch
  int sketch_side_ = kSketchMaxSide;                    // next_sketch_side after every drag
  double drag_sketch_ms_ = 0;                           // this drag's sketches: their time
  int drag_sketches_ = 0;                               // and their count
  bool layout_printed_ = false;                         // --stats: the width slider's place

  // Stroke overlay (built on a task from a copy of the strokes)
  struct Overlay {
    std::shared_ptr<const retarget::Image> image;
    std::uint64_t state_id = 0;
    std::size_t count = 0;
  };
  Overlay overlay_;
  std::optional<BackgroundTask<Overlay>> overlay_task_;

  std::optional<BackgroundTask<LoadedDocument>> loading_;
  std::string loading_name_;
  std::optional<BackgroundTask<std::string>> exporting_;  // returns an error message, empty on success
  std::filesystem::path exporting_path_;
  // An export of a document edited on a proxy renders the full resolution (full_export.hpp).
  std::stop_source export_stop_;
  std::shared_ptr<ExportProgress> export_progress_;         // null for an export of the displayed result
  std::shared_ptr<const retarget::Image> reported_result_;  // the last result announced
  std::vector<BackgroundTask<void>> retiring_;

  EditorState editor_;
  CommandQueue commands_;
  RecentFiles recent_;
  std::optional<std::filesystem::path> recent_file_;
  std::optional<RecoveryStore> recovery_;
  std::optional<JobKey> autosaved_;  // what the recovery file holds (the document's job key); none yet
  std::optional<retarget::Session> recovered_;  // on offer: autosave waits until it is taken or declined
  bool autosave_failed_ = false;                // reported once
  std::optional<std::filesystem::path> last_export_path_;
  int export_quality_ = 95;
  std::string notice_;  // last file operation, for the status line
  std::chrono::steady_clock::time_point notice_at_{};

  // Panels (UI state only)
  MenuBar menu_;
  ToolsPanel tools_;
  ViewPanel views_;
  TargetPanel target_panel_;
  EnginePanel engine_panel_;
  StatusBar status_bar_;
  FileBrowser browser_;
  ExportDialog export_dialog_;
  MessageBox messages_;
  HelpPanel help_;
  CanvasPanel canvas_;
  Rect canvas_area_;                // logical pixels, this frame
  std::vector<Vec2> cursor_trail_;  // every cursor position since the last frame (strokes keep them all)

  // Keyboard: ImGui 1.86 samples key state once per frame, so a key pressed and released between
  // two frames (a fast typist, xdotool, a slow frame) would be lost. Presses are recorded as
  // chords for the shortcuts, and a release that arrives in the same frame as its press reaches
  // ImGui one frame later.
  struct KeyEvent {
    int key, scancode, action, mods;
  };
  std::vector<KeyEvent> deferred_releases_;
  std::vector<int> pressed_this_frame_;
  std::vector<KeyChord> chords_;
  CanvasInfo canvas_info_;

  // Automation (command-line hooks) and measurements
  bool quit_ = false;
  int exit_code_ = 0;
  bool auto_export_started_ = false, auto_export_done_ = false;
  int ready_frames_ = 0;
  int extra_frames_ = 3;
  bool input_seen_ = true;
  std::chrono::steady_clock::time_point
      last_frame_start_{};  // ImGui settles hover/active state over a couple of frames after input
  int warmup_frames_ = 3;   // frames after the photo first shows, before statistics start
  std::chrono::steady_clock::time_point opened_at_{};
  FrameStats frames_;      // wall time per frame (what the user feels)
  double swap_ms_ = 0;     // the last glfwSwapBuffers (under Xvfb: the copy to the X server)
  FrameStats cpu_frames_;  // CPU time of the UI thread per frame (independent of machine load)
  std::chrono::steady_clock::time_point last_stats_print_{};
  std::string title_;
};

}  // namespace studio
