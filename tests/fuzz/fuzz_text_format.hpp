#pragma once
// The dnf text formats (dnf/README.md) promise that a saved object loads
// back exactly; so whatever a loader accepts must save, load and save
// again to the same text. A failure of the second load is a finding too.

#include <sstream>
#include <string>
#include <string_view>

#include "fuzz_support.hpp"

namespace dnfkit::fuzz {

template <class Saved>
std::string saved_text(const Saved& object) {
  std::ostringstream out;
  object.save(out);
  return out.str();
}

/// Loads `input` with Saved::load; when it is accepted, checks the round trip.
template <class Saved>
void check_load_round_trip(std::string_view input) {
  const auto loaded = parsed([&] {
    std::istringstream in{std::string(input)};
    return Saved::load(in);
  });
  if (!loaded) return;
  const std::string saved = saved_text(*loaded);
  std::istringstream again(saved);
  check(saved_text(Saved::load(again)) == saved, "what was loaded saves and loads back to the same text");
}

}  // namespace dnfkit::fuzz
