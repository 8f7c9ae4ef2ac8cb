// Turns a mouse drag into a retarget::Stroke: points in photo pixels, thinned so that a long
// drag stays a few hundred points (the engine interpolates between them, so spacing of a fraction
// of the radius loses nothing). Lives in the canvas panel while the button is down (drag state);
// the finished stroke is plain data handed to the history.
#pragma once

#include <optional>

#include "retarget/strokes.hpp"

namespace studio {

class StrokeBuilder {
 public:
  // Spacing between kept points as a fraction of the radius.
  static constexpr float kSpacing = 0.25f;

  void begin(retarget::StrokeTool tool, float radius, float hardness, float x, float y);
  // Adds a point unless it is closer than the spacing to the last kept one.
  void add(float x, float y);
  bool active() const { return active_; }
  const retarget::Stroke& current() const { return stroke_; }
  // Ends the drag; the last position is always kept so the stroke ends where the mouse was released.
  std::optional<retarget::Stroke> finish(float x, float y);
  void abandon() { active_ = false; }

 private:
  retarget::Stroke stroke_;
  bool active_ = false;
};

}  // namespace studio
