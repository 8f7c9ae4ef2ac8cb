// Target-size arithmetic of the Target panel and the command line: width and height in pixels or
// percent of the source, with an aspect lock that keeps the source's proportions. Plain data,
// unit-tested; the engine checks the final range again (1..4x the source per axis).
#pragma once

#include <optional>
#include <string>

namespace studio {

enum class SizeUnit { pixels, percent };

// One "--width"/"--height" value as typed: "1200" (pixels) or "80%" (percent).
struct SizeSpec {
  double value = 0;
  bool percent = false;
};
// Returns nullopt for anything that is not a positive number with an optional trailing '%'.
std::optional<SizeSpec> parse_size_spec(const std::string& text);

class TargetSize {
 public:
  static constexpr int kMaxFactor = 4;  // the engine's limit per axis

  TargetSize() = default;
  TargetSize(int source_width, int source_height) { set_source(source_width, source_height); }

  // A new photo: the target starts at 100% with the aspect lock off (retargeting exists to change
  // the aspect ratio: `--width 50%` halves the width and keeps the height, as the CLI does).
  void set_source(int width, int height);
  int source_width() const { return src_w_; }
  int source_height() const { return src_h_; }

  SizeUnit unit() const { return unit_; }
  void set_unit(SizeUnit unit) { unit_ = unit; }  // display only: the size does not change

  bool aspect_locked() const { return locked_; }
  // Locking snaps the height to the width's proportion (the width is what people set first).
  void set_aspect_locked(bool locked);

  // Setters clamp to 1..kMaxFactor x source; with the lock on the other axis follows.
  void set_width_px(int w);
  void set_height_px(int h);
  void set_width_percent(double p);
  void set_height_percent(double p);
  void set_pixels(int w, int h);  // both at once (a loaded session); unlocks when the proportions differ
  void apply(const std::optional<SizeSpec>& width, const std::optional<SizeSpec>& height);

  int width_px() const { return w_; }
  int height_px() const { return h_; }
  // The percentages as last set (so 33.3% stays 33.3, not the rounded pixel count's 33.27...).
  double width_percent() const { return wp_; }
  double height_percent() const { return hp_; }
  bool is_identity() const { return w_ == src_w_ && h_ == src_h_; }

  // "400 x 281 px (80%)" for the status bar.
  std::string describe() const;

 private:
  int clamp_w(double w) const;
  int clamp_h(double h) const;
  double clamp_percent(double p) const;
  void width_changed();   // lock: height follows
  void height_changed();  // lock: width follows

  int src_w_ = 1, src_h_ = 1;
  int w_ = 1, h_ = 1;
  double wp_ = 100, hp_ = 100;
  SizeUnit unit_ = SizeUnit::pixels;
  bool locked_ = false;
};

}  // namespace studio
