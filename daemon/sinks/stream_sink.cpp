#include "sinks/stream_sink.hpp"

#include <limits>

#include "pipeline.hpp"

namespace dnfkit::daemon {

void StreamSink::start(const StreamDescription& stream) {
  nan_frame_.assign(stream.frame_width(), std::numeric_limits<double>::quiet_NaN());
}

void StreamSink::frame(const SinkFrame& f) { server_.publish(f.sample, f.cleaned); }

void StreamSink::gap(const SinkGap& g) {
  if (g.bridged) {
    if (!g.frames.empty()) server_.publish_burst(g.first, g.frames);
  } else if (!counter_) {
    server_.publish_repeated(g.first, nan_frame_, g.count);
  }
}

nlohmann::json stream_clients(const StreamServer& server) {
  auto clients = nlohmann::json::array();
  for (const auto& c : server.clients()) {
    clients.push_back({{"id", c.id}, {"peer", c.peer}, {"sent", c.sent}, {"dropped", c.dropped}, {"queued", c.queued}});
  }
  return clients;
}

nlohmann::json stream_metadata(const DaemonConfig& config, Pipeline& pipeline, const StreamServer& server) {
  auto j = pipeline.metadata();
  j["frame"] = {{"counter", config.counter}, {"value_type", "float64 little endian"}, {"preamble_bytes", 32}};
  j["clients"] = stream_clients(server);
  j["frames_dropped_for_slow_clients"] = server.frames_dropped();
  j["connections"] = server.connections();
  return j;
}

}  // namespace dnfkit::daemon
