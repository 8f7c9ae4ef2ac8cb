// StrokeHistory: a stroke list plus a cursor (see history.hpp).
#include "history.hpp"

#include <utility>

namespace studio {

void StrokeHistory::push(retarget::Stroke stroke) {
  strokes_.resize(applied_);
  ids_.resize(applied_);
  strokes_.push_back(std::move(stroke));
  ids_.push_back(next_id_++);
  applied_ = strokes_.size();
  ++revision_;
}

bool StrokeHistory::undo() {
  if (!can_undo()) return false;
  --applied_;
  ++revision_;
  return true;
}

bool StrokeHistory::redo() {
  if (!can_redo()) return false;
  ++applied_;
  ++revision_;
  return true;
}

void StrokeHistory::reset(std::vector<retarget::Stroke> strokes) {
  strokes_ = std::move(strokes);
  ids_.clear();
  for (std::size_t i = 0; i < strokes_.size(); ++i) ids_.push_back(next_id_++);
  applied_ = strokes_.size();
  ++revision_;
  mark_saved();
}

void StrokeHistory::mark_saved() {
  saved_state_ = state_id();
}

bool StrokeHistory::modified() const {
  return state_id() != saved_state_;
}

}  // namespace studio
