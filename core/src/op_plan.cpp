// OpPlan replay (on photos, masks and coordinate images: the BackwardMap), validation and JSON.
// One validator serves apply_plan (a bad plan is the caller's mistake: Error(usage)) and
// plan_from_json (a bad file: Error(bad_input)), so no plan that loads can crash a replay.
#include "retarget/op_plan.hpp"

#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <nlohmann/json.hpp>
#include <opencv2/imgproc.hpp>
#include <string>
#include <vector>

#include "cv_bridge.hpp"
#include "json_numbers.hpp"
#include "retarget/error.hpp"

namespace retarget {
namespace {

using nlohmann::json;

// Sizes a plan may produce: generous for 4x of large photos, small enough that a hostile file
// cannot make a replay allocate without bound.
constexpr int kMaxSide = 1 << 18;
constexpr long long kMaxPixels = 1LL << 30;

std::string size_text(int w, int h) {
  return std::to_string(w) + "x" + std::to_string(h);
}

std::string check_size(int w, int h, const std::string& what) {
  if (w < 1 || h < 1 || w > kMaxSide || h > kMaxSide || static_cast<long long>(w) * h > kMaxPixels)
    return what + " size " + size_text(w, h) + " is out of range (1.." + std::to_string(kMaxSide) +
           " per side, at most 2^30 pixels)";
  return {};
}

// Checks the seams of one op against the current size (w wide along the seams' axis, `length`
// pixels along them); updates w. Returns the problem or "".
std::string check_seams(const SeamOp& op, int& w, int length, const std::string& where) {
  const int count = static_cast<int>(op.seams.size());
  const char* across = op.axis == Axis::width ? "width" : "height";
  if (!op.insert && count >= w)
    return where + " removes " + std::to_string(count) + " seams from a " + across + " of " +
           std::to_string(w);
  if (op.insert && count > w)
    return where + " inserts " + std::to_string(count) + " seams into a " + across + " of " +
           std::to_string(w) + " (at most 2x per op)";
  std::vector<int> stamp(op.insert ? w : 0, -1);
  for (int i = 0; i < count; ++i) {
    const Seam& s = op.seams[i];
    const std::string name = where + " seam " + std::to_string(i);
    if (static_cast<int>(s.size()) != length)
      return name + " has " + std::to_string(s.size()) + " entries, the image is " + std::to_string(length) +
             " long across it";
    const int limit = op.insert ? w : w - i;  // removal seams live in the image left by the previous ones
    for (int t = 0; t < length; ++t) {
      if (s[t] < 0 || s[t] >= limit)
        return name + " has " + std::to_string(s[t]) + " at " + std::to_string(t) + ", outside 0.." +
               std::to_string(limit - 1);
      if (!op.insert && t > 0 && std::abs(s[t] - s[t - 1]) > 1)
        return name + " is not connected at " + std::to_string(t);
    }
  }
  if (op.insert) {
    // Insertion seams share the image before the op: no two may take the same pixel.
    for (int t = 0; t < length; ++t)
      for (int i = 0; i < count; ++i) {
        const int x = op.seams[i][t];
        if (stamp[x] == t)
          return where + " seams overlap at " + std::to_string(x) + " in line " + std::to_string(t);
        stamp[x] = t;
      }
  }
  w += op.insert ? count : -count;
  return {};
}

int kept_length(const std::vector<Span>& spans) {
  int n = 0;
  for (const Span& s : spans) n += s.end - s.begin;
  return n;
}

// Kept spans of a scale along an axis of `length` pixels scaled to `target`: sorted, disjoint,
// inside the axis, and leaving something to scale unless the length stays.
std::string check_kept(const std::vector<Span>& spans, int length, int target, const std::string& what) {
  int at = 0;
  for (const Span& s : spans) {
    if (s.begin < at || s.end <= s.begin || s.end > length)
      return what + " [" + std::to_string(s.begin) + ", " + std::to_string(s.end) +
             ") are not sorted, disjoint, non-empty spans inside 0.." + std::to_string(length);
    at = s.end;
  }
  if (kept_spans_fit(spans, length, target)) return {};
  const int kept = kept_length(spans);
  if (kept > target)
    return what + " keep " + std::to_string(kept) + " pixels, more than the target's " +
           std::to_string(target);
  return what + " keep the whole axis of " + std::to_string(length) + " but the target is " +
         std::to_string(target);
}

// Every reason a plan cannot be replayed, as one line; "" when it can.
std::string plan_problem(const OpPlan& plan) {
  if (std::string p = check_size(plan.source_width, plan.source_height, "source"); !p.empty()) return p;
  if (std::string p = check_size(plan.target_width, plan.target_height, "target"); !p.empty()) return p;
  int w = plan.source_width, h = plan.source_height;
  for (std::size_t i = 0; i < plan.ops.size(); ++i) {
    const std::string where = "op " + std::to_string(i);
    const Op& op = plan.ops[i];
    if (const auto* crop = std::get_if<CropOp>(&op)) {
      if (crop->width < 1 || crop->height < 1 || crop->x < 0 || crop->y < 0 || crop->x > w - crop->width ||
          crop->y > h - crop->height)
        return where + " crops " + size_text(crop->width, crop->height) + " at (" + std::to_string(crop->x) +
               ", " + std::to_string(crop->y) + "), outside the " + size_text(w, h) + " image";
      w = crop->width;
      h = crop->height;
    } else if (const auto* seams = std::get_if<SeamOp>(&op)) {
      if (seams->axis != Axis::width && seams->axis != Axis::height) return where + " has an unknown axis";
      std::string p =
          seams->axis == Axis::width ? check_seams(*seams, w, h, where) : check_seams(*seams, h, w, where);
      if (!p.empty()) return p;
      if (p = check_size(w, h, where + " result"); !p.empty()) return p;
    } else {
      const auto& scale = std::get<ScaleOp>(op);
      if (std::string p = check_size(scale.width, scale.height, where + " scale"); !p.empty()) return p;
      if (std::string p = check_kept(scale.keep_columns, w, scale.width, where + " kept columns"); !p.empty())
        return p;
      if (std::string p = check_kept(scale.keep_rows, h, scale.height, where + " kept rows"); !p.empty())
        return p;
      w = scale.width;
      h = scale.height;
    }
  }
  if (w != plan.target_width || h != plan.target_height)
    return "the ops produce " + size_text(w, h) + ", the plan's target is " +
           size_text(plan.target_width, plan.target_height);
  return {};
}

Image crop(const Image& src, const CropOp& c) {
  Image out(c.width, c.height, src.channels(), src.type());
  const std::size_t px = static_cast<std::size_t>(src.channels()) * sample_size(src.type());
  for (int y = 0; y < c.height; ++y)
    std::memcpy(out.row<std::byte>(y), src.row<std::byte>(c.y + y) + px * c.x, out.stride());
  return out;
}

Image transposed(const Image& src) {
  Image out(src.height(), src.width(), src.channels(), src.type());
  cv::Mat dst = detail::as_mat(out);
  cv::transpose(detail::as_mat(src), dst);
  return out;
}

Image resized(const Image& src, int w, int h, Resample mode) {
  if (w == src.width() && h == src.height()) return src;
  Image out(w, h, src.channels(), src.type());
  cv::Mat dst = detail::as_mat(out);
  const cv::Mat s = detail::as_mat(src);
  if (mode == Resample::nearest) {
    // The pixel-centred nearest neighbour, so that a mask lines up with the photo.
    cv::resize(s, dst, dst.size(), 0, 0, cv::INTER_NEAREST_EXACT);
  } else if (w <= src.width() && h <= src.height()) {
    cv::resize(s, dst, dst.size(), 0, 0, cv::INTER_AREA);
  } else if (w >= src.width() && h >= src.height()) {
    cv::resize(s, dst, dst.size(), 0, 0, cv::INTER_LINEAR);
  } else {
    // One axis shrinks, the other grows: area-average the shrinking one, then interpolate the
    // other, so neither aliases nor blurs more than it must.
    cv::Mat mid;
    if (w < src.width())
      cv::resize(s, mid, cv::Size(w, src.height()), 0, 0, cv::INTER_AREA);
    else
      cv::resize(s, mid, cv::Size(src.width(), h), 0, 0, cv::INTER_AREA);
    cv::resize(mid, dst, dst.size(), 0, 0, cv::INTER_LINEAR);
  }
  return out;
}

// Resizes the width of `src` to `target`, copying the kept columns and resampling each free run
// between them to its share of the free width (shares rounded so that they add up exactly).
Image resized_columns(const Image& src, int target, const std::vector<Span>& keep, Resample mode) {
  const int w = src.width(), h = src.height();
  if (keep.empty()) return resized(src, target, h, mode);
  std::vector<Span> runs;  // alternating free and kept runs covering 0..w
  std::vector<bool> kept;
  int at = 0;
  for (const Span& s : keep) {
    if (s.begin > at) runs.push_back({at, s.begin}), kept.push_back(false);
    runs.push_back(s), kept.push_back(true);
    at = s.end;
  }
  if (at < w) runs.push_back({at, w}), kept.push_back(false);
  const long long free_src = w - kept_length(keep), free_dst = target - kept_length(keep);
  Image out(target, h, src.channels(), src.type());
  cv::Mat dst = detail::as_mat(out);
  const cv::Mat s = detail::as_mat(src);
  long long free_before = 0;
  int x_out = 0;
  for (std::size_t i = 0; i < runs.size(); ++i) {
    const int len = runs[i].end - runs[i].begin;
    int out_len = len;
    if (!kept[i]) {
      const long long from = free_before * free_dst / free_src,
                      to = (free_before + len) * free_dst / free_src;
      out_len = static_cast<int>(to - from);
      free_before += len;
    }
    if (out_len == 0) continue;
    const cv::Mat in_run = s.colRange(runs[i].begin, runs[i].end);
    cv::Mat out_run = dst.colRange(x_out, x_out + out_len);
    if (out_len == len)
      in_run.copyTo(out_run);
    else
      cv::resize(in_run, out_run, out_run.size(), 0, 0,
                 mode == Resample::nearest ? cv::INTER_NEAREST_EXACT
                 : out_len < len           ? cv::INTER_AREA
                                           : cv::INTER_LINEAR);
    x_out += out_len;
  }
  return out;
}

Image scaled(const Image& src, const ScaleOp& op, Resample mode) {
  if (op.keep_columns.empty() && op.keep_rows.empty()) return resized(src, op.width, op.height, mode);
  // One axis at a time: a pixel of a kept column and a kept row is copied by both passes.
  const Image wide = resized_columns(src, op.width, op.keep_columns, mode);
  if (op.height == src.height()) return wide;
  return transposed(resized_columns(transposed(wide), op.height, op.keep_rows, mode));
}

Image apply_seams(const Image& src, const SeamOp& op, Resample mode) {
  if (op.seams.empty()) return src;
  if (op.axis == Axis::height) {
    SeamOp vertical = op;
    vertical.axis = Axis::width;
    return transposed(apply_seams(transposed(src), vertical, mode));
  }
  return op.insert ? insert_seams(src, op.seams, mode) : remove_seams(src, op.seams);
}

// --- JSON -------------------------------------------------------------------------------------

[[noreturn]] void bad(const std::string& why) {
  throw Error(ErrorKind::bad_input, "plan JSON: " + why);
}

const json& member(const json& obj, const char* key, const std::string& where) {
  if (!obj.is_object()) bad(where + " is not an object");
  const auto it = obj.find(key);
  if (it == obj.end()) bad(where + " has no \"" + key + "\"");
  return *it;
}

int as_int(const json& v, const std::string& what) {
  if (const char* problem = detail::json_number_problem<int>(v)) bad(what + " " + problem);
  return v.get<int>();
}

int int_member(const json& obj, const char* key, const std::string& where) {
  return as_int(member(obj, key, where), where + "." + key);
}

void read_size(const json& obj, const char* key, int& w, int& h) {
  const json& s = member(obj, key, "the plan");
  w = int_member(s, "width", key);
  h = int_member(s, "height", key);
}

// An optional list of [begin, end] pairs.
void read_spans(const json& obj, const char* key, const std::string& where, std::vector<Span>& spans) {
  const auto it = obj.find(key);
  if (it == obj.end()) return;
  const std::string name = where + "." + key;
  if (!it->is_array()) bad(name + " is not an array");
  for (std::size_t i = 0; i < it->size(); ++i) {
    const json& pair = (*it)[i];
    const std::string name_i = name + "[" + std::to_string(i) + "]";
    if (!pair.is_array() || pair.size() != 2) bad(name_i + " is not a [begin, end] pair");
    spans.push_back({as_int(pair[0], name_i + " begin"), as_int(pair[1], name_i + " end")});
  }
}

Op read_op(const json& j, const std::string& where) {
  const json& kind = member(j, "op", where);
  if (!kind.is_string()) bad(where + ".op is not a string");
  const std::string name = kind.get<std::string>();
  if (name == "crop")
    return CropOp{int_member(j, "x", where), int_member(j, "y", where), int_member(j, "width", where),
                  int_member(j, "height", where)};
  if (name == "scale") {
    ScaleOp op{int_member(j, "width", where), int_member(j, "height", where), {}, {}};
    read_spans(j, "keep_columns", where, op.keep_columns);
    read_spans(j, "keep_rows", where, op.keep_rows);
    return op;
  }
  if (name != "seams") bad(where + ".op \"" + name + "\" is not crop, seams or scale");
  SeamOp op;
  const json& axis = member(j, "axis", where);
  if (axis == "width")
    op.axis = Axis::width;
  else if (axis == "height")
    op.axis = Axis::height;
  else
    bad(where + ".axis is not \"width\" or \"height\"");
  const json& insert = member(j, "insert", where);
  if (!insert.is_boolean()) bad(where + ".insert is not true or false");
  op.insert = insert.get<bool>();
  const json& seams = member(j, "seams", where);
  if (!seams.is_array()) bad(where + ".seams is not an array");
  op.seams.reserve(seams.size());
  for (std::size_t i = 0; i < seams.size(); ++i) {
    const json& s = seams[i];
    const std::string name_i = where + ".seams[" + std::to_string(i) + "]";
    if (!s.is_array()) bad(name_i + " is not an array");
    Seam seam;
    seam.reserve(s.size());
    for (const json& v : s) seam.push_back(as_int(v, name_i + " entry"));
    op.seams.push_back(std::move(seam));
  }
  return op;
}

}  // namespace

bool kept_spans_fit(const std::vector<Span>& spans, int length, int target) {
  const int kept = kept_length(spans);
  return kept <= target && (kept != length || target == length);
}

Image apply_plan(const OpPlan& plan, const Image& image, Resample mode) {
  if (image.width() != plan.source_width || image.height() != plan.source_height)
    throw Error(ErrorKind::usage, "apply_plan: the image is " + size_text(image.width(), image.height()) +
                                      ", the plan's source is " +
                                      size_text(plan.source_width, plan.source_height));
  if (const std::string p = plan_problem(plan); !p.empty())
    throw Error(ErrorKind::usage, "invalid plan: " + p);
  Image current = image;
  for (const Op& op : plan.ops) {
    if (const auto* c = std::get_if<CropOp>(&op))
      current = crop(current, *c);
    else if (const auto* s = std::get_if<SeamOp>(&op))
      current = apply_seams(current, *s, mode);
    else
      current = scaled(current, std::get<ScaleOp>(op), mode);
  }
  return current;
}

Image backward_map(const OpPlan& plan) {
  if (const std::string p = plan_problem(plan); !p.empty())
    throw Error(ErrorKind::usage, "invalid plan: " + p);
  Image coords(plan.source_width, plan.source_height, 2, SampleType::f32);
  for (int y = 0; y < coords.height(); ++y) {
    float* c = coords.row<float>(y);
    for (int x = 0; x < coords.width(); ++x) {
      c[2 * x] = static_cast<float>(x);
      c[2 * x + 1] = static_cast<float>(y);
    }
  }
  return apply_plan(plan, coords, Resample::linear);
}

std::string plan_to_json(const OpPlan& plan) {
  json ops = json::array();
  for (const Op& op : plan.ops) {
    if (const auto* c = std::get_if<CropOp>(&op)) {
      ops.push_back({{"op", "crop"}, {"x", c->x}, {"y", c->y}, {"width", c->width}, {"height", c->height}});
    } else if (const auto* s = std::get_if<SeamOp>(&op)) {
      ops.push_back({{"op", "seams"},
                     {"axis", s->axis == Axis::width ? "width" : "height"},
                     {"insert", s->insert},
                     {"seams", s->seams}});
    } else {
      const auto& sc = std::get<ScaleOp>(op);
      json scale = {{"op", "scale"}, {"width", sc.width}, {"height", sc.height}};
      const auto spans = [](const std::vector<Span>& v) {
        json a = json::array();
        for (const Span& s : v) a.push_back({s.begin, s.end});
        return a;
      };
      if (!sc.keep_columns.empty()) scale["keep_columns"] = spans(sc.keep_columns);
      if (!sc.keep_rows.empty()) scale["keep_rows"] = spans(sc.keep_rows);
      ops.push_back(std::move(scale));
    }
  }
  const json j = {{"version", 1},
                  {"source", {{"width", plan.source_width}, {"height", plan.source_height}}},
                  {"target", {{"width", plan.target_width}, {"height", plan.target_height}}},
                  {"method", plan.method},
                  {"cost", std::isfinite(plan.cost) ? plan.cost : 0.0},  // JSON has no inf or NaN
                  {"ops", std::move(ops)}};
  return j.dump();
}

OpPlan plan_from_json(std::string_view text) {
  json j;
  try {
    j = json::parse(text);
  } catch (const json::exception& e) {
    throw Error(ErrorKind::bad_input, std::string("plan JSON is malformed: ") + e.what());
  }
  if (!j.is_object()) bad("the document is not an object");
  if (int_member(j, "version", "the plan") != 1)
    bad("version " + member(j, "version", "").dump() + " is not 1");
  OpPlan plan;
  read_size(j, "source", plan.source_width, plan.source_height);
  read_size(j, "target", plan.target_width, plan.target_height);
  const json& method = member(j, "method", "the plan");
  if (!method.is_string()) bad("method is not a string");
  plan.method = method.get<std::string>();
  if (plan.method != "scale" && plan.method != "crop" && plan.method != "seam" && plan.method != "multiop")
    bad("method \"" + plan.method + "\" is not scale, crop, seam or multiop");
  if (j.contains("cost")) {
    if (!j["cost"].is_number()) bad("cost is not a number");
    plan.cost = j["cost"].get<double>();
  }
  const json& ops = member(j, "ops", "the plan");
  if (!ops.is_array()) bad("ops is not an array");
  for (std::size_t i = 0; i < ops.size(); ++i)
    plan.ops.push_back(read_op(ops[i], "ops[" + std::to_string(i) + "]"));
  if (const std::string p = plan_problem(plan); !p.empty())
    throw Error(ErrorKind::bad_input, "invalid plan: " + p);
  return plan;
}

}  // namespace retarget
