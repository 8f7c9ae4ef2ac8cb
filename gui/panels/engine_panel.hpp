// The engine at work: status and progress, the live synthesis (current level and iteration, an
// energy plot per pyramid level) and the stage list with the time each stage took.
#pragma once

#include "panel_context.hpp"

namespace studio {

class EnginePanel {
 public:
  void draw(const PanelContext& ctx);
};

}  // namespace studio
