// Undo/redo of the user's brush strokes. A stroke is one undo step; the history keeps every stroke
// ever committed and a cursor, so undo and redo are O(1) and unlimited. Committing after an undo
// drops the undone strokes (the usual editor rule). Plain data, no display: unit-tested.
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

#include "retarget/strokes.hpp"

namespace studio {

class StrokeHistory {
 public:
  // Appends a stroke as the newest step; forgets anything that was undone.
  void push(retarget::Stroke stroke);
  bool can_undo() const { return applied_ > 0; }
  bool can_redo() const { return applied_ < strokes_.size(); }
  // Both return false (and change nothing) when there is nothing to undo / redo.
  bool undo();
  bool redo();

  // The strokes in effect, oldest first: what the engine and the session see.
  std::span<const retarget::Stroke> applied() const { return {strokes_.data(), applied_}; }
  std::vector<retarget::Stroke> applied_copy() const {
    return {strokes_.begin(), strokes_.begin() + applied_};
  }
  std::size_t undo_steps() const { return applied_; }
  std::size_t redo_steps() const { return strokes_.size() - applied_; }

  // Starts over from a loaded session: its strokes become undoable steps, nothing to redo, and the
  // state counts as saved.
  void reset(std::vector<retarget::Stroke> strokes);

  // Changes with every push/undo/redo/reset; equal revisions mean equal applied strokes.
  std::uint64_t revision() const { return revision_; }
  // "Saved" bookkeeping for the title bar's modified marker: the state is modified when the
  // applied strokes differ from those at the last mark_saved() (undoing back to it is unmodified).
  void mark_saved();
  // The saved state is none of this history's (a recovered session replaced what was loaded):
  // modified until the next mark_saved().
  void mark_unsaved() { saved_state_ = kNoState; }
  bool modified() const;

  // Identifies the applied strokes exactly: every pushed stroke gets a new id and a state is the
  // chain of its strokes, so equal ids mean equal stroke lists (undo then redo gives the same id,
  // revision() does not). 0 = no strokes. The engine's job key uses it.
  std::uint64_t state_id() const { return applied_ == 0 ? 0 : ids_[applied_ - 1]; }
  // The id of the state made of the first `count` applied strokes (count <= undo_steps()), so a
  // cache built for an older state can tell whether it is a prefix of the current one.
  std::uint64_t state_id_at(std::size_t count) const { return count == 0 ? 0 : ids_[count - 1]; }

 private:
  std::vector<retarget::Stroke> strokes_;
  std::vector<std::uint64_t> ids_;  // a unique id per pushed stroke: identifies a state by its last stroke
  std::size_t applied_ = 0;
  std::uint64_t next_id_ = 1;
  std::uint64_t revision_ = 0;
  std::uint64_t saved_state_ = 0;
  static constexpr std::uint64_t kNoState = ~std::uint64_t{0};  // ids count up from 1
};

}  // namespace studio
