// Private to core: whether a JSON value can be read as an arithmetic T without wrapping or
// undefined behaviour, for the parsers of sessions and plans, which name the field themselves.
#pragma once

#include <cmath>
#include <cstdint>
#include <limits>
#include <nlohmann/json.hpp>
#include <type_traits>

namespace retarget::detail {

// Empty when `v` is a T: an integer in T's range for integral T (no fraction), a finite number in
// T's range for floating T. Otherwise what is wrong, to follow the field's name: "is not an
// integer", "is not a number" or "is out of range". After an empty answer v.get<T>() is exact.
template <class T>
const char* json_number_problem(const nlohmann::json& v) {
  static_assert(std::is_arithmetic_v<T> && !std::is_same_v<T, bool>);
  if constexpr (std::is_integral_v<T>) {
    if (!v.is_number_integer()) return "is not an integer";
    if (v.is_number_unsigned())
      return v.get<std::uint64_t>() > static_cast<std::uint64_t>(std::numeric_limits<T>::max())
                 ? "is out of range"
                 : nullptr;
    const auto i = v.get<std::int64_t>();
    if constexpr (std::is_unsigned_v<T>)
      return i < 0 ? "is out of range" : nullptr;
    else
      return i < std::numeric_limits<T>::min() || i > std::numeric_limits<T>::max() ? "is out of range"
                                                                                    : nullptr;
  } else {
    if (!v.is_number()) return "is not a number";
    const double d = v.get<double>();
    return !std::isfinite(d) || std::fabs(d) > static_cast<double>(std::numeric_limits<T>::max())
               ? "is out of range"
               : nullptr;
  }
}

}  // namespace retarget::detail
