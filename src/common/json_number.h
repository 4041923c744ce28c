// Integers from JSON without undefined behaviour: nlohmann's get<int>() casts a float such as 4e71 to
// the integer type, which is undefined when it does not fit (found by fuzz_model).
#pragma once

#include <nlohmann/json.hpp>

#include <cmath>
#include <limits>
#include <optional>
#include <type_traits>

namespace travsim {

/// `j` as a T when it is an integer, or a whole float, within T's range; nothing otherwise.
template <typename T>
std::optional<T> integerOf(const nlohmann::json& j) {
  static_assert(std::is_integral_v<T>);
  if (j.is_number_unsigned()) {
    const auto v = j.get<std::uint64_t>();
    if (v > static_cast<std::uint64_t>(std::numeric_limits<T>::max())) return std::nullopt;
    return static_cast<T>(v);
  }
  if (j.is_number_integer()) {
    const auto v = j.get<std::int64_t>();
    if (std::is_unsigned_v<T> && v < 0) return std::nullopt;
    if (!std::is_unsigned_v<T> && (v < static_cast<std::int64_t>(std::numeric_limits<T>::min()) ||
                                   v > static_cast<std::int64_t>(std::numeric_limits<T>::max())))
      return std::nullopt;
    if (std::is_unsigned_v<T> && static_cast<std::uint64_t>(v) > static_cast<std::uint64_t>(std::numeric_limits<T>::max()))
      return std::nullopt;
    return static_cast<T>(v);
  }
  if (j.is_number_float()) {
    const double v = j.get<double>();
    // 2^63 and 2^64 are exact doubles: compare against them, not against max() (which rounds up).
    const double hi = std::is_unsigned_v<T> || sizeof(T) < 8 ? static_cast<double>(std::numeric_limits<T>::max()) + 1.0
                                                             : 9223372036854775808.0;
    const double lo = static_cast<double>(std::numeric_limits<T>::min());
    if (!std::isfinite(v) || v != std::floor(v) || v < lo || v >= hi) return std::nullopt;
    return static_cast<T>(v);
  }
  return std::nullopt;
}

}  // namespace travsim
