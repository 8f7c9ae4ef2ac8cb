// A picture of what an OpPlan does to its source: removed seams in red, inserted (duplicated)
// seams in green, the area a crop discards darkened. Written by `retarget --dump-dir` as seams.png.
#pragma once

#include "retarget/image.hpp"
#include "retarget/op_plan.hpp"

namespace retarget {

// Returns an 8-bit RGB copy of `source` (the plan's source size, any channels/type) with the plan's
// operations drawn on it. Throws Error(usage) if the size does not match the plan.
Image draw_plan(const OpPlan& plan, const Image& source);

}  // namespace retarget
