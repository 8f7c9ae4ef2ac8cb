// The pipeline: stage results cached by what they depend on (the table in pipeline_stages.hpp),
// computed in order on demand.
#include "retarget/pipeline.hpp"

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <future>
#include <opencv2/imgproc.hpp>

#include "components.hpp"
#include "cv_bridge.hpp"
#include "image_resizing.hpp"
#include "object_labels.hpp"
#include "retarget/error.hpp"
#include "retarget/similarity.hpp"

namespace retarget {
namespace {

constexpr std::array<const char*, kStageCount> kStageNames = {
    "texture", "tmask", "significance", "smoothing", "plan", "replay", "synthesis", "merge"};

bool same_image(const Image& a, const Image& b) {
  // Empty images have no buffer (data() is null), and memcmp must not be given null even for 0 bytes.
  return a.width() == b.width() && a.height() == b.height() && a.channels() == b.channels() &&
         a.type() == b.type() &&
         (a.size_bytes() == 0 || std::memcmp(a.data(), b.data(), a.size_bytes()) == 0);
}

bool is_t_tool(const Stroke& s) {
  return s.tool == StrokeTool::tmask_add || s.tool == StrokeTool::tmask_remove;
}

// The strokes of one family (T tools or significance tools), in order.
bool same_strokes(const std::vector<Stroke>& a, const std::vector<Stroke>& b, bool t_family) {
  std::vector<const Stroke*> fa, fb;
  for (const auto& s : a)
    if (is_t_tool(s) == t_family) fa.push_back(&s);
  for (const auto& s : b)
    if (is_t_tool(s) == t_family) fb.push_back(&s);
  if (fa.size() != fb.size()) return false;
  for (std::size_t i = 0; i < fa.size(); ++i)
    if (*fa[i] != *fb[i]) return false;
  return true;
}

void check_mask(const Image& m, const Photo& photo, const char* what) {
  if (m.empty()) return;
  if (m.width() != photo.pixels.width() || m.height() != photo.pixels.height())
    throw Error(ErrorKind::bad_input, std::string(what) + " is " + std::to_string(m.width()) + "x" +
                                          std::to_string(m.height()) + ", the photo is " +
                                          std::to_string(photo.pixels.width()) + "x" +
                                          std::to_string(photo.pixels.height()));
  if (m.channels() != 1 || m.type() != SampleType::u8)
    throw Error(ErrorKind::bad_input, std::string(what) + " must be a 1-channel 8-bit mask");
}

// Sets `value` wherever `mask` is non-zero.
void paint_where(Image& target, const Image& mask, float value) {
  if (mask.empty()) return;
  for (int y = 0; y < target.height(); ++y) {
    const std::uint8_t* m = mask.row<std::uint8_t>(y);
    for (int x = 0; x < target.width(); ++x) {
      if (!m[x]) continue;
      if (target.type() == SampleType::u8)
        target.row<std::uint8_t>(y)[x] = static_cast<std::uint8_t>(value);
      else
        target.row<float>(y)[x] = value;
    }
  }
}

// A given mask as 0/255: any non-zero value is texture.
Image binary(const Image& mask) {
  Image out = mask;
  for (int y = 0; y < out.height(); ++y)
    for (int x = 0; x < out.width(); ++x) out.row<std::uint8_t>(y)[x] = out.row<std::uint8_t>(y)[x] ? 255 : 0;
  return out;
}

// The bounding box [x0, x1) x [y0, y1) of a connected part of a mask.
struct Piece {
  int x0, x1, y0, y1;
};

// Length covered by the union of spans.
int covered(std::vector<std::pair<int, int>> spans) {
  std::sort(spans.begin(), spans.end());
  int total = 0, end = -1;
  for (auto [a, b] : spans) {
    if (b <= end) continue;
    total += b - std::max(a, end);
    end = b;
  }
  return total;
}

// Whether rigid pieces fit a target: the columns (rows) they occupy must not exceed the target
// width (height); for a crop, their whole extent must. With `rest` > 0, the other columns (rows)
// must keep at least that share of their length too, when they shrink: kept columns beside
// columns squeezed to a tenth show as a kink wherever a shore or a body runs across both.
bool pieces_fit(const std::vector<Piece>& pieces, Method m, int w, int h, int tw, int th, double rest = 0.0) {
  if (pieces.empty()) return true;
  std::vector<std::pair<int, int>> cols, rows;
  int x0 = w, x1 = 0, y0 = h, y1 = 0;
  for (const Piece& p : pieces) {
    cols.push_back({p.x0, p.x1});
    rows.push_back({p.y0, p.y1});
    x0 = std::min(x0, p.x0), x1 = std::max(x1, p.x1), y0 = std::min(y0, p.y0), y1 = std::max(y1, p.y1);
  }
  if (m == Method::crop) return x1 - x0 <= tw && y1 - y0 <= th;
  const auto fits = [rest](int used, int length, int target) {
    return target >= length ||
           (used <= target && used < length && target - used >= rest * static_cast<double>(length - used));
  };
  return fits(covered(cols), w, tw) && fits(covered(rows), h, th);
}

// The connected parts of a 0/255 mask as pieces, grown by the pixel that rigid_regions adds.
std::vector<Piece> pieces_of(const cv::Mat& mask) {
  cv::Mat labels, stats, centroids;
  const int n = cv::connectedComponentsWithStats(mask, labels, stats, centroids, 8, CV_32S);
  std::vector<Piece> pieces;
  for (int i = 1; i < n; ++i) {
    const int x = stats.at<int>(i, cv::CC_STAT_LEFT), y = stats.at<int>(i, cv::CC_STAT_TOP);
    pieces.push_back({std::max(0, x - 1), std::min(mask.cols, x + stats.at<int>(i, cv::CC_STAT_WIDTH) + 1),
                      std::max(0, y - 1), std::min(mask.rows, y + stats.at<int>(i, cv::CC_STAT_HEIGHT) + 1)});
  }
  return pieces;
}

// Objects are kept rigid only while the rest of the photo keeps at least this share of its width
// (height) when it shrinks; protected pixels need only fit.
constexpr double kObjectsLeaveRest = 0.3;
// In the rows of a salient object too large to keep (its columns when the height shrinks), beside
// it or on it, the rest must keep this share: what is kept rigid there pushes the squeeze onto
// that subject (a motorbike's wheels kept whole crush its rider).
constexpr double kBesideSubjectRest = 0.4;

// What the plan keeps rigid: every protected pixel (significance exactly 1), which must fit, and
// as many of the objects as fit with them, the most salient first (beside a subject too large to
// keep, fewer); an object too large to keep gives way to the parts found on it. `whole` receives the
// protected pixels and every object: what no seam or crop may cut; `droppable` the objects that
// are not salient (and their parts): the crop may leave them out whole.
Image rigid_pieces(const Image& significance, const Image& object_labels, const std::vector<float>& strength,
                   const Image& part_labels, const std::vector<int>& part_object,
                   const std::vector<float>& part_strength, float salient_strength, Method m, int tw, int th,
                   Image& whole, Image& droppable) {
  const int w = significance.width(), h = significance.height();
  Image rigid(w, h, 1, SampleType::u8);
  cv::Mat r = detail::as_mat(rigid);
  r.setTo(255, detail::as_mat(significance) >= 1.0f);
  std::vector<Piece> pieces = pieces_of(r);
  if (!pieces_fit(pieces, m, w, h, tw, th))
    throw Error(ErrorKind::usage, "the protected pixels do not fit in " + std::to_string(tw) + "x" +
                                      std::to_string(th) +
                                      " without being cut or squeezed: protect less of the photo");
  whole = rigid;
  droppable = Image();
  if (object_labels.empty() || strength.empty() || m == Method::scale) return rigid;
  droppable = Image(w, h, 1, SampleType::u8);
  cv::Mat wm = detail::as_mat(whole), dm = detail::as_mat(droppable);
  // Each object is looked at inside its bounding box, grown by the pixel pieces_of adds: one scan
  // of the labels instead of one per object.
  const std::vector<cv::Rect> boxes = detail::label_boxes(detail::as_mat(object_labels), strength.size());
  // The salient objects first, the most salient first; then, so that as many as can be are kept,
  // the others by the share of the shrinking axes they take, the narrowest first.
  const auto share_taken = [&](int i) {
    const cv::Rect& b = boxes[static_cast<std::size_t>(i)];
    return (tw < w ? static_cast<double>(b.width) / w : 0.0) +
           (th < h ? static_cast<double>(b.height) / h : 0.0);
  };
  std::vector<int> order(strength.size());
  for (std::size_t i = 0; i < order.size(); ++i) order[i] = static_cast<int>(i);
  std::stable_sort(order.begin(), order.end(), [&](int a, int b) {
    const bool sa = strength[a] >= salient_strength, sb = strength[b] >= salient_strength;
    if (sa != sb) return sa;
    if (sa) return strength[a] > strength[b];
    return share_taken(a) < share_taken(b);
  });
  const std::vector<cv::Rect> part_boxes =
      part_labels.empty() ? std::vector<cv::Rect>()
                          : detail::label_boxes(detail::as_mat(part_labels), part_object.size());
  const cv::Mat labels = detail::as_mat(object_labels);
  std::vector<cv::Rect> subjects_let_go;
  const auto beside_a_subject = [&](const cv::Rect& box) {
    for (const cv::Rect& s : subjects_let_go)
      if ((tw < w && box.y < s.br().y && s.y < box.br().y) ||
          (th < h && box.x < s.br().x && s.x < box.br().x))
        return true;
    return false;
  };
  // Keeps `object` (a mask of the photo's `box`) rigid when it fits beside what is kept already.
  const auto keep_if_fits = [&](const cv::Rect& box, const cv::Mat& object) {
    std::vector<Piece> with = pieces;
    for (Piece p : pieces_of(object))
      with.push_back({p.x0 + box.x, p.x1 + box.x, p.y0 + box.y, p.y1 + box.y});
    const double rest = beside_a_subject(box) ? kBesideSubjectRest : kObjectsLeaveRest;
    if (!pieces_fit(with, m, w, h, tw, th, rest)) return false;
    pieces = std::move(with);
    r(box).setTo(255, object);
    return true;
  };
  std::vector<bool> let_go(strength.size() + 1, false);
  for (int i : order) {
    const cv::Rect& b = boxes[static_cast<std::size_t>(i)];
    if (b.empty()) continue;
    const cv::Rect box = detail::grown_box(b, 1, labels.size());
    const cv::Mat object = labels(box) == i + 1;
    wm(box).setTo(255, object);
    if (strength[i] < salient_strength) dm(box).setTo(255, object);
    const bool kept = keep_if_fits(box, object);
    let_go[static_cast<std::size_t>(i) + 1] = !kept;
    if (!kept && strength[i] >= salient_strength) subjects_let_go.push_back(b);
  }
  // What was found on an object too large to keep is kept in its place, after every object that
  // fits, the strongest first.
  std::vector<int> parts;
  for (std::size_t k = 0; k < part_boxes.size(); ++k) {
    const int on = part_object[k];
    if (on > 0 && static_cast<std::size_t>(on) < let_go.size() && let_go[on] && !part_boxes[k].empty())
      parts.push_back(static_cast<int>(k));
  }
  std::stable_sort(parts.begin(), parts.end(),
                   [&](int a, int c) { return part_strength[a] > part_strength[c]; });
  const cv::Mat part_mat = detail::as_mat(part_labels);
  for (int k : parts) {
    const cv::Rect box = detail::grown_box(part_boxes[k], 1, part_mat.size());
    const cv::Mat part = part_mat(box) == k + 1;
    if (keep_if_fits(box, part) && strength[static_cast<std::size_t>(part_object[k]) - 1] < salient_strength)
      dm(box).setTo(255, part);
  }
  return rigid;
}

// Strengths below min_saliency mark the objects that are not salient (rigid_pieces places them
// after the salient ones, narrowest first); among the parts of an object they order thin
// structures before distinct objects, the most distinct first.
void add_distinct_objects(const Image& map, const PipelineOptions& options, Image& labels,
                          std::vector<float>& strength, detail::ObjectParts& parts) {
  Image found;
  std::vector<float> relative;
  distinct_objects(map, options.distinct_objects, &relative, &found);
  for (float& r : relative) r *= options.objects.min_saliency * 0.999f;
  detail::join_objects(found, relative, labels, strength, &parts);
  // An object's cores are kept when the object is too large to be; each is placed before any
  // earlier part it lies in (a little stronger than its object, still below the salient ones).
  std::vector<int> core_object;
  const Image cores = distinct_cores(map, found, options.distinct_objects, &core_object);
  std::vector<float> core_strength;
  for (int k : core_object) core_strength.push_back(relative[static_cast<std::size_t>(k) - 1] * 1.0005f);
  detail::add_parts(cores, core_strength, labels, parts);
}

void add_thin_structures(const Image& photo, const Image& tmask, const PipelineOptions& options,
                         Image& labels, std::vector<float>& strength, detail::ObjectParts& parts) {
  Image found;
  std::vector<float> relative;
  thin_structures(photo, tmask, options.thin_structures, &relative, &found);
  for (float& r : relative) r = options.objects.min_saliency * (0.999f + 0.0009f * r);
  detail::join_objects(found, relative, labels, strength, &parts);
}

std::shared_ptr<const Image> share(Image img) {
  return std::make_shared<const Image>(std::move(img));
}

// The plan's result and the synthesis, each by its coherence with the photo, on two threads.
struct Coherences {
  Coherence plan, synthesis;
};
Coherences coherences(const Image& photo, const Image& plan, const Image& synthesis) {
  auto of_plan = std::async(std::launch::async, [&] { return coherence(photo, plan); });
  const Coherence of_synthesis = coherence(photo, synthesis);
  return {of_plan.get(), of_synthesis};
}

// The synthesis works in RGB f32; bring its output back to the photo's channels and sample type,
// carrying the replayed alpha over.
Image to_photo_layout(const Image& rgb, const Image& initial) {
  const int c = initial.channels();
  Image out(rgb.width(), rgb.height(), c, SampleType::f32);
  for (int y = 0; y < rgb.height(); ++y) {
    const float* s = rgb.row<float>(y);
    float* d = out.row<float>(y);
    for (int x = 0; x < rgb.width(); ++x) {
      if (c <= 2) {
        d[c * x] = (s[3 * x] + s[3 * x + 1] + s[3 * x + 2]) / 3.0f;
      } else {
        for (int k = 0; k < 3; ++k) d[c * x + k] = s[3 * x + k];
      }
    }
  }
  if (c == 2 || c == 4) {
    const Image a = convert(initial, SampleType::f32);
    for (int y = 0; y < rgb.height(); ++y)
      for (int x = 0; x < rgb.width(); ++x) out.row<float>(y)[c * x + c - 1] = a.row<float>(y)[c * x + c - 1];
  }
  return convert(out, initial.type());
}

}  // namespace

const char* to_string(Stage s) {
  return kStageNames[static_cast<int>(s)];
}

const char* to_string(ResizeMethod m) {
  switch (m) {
    case ResizeMethod::scale: return "scale";
    case ResizeMethod::crop: return "crop";
    case ResizeMethod::seam: return "seam";
    case ResizeMethod::multiop: return "multiop";
    case ResizeMethod::synthesis: return "synthesis";
  }
  return "synthesis";
}

const char* to_string(BackendChoice b) {
  switch (b) {
    case BackendChoice::automatic: return "auto";
    case BackendChoice::cpu: return "cpu";
    case BackendChoice::cuda: return "cuda";
  }
  return "auto";
}

ResizeMethod parse_resize_method(const std::string& name) {
  for (ResizeMethod m : {ResizeMethod::scale, ResizeMethod::crop, ResizeMethod::seam, ResizeMethod::multiop,
                         ResizeMethod::synthesis})
    if (name == to_string(m)) return m;
  throw Error(ErrorKind::usage,
              "method \"" + name + "\" is not one of scale, crop, seam, multiop, synthesis");
}

BackendChoice parse_backend(const std::string& name) {
  for (BackendChoice b : {BackendChoice::automatic, BackendChoice::cpu, BackendChoice::cuda})
    if (name == to_string(b)) return b;
  throw Error(ErrorKind::usage, "backend \"" + name + "\" is not one of auto, cpu, cuda");
}

BackendFactory cpu_only_backends() {
  return [](BackendChoice choice, std::string& note) -> std::unique_ptr<SynthesisBackend> {
    if (choice == BackendChoice::cuda)
      throw Error(ErrorKind::usage, "the CUDA backend is not available in this build");
    note.clear();
    return make_cpu_backend();
  };
}

Pipeline::Pipeline(Photo photo, BackendFactory backends)
    : photo_(std::move(photo)), backends_(std::move(backends)) {
  if (photo_.pixels.empty()) throw Error(ErrorKind::usage, "the pipeline needs a photo");
  photo_f32_ = share(convert(photo_.pixels, SampleType::f32));
}

int Pipeline::target_width() const {
  return target_width_ > 0 ? target_width_ : photo_.pixels.width();
}
int Pipeline::target_height() const {
  return target_height_ > 0 ? target_height_ : photo_.pixels.height();
}

void Pipeline::invalidate(StageInput input) {
  const unsigned stale = invalidated_by(input);
  for (int i = 0; i < kStageCount; ++i)
    if (in_bit_set(stale, static_cast<Stage>(i))) stats_[i].valid = false;
}

void Pipeline::set_target(int width, int height) {
  if (width == target_width_ && height == target_height_) return;
  target_width_ = width;
  target_height_ = height;
  invalidate(StageInput::target_size);
}

void Pipeline::set_method(ResizeMethod method) {
  if (method == method_) return;
  // Scaling runs no analysis (its significance holds the protected pixels only): switching to or
  // from it changes what the significance stage computes.
  const bool analysis_changes = (method == ResizeMethod::scale) != (method_ == ResizeMethod::scale);
  method_ = method;
  invalidate(StageInput::method);
  if (analysis_changes) invalidate(StageInput::analysis);
}

void Pipeline::set_backend(BackendChoice backend) {
  if (backend == backend_) return;
  backend_ = backend;
  drop_pending_backend();
  backend_instance_.reset();
  invalidate(StageInput::backend);
}

void Pipeline::start_backend() {
  if (backend_instance_ || backend_pending_.valid()) return;
  backend_pending_ = std::async(std::launch::async, [factory = backends_, choice = backend_] {
    MadeBackend made;
    made.backend = factory(choice, made.note);
    return made;
  });
}

void Pipeline::drop_pending_backend() noexcept {
  if (!backend_pending_.valid()) return;
  try {
    backend_pending_.get();
  } catch (...) {  // the error would have been reported by the synthesis that no longer runs
  }
}

SynthesisBackend& Pipeline::backend_instance() {
  if (!backend_instance_) {
    start_backend();
    MadeBackend made = backend_pending_.get();  // rethrows the factory's error
    backend_note_ = std::move(made.note);
    backend_instance_ = std::move(made.backend);
    if (!backend_instance_) throw Error(ErrorKind::internal, "the backend factory returned no backend");
  }
  return *backend_instance_;
}

void Pipeline::set_seed(std::uint64_t seed) {
  if (seed == options_.synthesis.seed) return;
  options_.synthesis.seed = seed;
  invalidate(StageInput::seed);
}

void Pipeline::set_options(const PipelineOptions& options) {
  options_ = options;
  distinctness_ = Image();
  detected_objects_.reset();
  invalidate(StageInput::options);
}

void Pipeline::set_edits(PipelineEdits edits) {
  const bool t_changed = !same_image(edits.tmask, edits_.tmask) ||
                         !same_image(edits.tmask_add, edits_.tmask_add) ||
                         !same_image(edits.tmask_remove, edits_.tmask_remove) ||
                         !same_strokes(edits.strokes, edits_.strokes, true);
  const bool s_changed = !same_image(edits.protect, edits_.protect) ||
                         !same_image(edits.discard, edits_.discard) ||
                         !same_image(edits.significance, edits_.significance) ||
                         !same_strokes(edits.strokes, edits_.strokes, false);
  if (!same_image(edits.tmask, edits_.tmask)) detected_objects_.reset();
  edits_ = std::move(edits);
  if (t_changed) invalidate(StageInput::t_edits);
  if (s_changed) invalidate(StageInput::significance_edits);
}

void Pipeline::set_strokes(std::vector<Stroke> strokes) {
  PipelineEdits e = edits_;
  e.strokes = std::move(strokes);
  set_edits(std::move(e));
}

bool Pipeline::needs(Stage s) const {
  if (!in_bit_set(rule(s).methods, method_)) return false;
  // A given significance map replaces the analysis: the texture detection and the T-mask then
  // serve the synthesis only.
  if ((s == Stage::texture || s == Stage::tmask) && !edits_.significance.empty())
    return method_ == ResizeMethod::synthesis;
  return true;
}

void Pipeline::run(const JobControl& job, const PreviewSink& preview) {
  run_until(Stage::merge, job, preview);
}

void Pipeline::run_until(Stage last, const JobControl& job, const PreviewSink& preview) {
  std::array<bool, kStageCount> due{};  // needed and not cached
  for (int i = 0; i <= static_cast<int>(last); ++i) due[i] = needs(static_cast<Stage>(i)) && !stats_[i].valid;
  // The backend is made while the analysis and the plan run on the CPU.
  if (due[static_cast<int>(Stage::synthesis)]) start_backend();
  // The stages the table runs beside the others (the smoothing: it reads only the photo and is
  // partly serial, its preconditioner) start now on their own threads. Their progress is not
  // reported (one thread reports); their time is their own, so stage times may add up to more
  // than the wall time. If another stage fails, the guard stops them before the futures wait.
  std::stop_source stop_beside;
  const std::stop_callback forward_stop(job.stop, [&] { stop_beside.request_stop(); });
  struct Finished {
    std::function<void()> publish;
    double ms = 0;
  };
  std::array<std::future<Finished>, kStageCount> beside;
  struct StopOnExit {
    std::stop_source& source;
    ~StopOnExit() { source.request_stop(); }
  } const stop_on_exit{stop_beside};
  for (int i = 0; i < kStageCount; ++i)
    if (due[i] && kStageRules[i].beside)
      beside[i] = std::async(std::launch::async, [this, s = static_cast<Stage>(i),
                                                  quiet = JobControl{stop_beside.get_token(), {}}] {
        const auto start = std::chrono::steady_clock::now();
        Finished f;
        f.publish = independent_work(s, quiet);
        f.ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
        return f;
      });
  for (int i = 0; i <= static_cast<int>(last); ++i) {
    if (!due[i]) continue;
    job.check_cancel();
    const auto start = std::chrono::steady_clock::now();
    if (beside[i].valid()) {
      Finished f = beside[i].get();  // rethrows its error
      f.publish();
      stats_[i].last_ms = f.ms;
    } else {
      run_stage(static_cast<Stage>(i), job, preview);
      stats_[i].last_ms =
          std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
    }
    stats_[i].runs += 1;
    stats_[i].valid = true;
  }
}

std::function<void()> Pipeline::independent_work(Stage s, const JobControl& job) {
  switch (s) {
    case Stage::smoothing: {
      auto smoothed = share(smooth_structure(*photo_f32_, options_.smoothing, job));
      return [this, smoothed = std::move(smoothed)] { results_.smoothed = smoothed; };
    }
    default:
      throw Error(ErrorKind::internal, std::string("the ") + to_string(s) +
                                           " stage reads other stages' results: it cannot run beside them");
  }
}

Method Pipeline::plan_method() const {
  static constexpr Method kPlanMethod[] = {Method::scale, Method::crop, Method::seam, Method::multiop,
                                           Method::multiop};
  return kPlanMethod[static_cast<int>(method_)];
}

Image Pipeline::plan_pieces(const Image& significance, const Image& object_labels, const Image& part_labels,
                            Method m, int tw, int th, Image& whole, Image& droppable) const {
  // Objects too large to keep rigid are still not cut by the crop (it may cut only scenery); it
  // may leave out whole an object that is not salient rather than scale the photo to keep it.
  static const DetectedObjects kNone;
  const DetectedObjects& found = detected_objects_ && !object_labels_.empty() ? *detected_objects_ : kNone;
  return rigid_pieces(significance, object_labels, found.strength, part_labels, found.part_object,
                      found.part_strength, options_.objects.min_saliency, m, tw, th, whole, droppable);
}

void Pipeline::run_stage(Stage s, const JobControl& job, const PreviewSink& preview) {
  const Image& px = photo_.pixels;
  switch (s) {
    case Stage::texture: {
      texture_ = detect_texture(*photo_f32_, options_.texture, job);
      detected_objects_.reset();
      results_.reliability = share(texture_.reliability);
      results_.tmask_raw = share(texture_.tmask_raw);
      results_.superpixel_labels = share(texture_.superpixels.labels);
      results_.texture_ms = texture_.ms;
      break;
    }
    case Stage::tmask: {
      check_mask(edits_.tmask, photo_, "the T-mask");
      check_mask(edits_.tmask_add, photo_, "the T-add mask");
      check_mask(edits_.tmask_remove, photo_, "the T-remove mask");
      Image tmask = edits_.tmask.empty() ? texture_.tmask : binary(edits_.tmask);
      paint_where(tmask, edits_.tmask_add, 255);
      paint_where(tmask, edits_.tmask_remove, 0);
      apply_strokes(edits_.strokes, 1.0f, &tmask, nullptr);
      tmask_edited_ = std::move(tmask);
      results_.tmask = share(tmask_edited_);  // until the significance stage takes the objects out
      break;
    }
    case Stage::significance: {
      check_mask(edits_.protect, photo_, "the protect mask");
      check_mask(edits_.discard, photo_, "the discard mask");
      Image significance;
      Image objects(px.width(), px.height(), 1, SampleType::u8);
      object_labels_ = Image();
      part_labels_ = Image();
      if (method_ == ResizeMethod::scale && edits_.significance.empty()) {
        significance = Image(px.width(), px.height(), 1, SampleType::f32);  // only the edits count
        results_.texture_saliency.reset();
        results_.global_saliency.reset();
        results_.global_method.clear();
      } else if (!edits_.significance.empty()) {
        if (edits_.significance.width() != px.width() || edits_.significance.height() != px.height())
          throw Error(ErrorKind::bad_input, "the significance map's size differs from the photo's");
        significance = convert(edits_.significance, SampleType::f32);
        results_.texture_saliency.reset();
        results_.global_saliency.reset();
        results_.global_method.clear();
      } else {
        // Saliency at the analysis resolution, then bilinear up to the photo.
        const int aw = texture_.tmask_raw.width(), ah = texture_.tmask_raw.height();
        const Image small_photo = detail::resized(*photo_f32_, aw, ah, cv::INTER_AREA);
        const Image small_tmask = detail::reduced_mask(tmask_edited_, aw, ah, 128);
        SaliencyResult sal = saliency_significance(small_photo, small_tmask, options_.saliency, job);
        results_.texture_saliency = share(sal.texture);
        results_.global_saliency = share(sal.global);
        results_.global_method =
            sal.method == GlobalMethod::manifold_ranking ? "manifold_ranking" : "hierarchical";
        significance = detail::resized(sal.significance, px.width(), px.height(), cv::INTER_LINEAR);
        for (int y = 0; y < significance.height(); ++y)
          for (int x = 0; x < significance.width(); ++x) {
            float& v = significance.row<float>(y)[x];
            v = std::clamp(v, 1.0f / 255.0f, 254.0f / 255.0f);
          }
        if (options_.keep_objects && !detected_objects_) {
          // With T corrections the objects come from the saliency of the uncorrected T-mask.
          const Image base_tmask =
              detail::reduced_mask(edits_.tmask.empty() ? texture_.tmask : binary(edits_.tmask), aw, ah, 128);
          const bool corrected = !same_image(base_tmask, small_tmask);
          const Image global =
              corrected ? saliency_significance(small_photo, base_tmask, options_.saliency, job).global
                        : sal.global;
          DetectedObjects found;
          Image labels;
          salient_objects(global, small_photo, base_tmask, options_.objects, &found.strength, &labels);
          if (distinctness_.empty())
            distinctness_ = patch_distinctness(small_photo, options_.distinctness, job);
          detail::ObjectParts parts;
          add_distinct_objects(distinctness_, options_, labels, found.strength, parts);
          add_thin_structures(small_photo, base_tmask, options_, labels, found.strength, parts);
          found.labels = std::move(labels);
          found.part_labels = std::move(parts.labels);
          found.part_object = std::move(parts.object);
          found.part_strength = std::move(parts.strength);
          detected_objects_ = std::move(found);
        }
        if (options_.keep_objects) {
          object_labels_ =
              detail::resized(detected_objects_->labels, px.width(), px.height(), cv::INTER_NEAREST_EXACT);
          part_labels_ = detected_objects_->part_labels.empty()
                             ? Image()
                             : detail::resized(detected_objects_->part_labels, px.width(), px.height(),
                                               cv::INTER_NEAREST_EXACT);
        }
      }
      // Protect wins over discard where both masks are set, as in corrections.hpp: a removed
      // region cannot be brought back later, a kept one can still be edited.
      paint_where(significance, edits_.discard, 0.0f);
      paint_where(significance, edits_.protect, 1.0f);
      apply_strokes(edits_.strokes, 1.0f, nullptr, &significance);
      // Protected: significance exactly 1 (a protect mask or a brush's hard core; the computed map
      // stays below). The user's word wins over the detector: an object painted as texture, given
      // as texture or discarded is no object.
      Image t_by_user =
          edits_.tmask.empty() ? Image(px.width(), px.height(), 1, SampleType::u8) : edits_.tmask;
      paint_where(t_by_user, edits_.tmask_add, 255);
      std::vector<Stroke> t_adds;
      for (const Stroke& st : edits_.strokes)
        if (st.tool == StrokeTool::tmask_add) t_adds.push_back(st);
      apply_strokes(t_adds, 1.0f, &t_by_user, nullptr);
      Image keep(px.width(), px.height(), 1, SampleType::u8);
      for (int y = 0; y < px.height(); ++y) {
        const float* sg = significance.row<float>(y);
        const std::uint8_t* t = t_by_user.row<std::uint8_t>(y);
        std::uint8_t* o = objects.row<std::uint8_t>(y);
        std::uint16_t* l = object_labels_.empty() ? nullptr : object_labels_.row<std::uint16_t>(y);
        std::uint16_t* pl = part_labels_.empty() ? nullptr : part_labels_.row<std::uint16_t>(y);
        std::uint8_t* k = keep.row<std::uint8_t>(y);
        for (int x = 0; x < px.width(); ++x) {
          if (l && l[x] && (t[x] || sg[x] <= 0.0f)) l[x] = 0;
          if (pl && pl[x] && (t[x] || sg[x] <= 0.0f)) pl[x] = 0;
          o[x] = l && l[x] ? 255 : 0;
          k[x] = o[x] || sg[x] >= 1.0f ? 255 : 0;
        }
      }
      if (!tmask_edited_.empty() && needs(Stage::tmask)) {
        Image tmask = tmask_edited_;
        paint_where(tmask, keep, 0);
        results_.tmask = share(std::move(tmask));
      }
      results_.objects = share(std::move(objects));
      results_.keep = share(std::move(keep));
      results_.significance = share(std::move(significance));
      break;
    }
    case Stage::smoothing: independent_work(s, job)(); break;
    case Stage::plan: {
      const Method m = plan_method();
      const Image& guide = needs(Stage::smoothing) ? *results_.smoothed : *photo_f32_;
      Image flat;
      if (!results_.significance) {  // scale: significance plays no part
        flat = Image(px.width(), px.height(), 1, SampleType::f32);
      }
      const Image& significance = results_.significance ? *results_.significance : flat;
      Image whole, droppable;
      Image rigid = plan_pieces(significance, object_labels_, part_labels_, m, target_width(),
                                target_height(), whole, droppable);
      static const Image kNoTexture;
      const Image& texture = results_.tmask ? *results_.tmask : kNoTexture;
      results_.plan = std::make_shared<const OpPlan>(
          plan_retarget(guide, significance, rigid, whole, droppable, texture, target_width(),
                        target_height(), m, options_.multiop, job));
      results_.rigid = share(std::move(rigid));
      break;
    }
    case Stage::replay: {
      results_.initial = share(apply_plan(*results_.plan, px, Resample::linear));
      results_.backward_map = share(backward_map(*results_.plan));
      if (results_.tmask)
        results_.tmask_out = share(apply_plan(*results_.plan, *results_.tmask, Resample::nearest));
      else
        results_.tmask_out.reset();
      results_.keep_out = share(apply_plan(*results_.plan, *results_.keep, Resample::nearest));
      if (!needs(Stage::synthesis)) {
        results_.result = results_.initial;
        results_.before_merge.reset();
        results_.levels.clear();
        results_.synthesis.reset();
      }
      break;
    }
    case Stage::synthesis: {
      // Objects and protected pixels may take the whole T-region: nothing is left to synthesize,
      // and the result is the plan's.
      if (cv::countNonZero(detail::as_mat(*results_.tmask)) == 0) {
        results_.note = "no texture left to synthesize: the result is the operator plan's";
        results_.before_merge.reset();
        results_.levels.clear();
        results_.synthesis.reset();
        break;
      }
      SynthesisBackend& backend = backend_instance();
      results_.note = backend_note_;
      // The inputs share the pipeline's images: copies of a 24 MP photo's would cost 460 MB.
      SynthesisInput in{
          photo_f32_,         results_.tmask,        convert(*results_.initial, SampleType::f32),
          results_.tmask_out, results_.backward_map, results_.keep,
          results_.keep_out};
      std::vector<std::shared_ptr<const Image>> last_of_level;
      PreviewSink sink = [&](const Preview& p) {
        if (static_cast<int>(last_of_level.size()) <= p.level) last_of_level.resize(p.level + 1);
        last_of_level[p.level] = p.image;
        if (preview) preview(p);
      };
      SynthesisResult r = synthesize(in, options_.synthesis, backend, job,
                                     options_.keep_levels || preview ? sink : PreviewSink());
      results_.backend = backend.name();  // after the run: a fallback may have renamed it
      results_.backend_report = backend.report();
      results_.before_merge = share(std::move(r.output));
      // The finest level's last preview is the output itself: share it rather than keep a copy
      // (144 MB at 24 MP).
      if (!last_of_level.empty() && last_of_level.back()) last_of_level.back() = results_.before_merge;
      results_.levels = std::move(last_of_level);
      r.output = Image();
      results_.synthesis = std::make_shared<const SynthesisResult>(std::move(r));
      break;
    }
    case Stage::merge: {
      results_.plan_coherence = results_.synthesis_coherence = {};
      results_.merge_levels.clear();
      results_.synthesis_discarded = false;
      if (!results_.synthesis) {
        results_.result = results_.initial;
        break;
      }
      // Under the whole-image rule every pixel was synthesized, so there is no seam between
      // synthesized and kept pixels for the merge (paper 3.6) to hide.
      if (results_.synthesis->whole_image) {
        results_.result = share(to_photo_layout(*results_.before_merge, *results_.initial));
      } else {
        // The inputs share the pipeline's images, as the synthesis's do.
        MergeInput in{photo_f32_,        results_.before_merge, results_.tmask_out, results_.backward_map,
                      results_.keep_out, results_.keep};
        MergeResult r = merge(std::move(in), options_.merge, backend_instance(), job, {});
        results_.result = share(to_photo_layout(r.output, *results_.initial));
        results_.merge_levels = std::move(r.synthesis.levels);
      }
      if (options_.synthesis_coherence_tolerance > 0) {
        job.check_cancel();
        const Coherences c = coherences(*photo_f32_, *results_.initial, *results_.result);
        job.check_cancel();
        results_.plan_coherence = c.plan;
        results_.synthesis_coherence = c.synthesis;
        // Kept where it mends the plan's worst patches (a carved seam, a cut edge) by more than the
        // tolerance, even when it softens the rest: the eye finds the seam first.
        const double tolerance = options_.synthesis_coherence_tolerance;
        if (c.synthesis.mean > c.plan.mean * tolerance && c.synthesis.worst * tolerance > c.plan.worst) {
          results_.synthesis_discarded = true;
          results_.result = results_.initial;
          char line[160];
          std::snprintf(line, sizeof line,
                        "the synthesis was less coherent than the operator plan's result (%.5f against "
                        "%.5f): the result is the plan's",
                        c.synthesis.mean, c.plan.mean);
          results_.note = results_.note.empty() ? line : results_.note + "; " + line;
        }
      }
      break;
    }
  }
}

}  // namespace retarget
