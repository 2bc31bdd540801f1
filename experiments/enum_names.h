#pragma once

#include <array>
#include <cstddef>

namespace canopy::experiments {

/// One value of an enum with its name in a scenario file.
template <class E>
struct EnumName {
  const char* name;
  E value;
};

/// The name of `value` in `names` ("" when absent).
template <class E, std::size_t N>
constexpr const char* NameOf(E value, const std::array<EnumName<E>, N>& names) {
  for (const EnumName<E>& n : names) {
    if (n.value == value) return n.name;
  }
  return "";
}

}  // namespace canopy::experiments
