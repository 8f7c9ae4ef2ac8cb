// The adapter between core's SynthesisBackend interface and the CUDA context, its out-of-memory
// fallback to the CPU reference, and the engine's backend factory.
#include "retarget_cuda/backend.hpp"

#include <cstring>
#include <iostream>
#include <utility>

#include "retarget/error.hpp"
#include "retarget_cuda/device.hpp"

namespace retarget_cuda {

namespace {

using retarget::Error;
using retarget::ErrorKind;

// Thrown by the adapter when the device (or its pinned memory) is full; the fallback catches it.
class OutOfMemory : public Error {
 public:
  using Error::Error;
};

void raise(const Status& s, const char* what) {
  switch (s.code) {
    case StatusCode::ok: return;
    case StatusCode::cancelled: throw Error(ErrorKind::cancelled, "cancelled");
    case StatusCode::invalid_argument:
      throw Error(ErrorKind::usage, std::string("cuda synthesis backend: ") + what + ": " + s.message);
    case StatusCode::out_of_memory:
      throw OutOfMemory(ErrorKind::internal,
                        std::string("cuda synthesis backend: ") + what + ": " + s.message);
    case StatusCode::no_device:
    case StatusCode::cuda_error: break;
  }
  throw Error(ErrorKind::internal, std::string("cuda synthesis backend: ") + what + ": " + s.message);
}

RgbView rgb_view(const retarget::ImageView& v, const char* what) {
  if (!v.data || v.channels != 3 || v.type != retarget::SampleType::f32 || v.width <= 0 || v.height <= 0)
    throw Error(ErrorKind::usage,
                std::string("cuda synthesis backend: ") + what + " must be a non-empty RGB f32 view");
  return {static_cast<const float*>(v.data), v.width, v.height, v.stride};
}

MaskView mask_view(const retarget::ImageView& v, const char* what) {
  if (!v.data || v.channels != 1 || v.type != retarget::SampleType::u8)
    throw Error(ErrorKind::usage,
                std::string("cuda synthesis backend: ") + what + " must be a 1-channel u8 view");
  return {static_cast<const std::uint8_t*>(v.data), v.width, v.height, v.stride};
}

// The plain adapter: every call goes to the context.
class CudaBackend {
 public:
  explicit CudaBackend(std::unique_ptr<Context> ctx) : ctx_(std::move(ctx)) {}

  Context& context() { return *ctx_; }

  void begin_level(const retarget::ExemplarLevel& ex, const retarget::JobControl& job) {
    job.check_cancel();
    LevelDesc d;
    d.colour = rgb_view(ex.colour, "exemplar");
    d.candidates = mask_view(ex.candidates, "candidate mask");
    d.origin_x = ex.origin_x;
    d.origin_y = ex.origin_y;
    d.step_x = ex.step_x;
    d.step_y = ex.step_y;
    d.patch_size = ex.patch_size;
    raise(ctx_->begin_level(d, job.stop), "begin_level");
  }

  void nearest_neighbours(const retarget::SearchRequest& rq, std::span<retarget::Match> matches,
                          const retarget::JobControl& job) {
    job.check_cancel();
    const std::size_t ns = rq.sites.size();
    if (rq.windows.size() != ns || rq.previous.size() != ns || matches.size() != ns)
      throw Error(ErrorKind::usage, "cuda synthesis backend: search buffers disagree in size");
    take_sites(rq.sites);
    windows_.resize(ns);
    out_.resize(ns);
    for (std::size_t i = 0; i < ns; ++i) {
      const retarget::SearchWindow& w = rq.windows[i];
      windows_[i] = {w.x0, w.y0, w.x1, w.y1};
    }
    SearchDesc d;
    d.output = rgb_view(rq.output, "output");
    d.sites = sites_.data();
    d.windows = windows_.data();
    d.previous = rq.previous.data();
    d.count = ns;
    d.counts = rq.counts.data();
    d.omega = rq.omega;
    d.beta = rq.beta;
    if (ns > 0 && rq.counts.empty())
      throw Error(ErrorKind::usage, "cuda synthesis backend: search buffers disagree in size");
    raise(ctx_->nearest_neighbours(d, out_.data(), job.stop), "nearest_neighbours");
    for (std::size_t i = 0; i < ns; ++i) matches[i] = {out_[i].index, out_[i].cost};
  }

  void vote(const retarget::VoteRequest& rq, const retarget::JobControl& job) {
    job.check_cancel();
    const std::size_t ns = rq.sites.size();
    if (rq.matches.size() != ns || rq.weights.size() != ns ||
        rq.site_grid.size() != static_cast<std::size_t>(rq.grid_width) * rq.grid_height)
      throw Error(ErrorKind::usage, "cuda synthesis backend: vote buffers disagree in size");
    take_sites(rq.sites);
    out_.resize(ns);
    for (std::size_t i = 0; i < ns; ++i) out_[i] = {rq.matches[i].index, rq.matches[i].cost};
    const RgbView o = rgb_view(rq.output, "output");
    VoteDesc d;
    d.output = {static_cast<float*>(rq.output.data), o.width, o.height, o.stride};
    d.mask = mask_view(rq.mask, "mask");
    d.sites = sites_.data();
    d.matches = out_.data();
    d.weights = rq.weights.data();
    d.count = ns;
    d.site_grid = rq.site_grid.data();
    d.grid_width = rq.grid_width;
    d.grid_height = rq.grid_height;
    d.spacing = rq.spacing;
    raise(ctx_->vote(d, job.stop), "vote");
  }

 private:
  void take_sites(std::span<const retarget::PatchSite> sites) {
    sites_.resize(sites.size());
    for (std::size_t i = 0; i < sites.size(); ++i) {
      const retarget::PatchSite& p = sites[i];
      sites_[i] = {p.x, p.y, p.x0, p.x1, p.y0, p.y1, p.cx, p.cy, p.spread};
    }
  }

  std::unique_ptr<Context> ctx_;
  std::vector<Site> sites_;
  std::vector<Window> windows_;
  std::vector<Match> out_;
};

// The backend handed out: the adapter, plus a host copy of the current level so that the CPU
// reference can take over in the middle of a level when the device runs out of memory.
class SafeCudaBackend final : public retarget::SynthesisBackend {
 public:
  SafeCudaBackend(std::unique_ptr<Context> ctx, BackendOptions options)
      : gpu_(std::move(ctx)), options_(std::move(options)) {
    stats_.device = gpu_.context().device_name();
  }

  // "cpu" when every level went to the CPU for want of a tensor-core path (cpu_without_tensor_path).
  const char* name() const override {
    if (cpu_levels_ > 0 && cpu_levels_ == stats_.levels.size()) return "cpu";
    return on_cpu_ || cpu_levels_ > 0 ? "cuda+cpu" : "cuda";
  }
  const BackendStats& stats() const { return stats_; }

  retarget::BackendReport report() const override {
    retarget::BackendReport r{stats_.device, stats_.fallback, {}};
    for (const LevelStats& l : stats_.levels) {
      const Stats& c = l.counters;
      r.levels.push_back({l.exemplar_width, l.exemplar_height, l.path, c.search_gpu_ms, c.search_wall_ms,
                          c.vote_wall_ms, c.level_wall_ms,
                          c.search_gpu_ms > 0 ? c.search_flops / (c.search_gpu_ms * 1e9) : 0.0});
    }
    return r;
  }

  void begin_level(const retarget::ExemplarLevel& ex, const retarget::JobControl& job) override {
    keep_level(ex);
    stats_.levels.push_back({ex.colour.width, ex.colour.height, "", {}});
    cpu_ready_ = false;
    // Later levels are larger, so only a smaller one gets another try on the device.
    if (on_cpu_ && level_bytes_ < failed_bytes_) on_cpu_ = false;
    level_on_cpu_ = false;
    std::string why;
    if (!on_cpu_ && options_.cpu_without_tensor_path && !gpu_.context().tensor_path(ex.patch_size, &why)) {
      level_on_cpu_ = true;
      ++cpu_levels_;
      stats_.levels.back().path = "cpu";
      if (stats_.fallback.empty()) {
        stats_.fallback = "the CUDA device " + stats_.device + " has no tensor-core search for " +
                          std::to_string(ex.patch_size) + "x" + std::to_string(ex.patch_size) + " patches (" +
                          why + "): the CPU runs the synthesis, faster there than the device's exact kernel";
        say(stats_.fallback);
      }
    }
    if (on_device()) {
      gpu_.context().reset_stats();
      try {
        gpu_.begin_level(ex, job);
        stats_.levels.back().path = gpu_.context().path_name();
        return;
      } catch (const OutOfMemory& e) {
        fall_back(e, "preparing the level");
      }
    }
    cpu(job);
  }

  void nearest_neighbours(const retarget::SearchRequest& rq, std::span<retarget::Match> matches,
                          const retarget::JobControl& job) override {
    if (on_device()) {
      try {
        gpu_.nearest_neighbours(rq, matches, job);
        stats_.levels.back().counters = gpu_.context().stats();
        return;
      } catch (const OutOfMemory& e) {
        fall_back(e, "searching");
      }
    }
    cpu(job).nearest_neighbours(rq, matches, job);
  }

  void vote(const retarget::VoteRequest& rq, const retarget::JobControl& job) override {
    if (on_device()) {
      try {
        gpu_.vote(rq, job);
        stats_.levels.back().counters = gpu_.context().stats();
        return;
      } catch (const OutOfMemory& e) {
        fall_back(e, "voting");
      }
    }
    cpu(job).vote(rq, job);
  }

 private:
  void keep_level(const retarget::ExemplarLevel& ex) {
    const int w = ex.colour.width, h = ex.colour.height;
    if (!ex.colour.data || !ex.candidates.data || w <= 0 || h <= 0 || ex.colour.channels != 3 ||
        ex.colour.type != retarget::SampleType::f32 || ex.candidates.channels != 1 ||
        ex.candidates.type != retarget::SampleType::u8 || ex.candidates.width != w ||
        ex.candidates.height != h)
      throw Error(ErrorKind::usage,
                  "cuda synthesis backend: exemplar must be RGB f32 with a u8 mask of its size");
    colour_.resize(static_cast<std::size_t>(w) * h * 3);
    mask_.resize(static_cast<std::size_t>(w) * h);
    for (int y = 0; y < h; ++y) {
      std::memcpy(colour_.data() + static_cast<std::size_t>(y) * w * 3,
                  static_cast<const std::byte*>(ex.colour.data) + y * ex.colour.stride,
                  static_cast<std::size_t>(w) * 12);
      std::memcpy(mask_.data() + static_cast<std::size_t>(y) * w,
                  static_cast<const std::byte*>(ex.candidates.data) + y * ex.candidates.stride, w);
    }
    level_ = ex;
    level_.colour = {colour_.data(), w, h, 3, retarget::SampleType::f32, static_cast<std::size_t>(w) * 12};
    level_.candidates = {mask_.data(), w, h, 1, retarget::SampleType::u8, static_cast<std::size_t>(w)};
    level_bytes_ = static_cast<std::size_t>(w) * h;
  }

  void fall_back(const OutOfMemory& e, const char* when) {
    if (!options_.cpu_fallback) throw Error(ErrorKind::internal, e.what());
    on_cpu_ = true;
    failed_bytes_ = level_bytes_;
    gpu_.context().release();
    std::string msg =
        std::string("CUDA out of memory while ") + when + " (" + e.what() + "): the CPU takes over";
    if (!stats_.levels.empty()) stats_.levels.back().path = "cpu";
    stats_.fallback = msg;
    say(msg);
  }

  // Whether the current level's work goes to the device (not after an out-of-memory fallback, and
  // not where the device has no tensor-core path and `auto` chose).
  bool on_device() const { return !on_cpu_ && !level_on_cpu_; }

  void say(const std::string& msg) const {
    if (options_.on_message)
      options_.on_message(msg);
    else
      std::cerr << "retarget: " << msg << "\n";
  }

  retarget::SynthesisBackend& cpu(const retarget::JobControl& job) {
    if (!cpu_) cpu_ = retarget::make_cpu_backend();
    if (!cpu_ready_) {
      cpu_->begin_level(level_, job);
      cpu_ready_ = true;
    }
    return *cpu_;
  }

  CudaBackend gpu_;
  BackendOptions options_;
  std::unique_ptr<retarget::SynthesisBackend> cpu_;
  bool on_cpu_ = false, cpu_ready_ = false;
  bool level_on_cpu_ = false;   // this level runs on the CPU for want of a tensor-core path
  std::size_t cpu_levels_ = 0;  // levels that did
  std::vector<float> colour_;
  std::vector<std::uint8_t> mask_;
  retarget::ExemplarLevel level_;
  std::size_t level_bytes_ = 0, failed_bytes_ = 0;
  BackendStats stats_;
};

}  // namespace

std::unique_ptr<retarget::SynthesisBackend> make_cuda_backend(std::string* why_not,
                                                              const BackendOptions& options) {
  const DeviceInfo info = probe_device();
  if (!info.available) {
    if (why_not) *why_not = info.reason;
    return nullptr;
  }
  ContextOptions co;
  co.device = options.device;
  co.path = options.path;
  co.memory_limit = options.memory_limit;
  std::unique_ptr<Context> ctx;
  const Status s = Context::create(co, ctx);
  if (!s.ok()) {
    if (why_not) *why_not = s.message;
    return nullptr;
  }
  return std::make_unique<SafeCudaBackend>(std::move(ctx), options);
}

retarget::BackendFactory backend_factory(BackendOptions options) {
  return [options](retarget::BackendChoice choice,
                   std::string& note) -> std::unique_ptr<retarget::SynthesisBackend> {
    if (choice == retarget::BackendChoice::cpu) return retarget::make_cpu_backend();
    std::string why;
    BackendOptions o = options;
    o.cpu_without_tensor_path =
        choice == retarget::BackendChoice::automatic && o.path == SearchPath::automatic;
    if (auto gpu = make_cuda_backend(&why, o)) return gpu;
    if (choice == retarget::BackendChoice::cuda)
      throw Error(ErrorKind::usage, "the CUDA backend is not available: " + why);
    note = "no CUDA device (" + why + "): using the CPU";
    return retarget::make_cpu_backend();
  };
}

const BackendStats* backend_stats(const retarget::SynthesisBackend& backend) {
  const auto* b = dynamic_cast<const SafeCudaBackend*>(&backend);
  return b ? &b->stats() : nullptr;
}

}  // namespace retarget_cuda
