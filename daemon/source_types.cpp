#include "source_types.hpp"

#include <algorithm>

namespace dnfkit::daemon {

// Defined each in its own file, daemon/sources/NAME.cpp.
extern const SourceType attys_source;
extern const SourceType replay_source;
extern const SourceType lsl_source;

std::span<const SourceType* const> source_types() {
  // One line per source type; messages list them in this order.
  static constexpr const SourceType* types[] = {
      &attys_source,
      &replay_source,
      &lsl_source,
  };
  return types;
}

const SourceType* find_source_type(std::string_view name) {
  const auto types = source_types();
  const auto it = std::find_if(types.begin(), types.end(), [&](const SourceType* t) { return t->name == name; });
  return it == types.end() ? nullptr : *it;
}

}  // namespace dnfkit::daemon
