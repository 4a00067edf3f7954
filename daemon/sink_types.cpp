#include "sink_types.hpp"

namespace dnfkit::daemon {

// Defined each in its own file under daemon/sinks/.
extern const SinkType lsl_sink_type;
extern const SinkType web_sink_type;
extern const SinkType recording_sink_type;

std::span<const SinkType* const> sink_types() {
  // One line per sink type, in the order they start.
  static constexpr const SinkType* types[] = {
      &lsl_sink_type,
      &web_sink_type,
      &recording_sink_type,
  };
  return types;
}

}  // namespace dnfkit::daemon
