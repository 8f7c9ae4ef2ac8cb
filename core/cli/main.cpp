// `retarget`: the command-line front end. Parses options, runs the command on the main thread with
// a stop_token that SIGINT and SIGTERM trigger (SignalStop), and maps errors to exit codes:
// 0 success, 2 usage error, 3 bad input (unreadable/corrupt/unsupported/too large image, impossible
// size), 4 internal error (including failed writes), 130 interrupted (SIGINT), 143 terminated
// (SIGTERM).
#include <fcntl.h>
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <atomic>
#include <cerrno>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <stop_token>
#include <string>
#include <thread>

#include "commands.hpp"
#include "retarget/error.hpp"
#include "retarget/stop_signals.hpp"

#ifdef RETARGET_HAVE_CUDA
#include "retarget_cuda/backend.hpp"
#include "retarget_cuda/device.hpp"
#endif

namespace {

constexpr int kExitUsage = 2;
constexpr int kExitBadInput = 3;
constexpr int kExitInternal = 4;
constexpr int kExitInterrupted = 130;  // 128 + SIGINT
constexpr int kExitTerminated = 143;   // 128 + SIGTERM

std::string version_text() {
  std::string text = std::string("retarget ") + RETARGET_VERSION;
#ifdef RETARGET_HAVE_CUDA
  const retarget_cuda::DeviceInfo gpu = retarget_cuda::probe_device();
  text += gpu.available ? "\nCUDA device: " + gpu.name
                        : "\nCUDA: built in, no usable device (" + gpu.reason + ")";
#else
  text += "\nCUDA: not built in";
#endif
  return text;
}

// SIGINT and SIGTERM become a stop request. The handler is installed for the whole process
// (sigaction), so it runs on whichever thread the kernel picks, including threads that libraries
// such as OpenBLAS start before main() with the signals unblocked; all it does is write the
// signal's number to a pipe, which a watcher thread reads to request the stop. A second signal
// during the cleanup lands in the pipe too and changes nothing. SIGXFSZ is ignored, so a write
// past the file-size limit fails with EFBIG and the atomic writers remove their temporary file.
class SignalStop {
 public:
  SignalStop() {
    if (pipe2(pipe_, O_CLOEXEC) != 0 || fcntl(pipe_[1], F_SETFL, O_NONBLOCK) != 0) {
      std::perror("retarget: signal pipe");
      std::exit(kExitInternal);
    }
    write_end_ = pipe_[1];
    watcher_ = std::jthread([this] {
      unsigned char sig = 0;
      ssize_t n = 0;
      while ((n = read(pipe_[0], &sig, 1)) < 0 && errno == EINTR) {
      }
      if (n == 1 && sig != kWake) {
        signal_ = sig;
        source_.request_stop();
      }
    });
    retarget::install_stop_signals(on_signal);
  }
  ~SignalStop() {
    const unsigned char wake = kWake;
    if (write(pipe_[1], &wake, 1) != 1) watcher_.detach();  // the pipe is full of signals: leave it
    if (watcher_.joinable()) watcher_.join();
  }
  SignalStop(const SignalStop&) = delete;
  SignalStop& operator=(const SignalStop&) = delete;

  std::stop_token token() const { return source_.get_token(); }
  // The signal that asked to stop (SIGINT or SIGTERM), 0 while none did.
  int signal() const { return signal_.load(); }

 private:
  static constexpr unsigned char kWake = 0;  // no signal has number 0
  static void on_signal(int sig) {
    const int saved = errno;
    const auto byte = static_cast<unsigned char>(sig);
    [[maybe_unused]] const ssize_t n = write(write_end_, &byte, 1);  // a full pipe already says stop
    errno = saved;
  }
  static inline volatile sig_atomic_t write_end_ = -1;
  int pipe_[2] = {-1, -1};
  std::atomic<int> signal_{0};
  std::stop_source source_;
  std::jthread watcher_;
};

int exit_code_for(const retarget::Error& e) {
  switch (e.kind()) {
    case retarget::ErrorKind::usage: return kExitUsage;
    case retarget::ErrorKind::bad_input: return kExitBadInput;
    case retarget::ErrorKind::cancelled: return kExitInterrupted;
    case retarget::ErrorKind::io:
    case retarget::ErrorKind::internal: return kExitInternal;
  }
  return kExitInternal;
}

void add_input_options(CLI::App& app, retarget::cli::InputOptions& in) {
  app.add_option("--tmask", in.tmask, "Use this T-region mask (non-zero = texture) instead of detecting it");
  app.add_option("--tmask-add", in.tmask_add, "Mask of pixels to add to the detected T-region");
  app.add_option("--tmask-remove", in.tmask_remove, "Mask of pixels to remove from the T-region");
  app.add_option("--protect", in.protect, "Mask of pixels to keep (significance 1)");
  app.add_option("--discard", in.discard, "Mask of pixels to remove first (significance 0)");
  app.add_option("--significance", in.significance,
                 "8-bit map replacing the computed significance: 255 = protect, 0 = remove first");
  app.add_option("--strokes", in.strokes,
                 "Apply the brush strokes of an editor session (PHOTO.retarget.json) after the masks");
  app.add_option("--dump-dir", in.dump_dir, "Write every intermediate image here");
  app.add_option("--report", in.report, "Write per-stage times, sizes and methods as JSON");
  app.add_option("--max-megapixels", in.max_megapixels, "Refuse photos larger than this")
      ->capture_default_str();
  app.add_flag("-q,--quiet", in.quiet, "No progress output");
  app.add_flag("--overwrite", in.overwrite, "Replace existing output files (also the input itself)");
}

CLI::App* add_eval_command(CLI::App& app, retarget::cli::EvalOptions& ev) {
  CLI::App* eval = app.add_subcommand(
      "eval", "Run several methods over photos, score them by bidirectional similarity, tabulate");
  eval->add_option("photos", ev.photos, "Photos and/or directories of photos")->required();
  eval->add_option("--methods", ev.methods, "Comma-separated methods to compare")->capture_default_str();
  eval->add_option("--width", ev.width, "Target width: pixels or percent of each photo (50%)");
  eval->add_option("--height", ev.height, "Target height: pixels or percent of each photo");
  eval->add_option("--out-dir", ev.out_dir, "Where to write results, contact sheets and tables")->required();
  eval->add_option("--max-side", ev.max_side, "Downscale photos to this long side first (0 = off)")
      ->capture_default_str();
  eval->add_option("--max-megapixels", ev.max_megapixels, "Refuse photos larger than this")
      ->capture_default_str();
  eval->add_flag("-q,--quiet", ev.quiet, "No progress output");
  eval->add_flag("--overwrite", ev.overwrite, "Replace existing output files");
  return eval;
}

}  // namespace

int main(int argc, char** argv) {
  SignalStop signals;  // first: a signal during start-up asks to stop too
  retarget::cli::RetargetOptions opt;
  retarget::cli::InputOptions analyze_opt;
  std::string width, height;

  CLI::App app{
      "Resize photos to a new aspect ratio by re-synthesizing their textures (content-aware retargeting).\n"
      "  retarget IN -o OUT --width 50%\n"
      "  retarget analyze IN --dump-dir DIR\n"
      "  retarget eval PHOTOS... --width 50% --out-dir DIR",
      "retarget"};
  app.set_version_flag("--version", version_text);
  app.add_option("input", opt.in.input, "Photo to resize (JPEG, PNG, TIFF or WebP)");
  app.add_option("-o,--output", opt.output, "Where to write the result (format from the extension)");
  app.add_option("--width", width,
                 "Target width: pixels (640) or percent of the source (50%); default unchanged");
  app.add_option("--height", height, "Target height: pixels or percent; default unchanged");
  app.add_option("--method", opt.method, "synthesis, multiop, seam, scale or crop")
      ->capture_default_str()
      ->check(CLI::IsMember({"scale", "crop", "seam", "multiop", "synthesis"}));
  app.add_option("--backend", opt.backend, "Synthesis backend: auto, cpu or cuda")
      ->capture_default_str()
      ->check(CLI::IsMember({"auto", "cpu", "cuda"}));
  app.add_option("--seed", opt.seed, "Synthesis seed: the same seed gives the same result")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  app.add_option("--plan-out", opt.plan_out, "Write the operator plan (crop, seams, scaling) as JSON");
  app.add_option("--jpeg-quality", opt.jpeg_quality, "JPEG/WebP quality 1..100 (100 = lossless WebP)")
      ->capture_default_str();
  add_input_options(app, opt.in);

  CLI::App* analyze =
      app.add_subcommand("analyze", "Detect the T-region and the significance map, dump every map");
  analyze->add_option("input", analyze_opt.input, "Photo to analyze")->required();
  add_input_options(*analyze, analyze_opt);
  retarget::cli::EvalOptions eval_opt;
  CLI::App* eval = add_eval_command(app, eval_opt);

  try {
    app.parse(argc, argv);
    if (!*analyze && !*eval) {
      if (opt.in.input.empty()) throw CLI::RequiredError("input");
      if (opt.output.empty()) throw CLI::RequiredError("--output");
    }
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForVersion& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    std::fprintf(stderr, "retarget: %s (see --help)\n", e.what());
    return kExitUsage;
  }

  try {
    retarget::JobControl job;
    job.stop = signals.token();
    if (*analyze) {
      retarget::cli::run_analyze(analyze_opt, job);
      return 0;
    }
#ifdef RETARGET_HAVE_CUDA
    const retarget::BackendFactory backends = retarget_cuda::backend_factory();
#else
    const retarget::BackendFactory backends = retarget::cpu_only_backends();
#endif
    if (*eval) return retarget::cli::run_eval(eval_opt, backends, job);
    if (!width.empty()) opt.width = retarget::cli::parse_size(width, "width");
    if (!height.empty()) opt.height = retarget::cli::parse_size(height, "height");
    retarget::cli::run_retarget(opt, backends, job);
    return 0;
  } catch (const retarget::Error& e) {
    if (e.kind() == retarget::ErrorKind::cancelled || signals.signal() != 0) {
      std::fprintf(stderr, "%sretarget: interrupted, nothing written\n", isatty(2) ? "\n" : "");
      return signals.signal() == SIGTERM ? kExitTerminated : kExitInterrupted;
    }
    std::fprintf(stderr, "retarget: %s\n", e.what());
    return exit_code_for(e);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "retarget: internal error: %s\n", e.what());
    return kExitInternal;
  }
}
