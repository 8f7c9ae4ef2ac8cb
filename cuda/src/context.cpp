// Host side of the CUDA synthesis backend: validation, the grow-only device and pinned pools of a
// job, the routing of sites between the tensor-core and the exact kernels, and the one stream all
// of it is queued on. The host waits on the stream only where it needs a result (matches, the
// voted output, the end of a level's preparation), polling so that a stop request reaches running
// kernels through a flag in mapped host memory.
#include <cuda_runtime.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstring>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include "kernels.hpp"
#include "path_choice.hpp"
#include "retarget_cuda/synthesis.hpp"

namespace retarget_cuda {

using namespace detail;

namespace {

using Clock = std::chrono::steady_clock;

double ms_since(Clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
}

Status invalid(std::string message) {
  return {StatusCode::invalid_argument, std::move(message)};
}

Status cuda_status(cudaError_t e, const char* what) {
  if (e == cudaSuccess) return {};
  cudaGetLastError();  // clear a non-sticky error so that it does not resurface at the next launch
  StatusCode code = StatusCode::cuda_error;
  if (e == cudaErrorMemoryAllocation)
    code = StatusCode::out_of_memory;
  else if (e == cudaErrorNoDevice || e == cudaErrorInsufficientDriver)
    code = StatusCode::no_device;
  return {code, std::string(what) + ": " + cudaGetErrorString(e)};
}

#define RC_TRY(expr)                         \
  do {                                       \
    Status rc_status_ = (expr);              \
    if (!rc_status_.ok()) return rc_status_; \
  } while (0)
#define RC_CUDA(call, what) RC_TRY(cuda_status((call), what))

struct Pools {
  std::size_t used = 0;   // device bytes held by the context's buffers
  std::size_t limit = 0;  // 0 = no limit of our own (the device's memory still is one)
  bool async = true;      // stream-ordered allocation (no implicit device synchronization)
};

// A grow-only device buffer. Growing frees the old block first, stream-ordered, so work queued
// earlier that still reads it is unaffected. The destructor frees what is left (cudaFree also
// takes stream-ordered allocations; the context has waited for its stream by then).
class DeviceBuffer {
 public:
  DeviceBuffer() = default;
  DeviceBuffer(const DeviceBuffer&) = delete;
  DeviceBuffer& operator=(const DeviceBuffer&) = delete;
  ~DeviceBuffer() {
    if (ptr_) cudaFree(ptr_);
  }
  Status reserve(std::size_t bytes, cudaStream_t stream, Pools& pools) {
    if (bytes <= cap_) return {};
    release(stream, pools);
    std::size_t want = std::max<std::size_t>(bytes + bytes / 4, 256);
    if (pools.limit && pools.used + want > pools.limit) want = bytes;
    if (pools.limit && pools.used + want > pools.limit)
      return {StatusCode::out_of_memory,
              "device memory limit of " + std::to_string(pools.limit) + " bytes reached"};
    const cudaError_t e = pools.async ? cudaMallocAsync(&ptr_, want, stream) : cudaMalloc(&ptr_, want);
    if (e != cudaSuccess) {
      ptr_ = nullptr;
      return cuda_status(e, ("device allocation of " + std::to_string(want) + " bytes").c_str());
    }
    cap_ = want;
    pools.used += want;
    return {};
  }
  void release(cudaStream_t stream, Pools& pools) {
    if (!ptr_) return;
    if (pools.async)
      cudaFreeAsync(ptr_, stream);
    else
      cudaFree(ptr_);
    pools.used -= cap_;
    ptr_ = nullptr;
    cap_ = 0;
  }
  template <class T>
  T* get() const {
    return static_cast<T*>(ptr_);
  }

 private:
  void* ptr_ = nullptr;
  std::size_t cap_ = 0;
};

// A grow-only pinned host buffer (the source or target of asynchronous copies). Callers only
// grow it when no copy from or into it is in flight (at the start of a call, after the last wait).
class HostBuffer {
 public:
  HostBuffer() = default;
  HostBuffer(const HostBuffer&) = delete;
  HostBuffer& operator=(const HostBuffer&) = delete;
  ~HostBuffer() { release(); }
  Status reserve(std::size_t bytes) {
    if (bytes <= cap_) return {};
    release();
    const std::size_t want = std::max<std::size_t>(bytes + bytes / 4, 256);
    const cudaError_t e = cudaMallocHost(&ptr_, want);
    if (e != cudaSuccess) {
      ptr_ = nullptr;
      return cuda_status(e, "pinned host allocation");
    }
    cap_ = want;
    return {};
  }
  void release() {
    if (ptr_) cudaFreeHost(ptr_);
    ptr_ = nullptr;
    cap_ = 0;
  }
  template <class T>
  T* get() const {
    return static_cast<T*>(ptr_);
  }

 private:
  void* ptr_ = nullptr;
  std::size_t cap_ = 0;
};

std::uint32_t spread_bits(std::uint32_t v) {
  v &= 0xffffu;
  v = (v | (v << 8)) & 0x00ff00ffu;
  v = (v | (v << 4)) & 0x0f0f0f0fu;
  v = (v | (v << 2)) & 0x33333333u;
  v = (v | (v << 1)) & 0x55555555u;
  return v;
}

// Z-order of a window's corner: sites whose windows start close together share a tile, so a
// tile's union window stays close to one window.
std::uint32_t morton(int x, int y) {
  return spread_bits(static_cast<std::uint32_t>(std::clamp(x, 0, 65535))) |
         (spread_bits(static_cast<std::uint32_t>(std::clamp(y, 0, 65535))) << 1);
}

}  // namespace

struct Context::Impl {
  ContextOptions options;
  int cc_major = 0, cc_minor = 0, sms = 1;
  std::size_t smem_optin = 0;
  bool tc_built = false;
  int tc_configured_patch = 0;
  bool tc_configured_half = false;
  std::string name;
  cudaStream_t stream = nullptr;
  bool own_stream = false;
  cudaEvent_t ev0 = nullptr, ev1 = nullptr;
  volatile int* stop_host = nullptr;  // mapped: the kernels poll it
  int* stop_dev = nullptr;
  DeviceBuffer zero_flag;  // stands in for stop_dev when mapped memory is unavailable
  Pools pools;
  Stats stats;

  // The level.
  bool ready = false, tc = false, half = false;  // half: the tensor cores rank in FP16, else TF32
  int ew = 0, eh = 0, patch = 0;
  float mean[3] = {0.0f, 0.0f, 0.0f};
  float xc = 0.0f, yc = 0.0f;
  std::vector<std::int32_t> sat;  // summed-area table of the candidate mask
  DeviceBuffer d_rgb, d_ex4, d_exb, d_exh0, d_exh1, d_cand, d_valid, d_xs, d_ys;
  HostBuffer h_stage;

  // The output as the device holds it, and its pinned mirror (always equal after a wait).
  DeviceBuffer d_out;
  HostBuffer h_out;
  int ow = 0, oh = 0;
  bool mirror = false;

  // Search.
  DeviceBuffer d_counts, d_queries, d_best, d_match, d_items, d_slot_query, d_bbox, d_feat, d_na, d_slot_win,
      d_part;
  HostBuffer h_counts, h_queries, h_match, h_items, h_slot_query, h_bbox;
  std::vector<std::pair<std::uint32_t, std::int32_t>> order;
  std::vector<std::int32_t> tc_ids, simt_ids;
  std::vector<int4> items;

  // Vote.
  DeviceBuffer d_vsites, d_grid, d_mask;
  HostBuffer h_vsites, h_grid, h_mask;

  // The buffers free themselves after this body, once nothing on the stream can read them.
  ~Impl() {
    if (stream) cudaStreamSynchronize(stream);
    if (stop_host) cudaFreeHost(const_cast<int*>(stop_host));
    if (ev0) cudaEventDestroy(ev0);
    if (ev1) cudaEventDestroy(ev1);
    if (own_stream && stream) cudaStreamDestroy(stream);
  }

  Status use_device() { return cuda_status(cudaSetDevice(options.device), "cudaSetDevice"); }

  // Waits for the stream; a stop request raises the kernels' flag and the call reports cancelled
  // once they have wound down (their results are then incomplete).
  Status wait(const std::stop_token& stop) {
    bool stopping = false;
    const auto t0 = Clock::now();
    for (;;) {
      const cudaError_t e = cudaStreamQuery(stream);
      if (e == cudaSuccess) break;
      if (e != cudaErrorNotReady) return cuda_status(e, "synthesis kernels");
      if (!stopping && stop.stop_requested()) {
        stopping = true;
        if (stop_host) *stop_host = 1;
      }
      // Spin briefly (most waits are sub-millisecond), then sleep so a long search leaves the
      // core to others.
      if (Clock::now() - t0 < std::chrono::milliseconds(2))
        std::this_thread::yield();
      else
        std::this_thread::sleep_for(std::chrono::microseconds(100));
    }
    if (stopping) {
      if (stop_host) *stop_host = 0;
      return {StatusCode::cancelled, "cancelled"};
    }
    return {};
  }

  LevelData level_data() const {
    LevelData lv;
    lv.ex4 = d_ex4.get<float4>();
    lv.exb = d_exb.get<std::uint32_t>();
    lv.exh0 = d_exh0.get<std::uint32_t>();
    lv.exh1 = d_exh1.get<std::uint32_t>();
    lv.cand = d_cand.get<float4>();
    lv.valid = d_valid.get<std::uint8_t>();
    lv.xs = d_xs.get<float>();
    lv.ys = d_ys.get<float>();
    lv.ew = ew;
    lv.eh = eh;
    lv.patch = patch;
    lv.m0 = mean[0];
    lv.m1 = mean[1];
    lv.m2 = mean[2];
    lv.xc = xc;
    lv.yc = yc;
    return lv;
  }

  void release_all() {
    if (stream) cudaStreamSynchronize(stream);
    for (DeviceBuffer* b :
         {&d_rgb,  &d_ex4,  &d_exb,    &d_exh0,     &d_exh1, &d_cand,   &d_valid, &d_xs,
          &d_ys,   &d_out,  &d_counts, &d_queries,  &d_best, &d_match,  &d_items, &d_slot_query,
          &d_bbox, &d_feat, &d_na,     &d_slot_win, &d_part, &d_vsites, &d_grid,  &d_mask})
      b->release(stream, pools);
    for (HostBuffer* b : {&h_stage, &h_out, &h_counts, &h_queries, &h_match, &h_items, &h_slot_query, &h_bbox,
                          &h_vsites, &h_grid, &h_mask})
      b->release();
    if (stream) cudaStreamSynchronize(stream);
    ready = false;
    mirror = false;
  }

  // An allocation failure frees the pools, so the caller can hand the work to the CPU.
  Status dev(DeviceBuffer& b, std::size_t bytes) {
    Status s = b.reserve(bytes, stream, pools);
    if (s.code == StatusCode::out_of_memory) release_all();
    return s;
  }
  Status host(HostBuffer& b, std::size_t bytes) {
    Status s = b.reserve(bytes);
    if (s.code == StatusCode::out_of_memory) release_all();
    return s;
  }

  // Makes the device output equal to `v`, uploading only the rows that differ from the mirror
  // (after a vote the caller's copy is the mirror, so the M-step calls that follow upload nothing).
  Status sync_output(const RgbView& v) {
    if (!v.data || v.width <= 0 || v.height <= 0 || v.stride < static_cast<std::size_t>(v.width) * 12)
      return invalid("output must be a non-empty RGB f32 view");
    const std::size_t row = static_cast<std::size_t>(v.width) * 12;
    const auto src = [&](int y) {
      return reinterpret_cast<const std::byte*>(v.data) + static_cast<std::size_t>(y) * v.stride;
    };
    int first = 0, last = v.height - 1;
    if (!mirror || v.width != ow || v.height != oh) {
      mirror = false;
      RC_TRY(host(h_out, row * v.height));
      RC_TRY(dev(d_out, row * v.height));
      ow = v.width;
      oh = v.height;
    } else {
      const std::byte* m = h_out.get<std::byte>();
      while (first < v.height && std::memcmp(m + first * row, src(first), row) == 0) ++first;
      if (first == v.height) return {};
      while (last > first && std::memcmp(m + last * row, src(last), row) == 0) --last;
    }
    std::byte* m = h_out.get<std::byte>();
    for (int y = first; y <= last; ++y) std::memcpy(m + y * row, src(y), row);
    RC_CUDA(cudaMemcpyAsync(d_out.get<std::byte>() + first * row, m + first * row, (last - first + 1) * row,
                            cudaMemcpyHostToDevice, stream),
            "output upload");
    mirror = true;
    return {};
  }

  int choose_splits(int tiles, int max_items) const {
    int best = 1;
    double best_eff = 0.0;
    // The fullest last wave (one block per SM): e.g. 157 tiles take 5 splits (99% of the
    // waves busy) rather than the first above 90%, 4 (95%). More splits cost only their merges
    // and kTopK more exact re-ranks per site each.
    for (int s = 1; s <= 16 && s <= max_items; ++s) {
      const int ctas = tiles * s;
      const int waves = (ctas + sms - 1) / sms;
      const double eff = static_cast<double>(ctas) / (static_cast<double>(waves) * sms);
      if (eff > best_eff + 0.01) best = s, best_eff = eff;
    }
    return best;
  }

  std::int32_t valid_in(const Window& w) const {
    const int W = ew + 1;
    return sat[static_cast<std::size_t>(w.y1 + 1) * W + w.x1 + 1] -
           sat[static_cast<std::size_t>(w.y0) * W + w.x1 + 1] -
           sat[static_cast<std::size_t>(w.y1 + 1) * W + w.x0] +
           sat[static_cast<std::size_t>(w.y0) * W + w.x0];
  }

  bool tensor_path(int patch_size, bool& half_out, std::string* why_not) const {
    return tensor_path_for({cc_major, cc_minor, tc_built, smem_optin}, patch_size, options.path, half_out,
                           why_not);
  }

  Status begin_level(const LevelDesc& d, const std::stop_token& stop);
  Status search(const SearchDesc& d, Match* matches, const std::stop_token& stop);
  Status vote(const VoteDesc& d, const std::stop_token& stop);
};

Status Context::Impl::begin_level(const LevelDesc& d, const std::stop_token& stop) {
  const RgbView& c = d.colour;
  if (!c.data || c.width <= 0 || c.height <= 0 || c.stride < static_cast<std::size_t>(c.width) * 12)
    return invalid("exemplar must be a non-empty RGB f32 view");
  if (d.patch_size < 1 || d.patch_size % 2 == 0 || d.patch_size > kMaxPatch || d.patch_size > c.width ||
      d.patch_size > c.height)
    return invalid("patch size " + std::to_string(d.patch_size) + " must be odd, at most " +
                   std::to_string(kMaxPatch) + " and fit the exemplar");
  if (!d.candidates.data || d.candidates.width != c.width || d.candidates.height != c.height ||
      d.candidates.stride < static_cast<std::size_t>(c.width))
    return invalid("candidate mask must be 1-channel u8 of the exemplar size");
  ready = false;
  mirror = false;
  ew = c.width;
  eh = c.height;
  patch = d.patch_size;
  const std::size_t npix = static_cast<std::size_t>(ew) * eh;

  // Staging: RGB rows, then xs, ys, then the mask bytes.
  const std::size_t rgb_bytes = npix * 12, coord_bytes = (static_cast<std::size_t>(ew) + eh) * 4;
  RC_TRY(host(h_stage, rgb_bytes + coord_bytes + npix));
  float* rgb = h_stage.get<float>();
  float* xs = rgb + npix * 3;
  float* ys = xs + ew;
  std::uint8_t* valid = reinterpret_cast<std::uint8_t*>(ys + eh);
  double sum[3] = {0.0, 0.0, 0.0};
  for (int y = 0; y < eh; ++y) {
    if ((y & 63) == 0 && stop.stop_requested()) return {StatusCode::cancelled, "cancelled"};
    const float* s =
        reinterpret_cast<const float*>(reinterpret_cast<const std::byte*>(c.data) + y * c.stride);
    std::memcpy(rgb + static_cast<std::size_t>(y) * ew * 3, s, static_cast<std::size_t>(ew) * 12);
    for (int x = 0; x < ew; ++x)
      for (int k = 0; k < 3; ++k) sum[k] += s[3 * x + k];
  }
  for (int k = 0; k < 3; ++k) mean[k] = static_cast<float>(sum[k] / static_cast<double>(npix));
  // The coordinates exactly as the CPU reference computes them.
  for (int x = 0; x < ew; ++x) xs[x] = d.origin_x + static_cast<float>(x) * d.step_x;
  for (int y = 0; y < eh; ++y) ys[y] = d.origin_y + static_cast<float>(y) * d.step_y;
  xc = xs[(ew - 1) / 2];
  yc = ys[(eh - 1) / 2];
  sat.assign(static_cast<std::size_t>(ew + 1) * (eh + 1), 0);
  for (int y = 0; y < eh; ++y) {
    const std::uint8_t* m = d.candidates.data + y * d.candidates.stride;
    std::int32_t run = 0;
    for (int x = 0; x < ew; ++x) {
      valid[static_cast<std::size_t>(y) * ew + x] = m[x] != 0;
      run += m[x] != 0;
      sat[static_cast<std::size_t>(y + 1) * (ew + 1) + x + 1] =
          sat[static_cast<std::size_t>(y) * (ew + 1) + x + 1] + run;
    }
  }

  tc = tensor_path(patch, half, nullptr);
  RC_TRY(dev(d_rgb, rgb_bytes));
  RC_TRY(dev(d_ex4, npix * 16));
  RC_TRY(dev(d_valid, (npix + 3) / 4 * 4));  // the tensor-core search copies whole aligned words
  RC_TRY(dev(d_xs, static_cast<std::size_t>(ew) * 4));
  RC_TRY(dev(d_ys, static_cast<std::size_t>(eh) * 4));
  const std::size_t half_bytes = (3 * npix + kHalfPad) * 2;
  if (tc) {
    if (half) {
      RC_TRY(dev(d_exh0, half_bytes));
      RC_TRY(dev(d_exh1, half_bytes));
    } else {
      RC_TRY(dev(d_exb, rgb_bytes));
    }
    RC_TRY(dev(d_cand, npix * 16));
    if (tc_configured_patch != patch || tc_configured_half != half) {
      RC_CUDA(tc_configure(patch, half, smem_optin), "tensor-core kernel configuration");
      tc_configured_patch = patch;
      tc_configured_half = half;
    }
  }
  RC_CUDA(cudaMemcpyAsync(d_rgb.get<float>(), rgb, rgb_bytes, cudaMemcpyHostToDevice, stream),
          "exemplar upload");
  RC_CUDA(cudaMemcpyAsync(d_xs.get<float>(), xs, static_cast<std::size_t>(ew) * 4, cudaMemcpyHostToDevice,
                          stream),
          "coordinate upload");
  RC_CUDA(cudaMemcpyAsync(d_ys.get<float>(), ys, static_cast<std::size_t>(eh) * 4, cudaMemcpyHostToDevice,
                          stream),
          "coordinate upload");
  RC_CUDA(cudaMemcpyAsync(d_valid.get<std::uint8_t>(), valid, npix, cudaMemcpyHostToDevice, stream),
          "mask upload");
  RC_CUDA(launch_prepare_exemplar(d_rgb.get<float>(), static_cast<int>(npix), mean[0], mean[1], mean[2],
                                  d_ex4.get<float4>(), d_exb.get<std::uint32_t>(), tc && !half, stream),
          "exemplar preparation");
  if (half)
    RC_CUDA(launch_prepare_half(d_rgb.get<float>(), static_cast<int>(npix), mean[0], mean[1], mean[2],
                                d_exh0.get<std::uint32_t>(), d_exh1.get<std::uint32_t>(), stream),
            "exemplar preparation (FP16)");
  if (tc)
    RC_CUDA(launch_prepare_candidates(d_ex4.get<float4>(), ew, eh, patch, mean[0], mean[1], mean[2],
                                      d_cand.get<float4>(), stream),
            "candidate preparation");
  RC_TRY(wait(stop));
  ready = true;
  return {};
}

Status Context::Impl::search(const SearchDesc& d, Match* matches, const std::stop_token& stop) {
  if (!ready) return invalid("nearest_neighbours before begin_level");
  const std::size_t ns = d.count;
  if (ns == 0) return {};
  if (!d.sites || !d.windows || !d.previous || !d.counts || !matches)
    return invalid("search buffers must not be null");
  if (ns > static_cast<std::size_t>(1) << 30) return invalid("too many sites");
  const int r = patch / 2;
  const std::int32_t npix = ew * eh;
  for (std::size_t i = 0; i < ns; ++i) {
    const Site& s = d.sites[i];
    const Window& w = d.windows[i];
    if (s.x0 < -r || s.x1 > r || s.y0 < -r || s.y1 > r || s.x0 > s.x1 || s.y0 > s.y1 || s.x + s.x0 < 0 ||
        s.x + s.x1 >= d.output.width || s.y + s.y0 < 0 || s.y + s.y1 >= d.output.height || w.x0 > w.x1 ||
        w.y0 > w.y1 || w.x0 + s.x0 < 0 || w.x1 + s.x1 >= ew || w.y0 + s.y0 < 0 || w.y1 + s.y1 >= eh ||
        d.previous[i] >= npix)
      return invalid("site " + std::to_string(i) + " or its window does not fit the images");
  }
  RC_TRY(sync_output(d.output));

  const std::size_t count_bytes = static_cast<std::size_t>(npix) * 4;
  RC_TRY(host(h_counts, count_bytes));
  RC_TRY(dev(d_counts, count_bytes));
  std::memcpy(h_counts.get<std::int32_t>(), d.counts, count_bytes);
  RC_CUDA(cudaMemcpyAsync(d_counts.get<std::int32_t>(), h_counts.get<std::int32_t>(), count_bytes,
                          cudaMemcpyHostToDevice, stream),
          "count upload");

  // Route every site: interior sites to the tensor cores, border sites (partial patches) and
  // windows with nothing valid in them (every candidate then counts) to the exact kernel.
  RC_TRY(host(h_queries, ns * sizeof(Query)));
  Query* hq = h_queries.get<Query>();
  tc_ids.clear();
  simt_ids.clear();
  double flops = 0.0;
  for (std::size_t i = 0; i < ns; ++i) {
    Query q;
    q.site = d.sites[i];
    q.win = d.windows[i];
    const std::int32_t prev = d.previous[i];
    const bool prev_in = prev >= 0 && prev % ew >= q.win.x0 && prev % ew <= q.win.x1 &&
                         prev / ew >= q.win.y0 && prev / ew <= q.win.y1;
    q.prev = prev_in ? prev : -1;              // a previous match outside the window plays no part
    q.any = !prev_in && valid_in(q.win) == 0;  // the table lookups (cache misses) only when needed
    std::memcpy(hq + i, &q, sizeof(Query));
    const bool full = q.site.x0 == -r && q.site.x1 == r && q.site.y0 == -r && q.site.y1 == r;
    (tc && full && !q.any ? tc_ids : simt_ids).push_back(static_cast<std::int32_t>(i));
    const double pixels = static_cast<double>(q.site.x1 - q.site.x0 + 1) * (q.site.y1 - q.site.y0 + 1);
    flops += 2.0 * (q.win.x1 - q.win.x0 + 1.0) * (q.win.y1 - q.win.y0 + 1.0) * 3.0 * pixels;
  }

  if (stop.stop_requested()) return {StatusCode::cancelled, "cancelled"};

  // Tensor-core tiles of 128 sites whose windows are close, and each tile's union window. (Even
  // the sparse union of a refinement level's local windows is ranked faster by the tensor cores
  // than the exact kernel searches the windows themselves: its bit-exact arithmetic runs at about
  // 1/200 of their rate; see cuda/DESIGN.md.)
  const int tiles = static_cast<int>((tc_ids.size() + kTileM - 1) / kTileM);
  const int slots = tiles * kTileM;
  int splits = 1;
  if (tiles > 0) {
    order.clear();
    for (std::int32_t i : tc_ids) order.emplace_back(morton(hq[i].win.x0, hq[i].win.y0), i);
    std::sort(order.begin(), order.end());
    RC_TRY(host(h_slot_query, static_cast<std::size_t>(slots) * 4));
    RC_TRY(host(h_bbox, static_cast<std::size_t>(tiles) * sizeof(int4)));
    std::int32_t* sq = h_slot_query.get<std::int32_t>();
    int4* bb = h_bbox.get<int4>();
    int max_items = 1;
    for (int t = 0; t < tiles; ++t) {
      int4 b = make_int4(1 << 30, 1 << 30, -1, -1);
      for (int k = 0; k < kTileM; ++k) {
        const std::size_t j = static_cast<std::size_t>(t) * kTileM + k;
        if (j >= order.size()) {
          sq[j] = -1;
          continue;
        }
        const std::int32_t i = order[j].second;
        sq[j] = i;
        const Window& w = hq[i].win;
        b.x = std::min(b.x, w.x0);
        b.y = std::min(b.y, w.y0);
        b.z = std::max(b.z, w.x1);
        b.w = std::max(b.w, w.y1);
      }
      bb[t] = b;
      max_items = std::max(max_items, (b.w - b.y + 1) * ((b.z - b.x + kTileN) / kTileN));
    }
    splits = choose_splits(tiles, max_items);
  }

  // Exact-kernel blocks: bands of window rows of at least 8192 candidates each, and at most
  // about 16k bands in all (the list is uploaded every call).
  items.clear();
  double simt_candidates = 0.0;
  for (std::int32_t i : simt_ids)
    simt_candidates += (hq[i].win.x1 - hq[i].win.x0 + 1.0) * (hq[i].win.y1 - hq[i].win.y0 + 1.0);
  const double band = std::max(8192.0, std::ceil(simt_candidates / 16384.0));
  for (std::int32_t i : simt_ids) {
    const Window& w = hq[i].win;
    const int rows = static_cast<int>(std::clamp(band / (w.x1 - w.x0 + 1), 1.0, 1e9));
    for (int y = w.y0; y <= w.y1; y += rows)
      items.push_back(make_int4(i, y, std::min(y + rows - 1, w.y1), 0));
  }

  RC_TRY(dev(d_queries, ns * sizeof(Query)));
  RC_TRY(dev(d_best, ns * 8));
  RC_TRY(dev(d_match, ns * sizeof(Match)));
  RC_TRY(host(h_match, ns * sizeof(Match)));
  if (!items.empty()) {
    RC_TRY(host(h_items, items.size() * sizeof(int4)));
    RC_TRY(dev(d_items, items.size() * sizeof(int4)));
    std::memcpy(h_items.get<int4>(), items.data(), items.size() * sizeof(int4));
  }
  const int ka = tc_ka(patch, half);
  if (tiles > 0) {
    RC_TRY(dev(d_slot_query, static_cast<std::size_t>(slots) * 4));
    RC_TRY(dev(d_bbox, static_cast<std::size_t>(tiles) * sizeof(int4)));
    RC_TRY(dev(d_feat, static_cast<std::size_t>(slots) * ka * 4));
    RC_TRY(dev(d_na, static_cast<std::size_t>(slots) * 4));
    RC_TRY(dev(d_slot_win, static_cast<std::size_t>(slots) * sizeof(int4)));
    RC_TRY(dev(d_part, static_cast<std::size_t>(tiles) * splits * kTileM * kTopK * sizeof(TopEntry)));
  }
  RC_CUDA(cudaMemcpyAsync(d_queries.get<Query>(), hq, ns * sizeof(Query), cudaMemcpyHostToDevice, stream),
          "site upload");
  if (!items.empty())
    RC_CUDA(cudaMemcpyAsync(d_items.get<int4>(), h_items.get<int4>(), items.size() * sizeof(int4),
                            cudaMemcpyHostToDevice, stream),
            "work upload");
  if (tiles > 0) {
    RC_CUDA(cudaMemcpyAsync(d_slot_query.get<std::int32_t>(), h_slot_query.get<std::int32_t>(),
                            static_cast<std::size_t>(slots) * 4, cudaMemcpyHostToDevice, stream),
            "tile upload");
    RC_CUDA(cudaMemcpyAsync(d_bbox.get<int4>(), h_bbox.get<int4>(),
                            static_cast<std::size_t>(tiles) * sizeof(int4), cudaMemcpyHostToDevice, stream),
            "tile upload");
  }
  RC_CUDA(cudaMemsetAsync(d_best.get<unsigned long long>(), 0xff, ns * 8, stream), "result reset");
  if (stop.stop_requested()) return {StatusCode::cancelled, "cancelled"};  // before the long part

  const LevelData lv = level_data();
  SearchData sd;
  sd.queries = d_queries.get<Query>();
  sd.counts = d_counts.get<std::int32_t>();
  sd.out = d_out.get<float>();
  sd.ow = ow;
  sd.oh = oh;
  sd.omega = d.omega;
  sd.beta = d.beta;
  sd.best = d_best.get<unsigned long long>();
  sd.stop = stop_dev;

  RC_CUDA(cudaEventRecord(ev0, stream), "event");
  if (tiles > 0) {
    RC_CUDA(
        launch_query_features(lv, sd, d_slot_query.get<std::int32_t>(), slots, half,
                              d_feat.get<std::uint32_t>(), d_na.get<float>(), d_slot_win.get<int4>(), stream),
        "query features");
    RC_CUDA(
        launch_tc_search(lv, sd, half, d_feat.get<std::uint32_t>(), d_na.get<float>(), d_slot_win.get<int4>(),
                         d_bbox.get<int4>(), tiles, splits, d_part.get<TopEntry>(), stream),
        "tensor-core search");
    RC_CUDA(launch_rerank(lv, sd, d_slot_query.get<std::int32_t>(), slots, d_part.get<TopEntry>(), splits,
                          stream),
            "re-rank");
  }
  RC_CUDA(launch_simt_search(lv, sd, d_items.get<int4>(), static_cast<int>(items.size()), stream),
          "exact search");
  RC_CUDA(
      launch_finalize(d_best.get<unsigned long long>(), d_match.get<Match>(), static_cast<int>(ns), stream),
      "finalize");
  RC_CUDA(cudaEventRecord(ev1, stream), "event");
  RC_CUDA(cudaMemcpyAsync(h_match.get<Match>(), d_match.get<Match>(), ns * sizeof(Match),
                          cudaMemcpyDeviceToHost, stream),
          "match download");
  RC_TRY(wait(stop));
  float gpu_ms = 0.0f;
  if (cudaEventElapsedTime(&gpu_ms, ev0, ev1) == cudaSuccess) stats.search_gpu_ms += gpu_ms;
  cudaGetLastError();
  stats.search_flops += flops;
  stats.sites_tensor += static_cast<std::int64_t>(tc_ids.size());
  stats.sites_simt += static_cast<std::int64_t>(simt_ids.size());
  ++stats.calls;

  const Match* hm = h_match.get<Match>();
  for (std::size_t i = 0; i < ns; ++i)
    if (hm[i].index < 0 || hm[i].index >= npix)
      return {StatusCode::cuda_error, "no match found for site " + std::to_string(i)};
  std::memcpy(static_cast<void*>(matches), hm, ns * sizeof(Match));
  return {};
}

Status Context::Impl::vote(const VoteDesc& d, const std::stop_token& stop) {
  if (!ready) return invalid("vote before begin_level");
  const RgbView out{d.output.data, d.output.width, d.output.height, d.output.stride};
  if (!d.mask.data || d.mask.width != out.width || d.mask.height != out.height ||
      d.mask.stride < static_cast<std::size_t>(out.width) || d.spacing < 1 || d.grid_width <= 0 ||
      d.grid_height <= 0 || !d.site_grid || (d.count > 0 && (!d.sites || !d.matches || !d.weights)))
    return invalid("vote buffers disagree in size");
  const int r = patch / 2;
  const std::size_t ns = d.count;
  for (std::size_t i = 0; i < ns; ++i) {
    const Site& s = d.sites[i];
    const std::int32_t q = d.matches[i].index;
    if (q < 0 || q >= ew * eh || q % ew + s.x0 < 0 || q % ew + s.x1 >= ew || q / ew + s.y0 < 0 ||
        q / ew + s.y1 >= eh || s.x0 < -r || s.x1 > r || s.y0 < -r || s.y1 > r)
      return invalid("vote: match of site " + std::to_string(i) + " does not fit the exemplar");
  }
  const std::size_t cells = static_cast<std::size_t>(d.grid_width) * d.grid_height;
  for (std::size_t c = 0; c < cells; ++c)
    if (d.site_grid[c] >= static_cast<std::int32_t>(ns))
      return invalid("vote: site grid names a missing site");
  RC_TRY(sync_output(out));

  const std::size_t npix = static_cast<std::size_t>(out.width) * out.height;
  RC_TRY(host(h_vsites, std::max<std::size_t>(ns, 1) * sizeof(VoteSite)));
  RC_TRY(host(h_grid, cells * 4));
  RC_TRY(host(h_mask, npix));
  RC_TRY(dev(d_vsites, std::max<std::size_t>(ns, 1) * sizeof(VoteSite)));
  RC_TRY(dev(d_grid, cells * 4));
  RC_TRY(dev(d_mask, npix));
  VoteSite* vs = h_vsites.get<VoteSite>();
  for (std::size_t i = 0; i < ns; ++i)
    vs[i] = VoteSite{d.sites[i].x,  d.sites[i].y,  d.matches[i].index, d.weights[i],
                     d.sites[i].x0, d.sites[i].x1, d.sites[i].y0,      d.sites[i].y1};
  std::memcpy(h_grid.get<std::int32_t>(), d.site_grid, cells * 4);
  std::uint8_t* hm = h_mask.get<std::uint8_t>();
  for (int y = 0; y < out.height; ++y)
    std::memcpy(hm + static_cast<std::size_t>(y) * out.width, d.mask.data + y * d.mask.stride, out.width);
  RC_CUDA(
      cudaMemcpyAsync(d_vsites.get<VoteSite>(), vs, ns * sizeof(VoteSite), cudaMemcpyHostToDevice, stream),
      "vote upload");
  RC_CUDA(cudaMemcpyAsync(d_grid.get<std::int32_t>(), h_grid.get<std::int32_t>(), cells * 4,
                          cudaMemcpyHostToDevice, stream),
          "vote upload");
  RC_CUDA(cudaMemcpyAsync(d_mask.get<std::uint8_t>(), hm, npix, cudaMemcpyHostToDevice, stream),
          "vote upload");
  RC_CUDA(launch_vote(d_ex4.get<float4>(), ew, r, d_out.get<float>(), out.width, out.height,
                      d_mask.get<std::uint8_t>(), d_vsites.get<VoteSite>(), d_grid.get<std::int32_t>(),
                      d.grid_width, d.grid_height, d.spacing, stream),
          "vote");
  // The result comes back into the pinned mirror asynchronously; one host copy hands it over.
  const std::size_t row = static_cast<std::size_t>(out.width) * 12;
  RC_CUDA(cudaMemcpyAsync(h_out.get<std::byte>(), d_out.get<std::byte>(), row * out.height,
                          cudaMemcpyDeviceToHost, stream),
          "output download");
  Status s = wait(stop);
  if (!s.ok()) {
    mirror = false;  // the device copy may be half-written
    return s;
  }
  const std::byte* m = h_out.get<std::byte>();
  for (int y = 0; y < out.height; ++y)
    std::memcpy(reinterpret_cast<std::byte*>(d.output.data) + y * d.output.stride, m + y * row, row);
  return {};
}

// ---- Context -------------------------------------------------------------------------------

Context::Context(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
Context::~Context() = default;

Status Context::create(const ContextOptions& options, std::unique_ptr<Context>& out) {
  out.reset();
  int count = 0;
  cudaError_t e = cudaGetDeviceCount(&count);
  if (e != cudaSuccess) {
    Status s = cuda_status(e, "cudaGetDeviceCount");
    s.code = StatusCode::no_device;
    return s;
  }
  if (count == 0) return {StatusCode::no_device, "no CUDA device found"};
  if (options.device < 0 || options.device >= count)
    return invalid("CUDA device " + std::to_string(options.device) + " does not exist");
  auto impl = std::make_unique<Impl>();
  impl->options = options;
  RC_TRY(impl->use_device());
  cudaDeviceProp prop{};
  RC_CUDA(cudaGetDeviceProperties(&prop, options.device), "cudaGetDeviceProperties");
  impl->name = prop.name;
  impl->cc_major = prop.major;
  impl->cc_minor = prop.minor;
  if (prop.major * 10 + prop.minor < 75)
    return {StatusCode::no_device, impl->name + " has compute capability " + std::to_string(prop.major) +
                                       "." + std::to_string(prop.minor) + "; this build needs 7.5 or newer"};
  impl->sms = std::max(1, prop.multiProcessorCount);
  impl->smem_optin = prop.sharedMemPerBlockOptin;
  int pools = 0;
  impl->pools.async =
      cudaDeviceGetAttribute(&pools, cudaDevAttrMemoryPoolsSupported, options.device) == cudaSuccess &&
      pools != 0;
  cudaGetLastError();
  impl->pools.limit = options.memory_limit;
  if (options.stream) {
    impl->stream = reinterpret_cast<cudaStream_t>(options.stream);
  } else {
    RC_CUDA(cudaStreamCreateWithFlags(&impl->stream, cudaStreamNonBlocking), "cudaStreamCreate");
    impl->own_stream = true;
  }
  RC_CUDA(cudaEventCreate(&impl->ev0), "cudaEventCreate");
  RC_CUDA(cudaEventCreate(&impl->ev1), "cudaEventCreate");
  // The stop flag: mapped host memory the kernels read; without it they simply run to the end.
  int* flag = nullptr;
  if (cudaHostAlloc(reinterpret_cast<void**>(&flag), sizeof(int), cudaHostAllocMapped) == cudaSuccess) {
    *flag = 0;
    int* dflag = nullptr;
    if (cudaHostGetDevicePointer(reinterpret_cast<void**>(&dflag), flag, 0) == cudaSuccess) {
      impl->stop_host = flag;
      impl->stop_dev = dflag;
    } else {
      cudaFreeHost(flag);
    }
  }
  cudaGetLastError();
  if (!impl->stop_dev) {
    RC_TRY(impl->zero_flag.reserve(sizeof(int), impl->stream, impl->pools));
    RC_CUDA(cudaMemsetAsync(impl->zero_flag.get<int>(), 0, sizeof(int), impl->stream), "flag reset");
    impl->stop_dev = impl->zero_flag.get<int>();
  }
  impl->tc_built = tc_compiled_for(prop.major, prop.minor);
  out.reset(new Context(std::move(impl)));
  return {};
}

Status Context::begin_level(const LevelDesc& level, std::stop_token stop) {
  const auto t0 = Clock::now();
  RC_TRY(impl_->use_device());
  Status s = impl_->begin_level(level, stop);
  impl_->stats.level_wall_ms += ms_since(t0);
  return s;
}

Status Context::nearest_neighbours(const SearchDesc& search, Match* matches, std::stop_token stop) {
  const auto t0 = Clock::now();
  RC_TRY(impl_->use_device());
  Status s = impl_->search(search, matches, stop);
  impl_->stats.search_wall_ms += ms_since(t0);
  return s;
}

Status Context::vote(const VoteDesc& vote, std::stop_token stop) {
  const auto t0 = Clock::now();
  RC_TRY(impl_->use_device());
  Status s = impl_->vote(vote, stop);
  impl_->stats.vote_wall_ms += ms_since(t0);
  return s;
}

void Context::release() {
  if (impl_->use_device().ok()) impl_->release_all();
}

bool Context::tensor_path(int patch_size, std::string* why_not) const {
  bool half = false;
  return impl_->tensor_path(patch_size, half, why_not);
}
const char* Context::path_name() const {
  return !impl_->tc ? "exact_simt" : impl_->half ? "tensor_f16" : "tensor_tf32";
}
const std::string& Context::device_name() const {
  return impl_->name;
}
const Stats& Context::stats() const {
  return impl_->stats;
}
void Context::reset_stats() {
  impl_->stats = {};
}

}  // namespace retarget_cuda
