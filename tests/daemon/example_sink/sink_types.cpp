// The daemon's sink table (daemon/sink_types.cpp) with the example's line
// added: linked before the daemon's library, it is the table this test
// binary has, and the library's own is not linked in.

#include "sink_types.hpp"

namespace dnfkit::daemon {

extern const SinkType lsl_sink_type;
extern const SinkType web_sink_type;
extern const SinkType recording_sink_type;
extern const SinkType counting_sink_type;

std::span<const SinkType* const> sink_types() {
  static constexpr const SinkType* types[] = {
      &lsl_sink_type,
      &web_sink_type,
      &recording_sink_type,
      &counting_sink_type,  // the one line
  };
  return types;
}

}  // namespace dnfkit::daemon
