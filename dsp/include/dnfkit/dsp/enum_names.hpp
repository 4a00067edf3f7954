#pragma once
// Enums spelled by name in files, flags and messages: one table per enum
// gives both directions, and an unknown name an error listing the known ones.

#include <array>
#include <cstddef>
#include <stdexcept>
#include <string>
#include <string_view>

namespace dnfkit::dsp {

template <class E>
struct EnumName {
  E value;
  std::string_view name;
};

/// The value called `name`; otherwise std::invalid_argument
/// "unknown WHAT 'NAME' (expected a, b or c)".
template <class E, std::size_t N>
E from_name(const std::array<EnumName<E>, N>& names, std::string_view name, std::string_view what) {
  for (const auto& n : names) {
    if (n.name == name) return n.value;
  }
  std::string expected;
  for (std::size_t i = 0; i < N; ++i) {
    expected += (i == 0 ? "" : i + 1 == N ? " or " : ", ") + std::string(names[i].name);
  }
  throw std::invalid_argument("unknown " + std::string(what) + " '" + std::string(name) + "' (expected " + expected + ")");
}

/// The name of `value` ("?" for a value outside the table).
template <class E, std::size_t N>
std::string name_of(const std::array<EnumName<E>, N>& names, E value) {
  for (const auto& n : names) {
    if (n.value == value) return std::string(n.name);
  }
  return "?";
}

}  // namespace dnfkit::dsp
