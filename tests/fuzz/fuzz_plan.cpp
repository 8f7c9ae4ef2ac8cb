// Fuzz target: the operator plan's JSON (`--plan-out` files). A malformed plan must end in
// retarget::Error; a valid one of a small source must replay, and its BackwardMap be computed.
#include <cstddef>
#include <cstdint>
#include <string_view>

#include "retarget/error.hpp"
#include "retarget/image.hpp"
#include "retarget/op_plan.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  try {
    const retarget::OpPlan plan =
        retarget::plan_from_json(std::string_view(reinterpret_cast<const char*>(data), size));
    const long long source = static_cast<long long>(plan.source_width) * plan.source_height;
    const long long target = static_cast<long long>(plan.target_width) * plan.target_height;
    if (source > 0 && source <= 1 << 16 && target <= 1 << 18) {
      const retarget::Image image(plan.source_width, plan.source_height, 3, retarget::SampleType::u8);
      (void)retarget::apply_plan(plan, image);
      (void)retarget::apply_plan(plan, image, retarget::Resample::nearest);
      (void)retarget::backward_map(plan);
    }
  } catch (const retarget::Error&) {
  }
  return 0;
}
