// TargetSize: pixel/percent conversion, clamping and the aspect lock (see target_size.hpp).
#include "target_size.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdio>

namespace studio {

std::optional<SizeSpec> parse_size_spec(const std::string& text) {
  std::string s = text;
  SizeSpec spec;
  if (!s.empty() && s.back() == '%') {
    spec.percent = true;
    s.pop_back();
  }
  if (s.empty()) return std::nullopt;
  const char* end = s.data() + s.size();
  auto [ptr, ec] = std::from_chars(s.data(), end, spec.value);
  if (ec != std::errc() || ptr != end || !std::isfinite(spec.value) || spec.value <= 0) return std::nullopt;
  if (!spec.percent && spec.value != std::floor(spec.value)) return std::nullopt;  // pixels are whole
  return spec;
}

void TargetSize::set_source(int width, int height) {
  src_w_ = std::max(1, width);
  src_h_ = std::max(1, height);
  w_ = src_w_;
  h_ = src_h_;
  wp_ = hp_ = 100;
  locked_ = false;
}

int TargetSize::clamp_w(double w) const {
  return static_cast<int>(std::clamp(std::lround(w), 1L, static_cast<long>(kMaxFactor) * src_w_));
}
int TargetSize::clamp_h(double h) const {
  return static_cast<int>(std::clamp(std::lround(h), 1L, static_cast<long>(kMaxFactor) * src_h_));
}
double TargetSize::clamp_percent(double p) const {
  return std::clamp(std::isfinite(p) ? p : 100.0, 0.0, kMaxFactor * 100.0);
}

void TargetSize::set_aspect_locked(bool locked) {
  locked_ = locked;
  if (locked_) width_changed();
}

void TargetSize::width_changed() {
  if (!locked_) return;
  hp_ = wp_;
  h_ = clamp_h(w_ * static_cast<double>(src_h_) / src_w_);
}

void TargetSize::height_changed() {
  if (!locked_) return;
  wp_ = hp_;
  w_ = clamp_w(h_ * static_cast<double>(src_w_) / src_h_);
}

void TargetSize::set_width_px(int w) {
  w_ = clamp_w(w);
  wp_ = 100.0 * w_ / src_w_;
  width_changed();
}

void TargetSize::set_height_px(int h) {
  h_ = clamp_h(h);
  hp_ = 100.0 * h_ / src_h_;
  height_changed();
}

void TargetSize::set_width_percent(double p) {
  wp_ = clamp_percent(p);
  w_ = clamp_w(src_w_ * wp_ / 100.0);
  if (locked_) {
    hp_ = wp_;
    h_ = clamp_h(src_h_ * hp_ / 100.0);
  }
}

void TargetSize::set_height_percent(double p) {
  hp_ = clamp_percent(p);
  h_ = clamp_h(src_h_ * hp_ / 100.0);
  if (locked_) {
    wp_ = hp_;
    w_ = clamp_w(src_w_ * wp_ / 100.0);
  }
}

void TargetSize::set_pixels(int w, int h) {
  // A lock the user set holds only while the loaded size has the source's proportions (to the
  // rounding pixel).
  const bool proportional = std::abs(std::lround(w * static_cast<double>(src_h_) / src_w_) - h) <= 1;
  if (!proportional) locked_ = false;
  w_ = clamp_w(w);
  h_ = clamp_h(h);
  wp_ = 100.0 * w_ / src_w_;
  hp_ = 100.0 * h_ / src_h_;
}

void TargetSize::apply(const std::optional<SizeSpec>& width, const std::optional<SizeSpec>& height) {
  // Both given: the user said exactly what they want, so the lock must not overrule either.
  if (width && height) locked_ = false;
  if (width) {
    if (width->percent) {
      set_width_percent(width->value);
      unit_ = SizeUnit::percent;
    } else {
      set_width_px(static_cast<int>(width->value));
    }
  }
  if (height) {
    if (height->percent) {
      set_height_percent(height->value);
      unit_ = SizeUnit::percent;
    } else {
      set_height_px(static_cast<int>(height->value));
    }
  }
}

std::string TargetSize::describe() const {
  char buf[96];
  if (w_ == src_w_ && h_ == src_h_)
    std::snprintf(buf, sizeof buf, "%d x %d px (unchanged)", w_, h_);
  else if (std::abs(wp_ - hp_) < 1e-9)
    std::snprintf(buf, sizeof buf, "%d x %d px (%.4g%%)", w_, h_, wp_);
  else
    std::snprintf(buf, sizeof buf, "%d x %d px (%.4g%% x %.4g%%)", w_, h_, wp_, hp_);
  return buf;
}

}  // namespace studio
