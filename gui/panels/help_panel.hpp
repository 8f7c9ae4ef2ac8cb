// The keyboard shortcuts window (Help > Keyboard shortcuts). The table mirrors shortcuts.cpp.
#pragma once

namespace studio {

class HelpPanel {
 public:
  bool visible = false;
  void draw();
};

}  // namespace studio
