#pragma once
// The TCP stream as a sink: every frame to every client of a StreamServer,
// and the metadata reply the server gives.
//
// A gap's frames go to every client as one burst (StreamServer::
// publish_burst), so that a gap never costs a fast client frames or its
// connection: a bridged gap's frames, and for a restart one NaN frame per
// lost instant when frames carry no counter (so that counting frames stays
// counting samples; those identical frames are queued as one entry per
// client, StreamServer::publish_repeated, so a long outage at a high rate
// costs no memory); with counters a restart sends nothing (the counter
// jumps).

#include "config.hpp"
#include "frame_sink.hpp"
#include "stream_server.hpp"

namespace dnfkit::daemon {

class Pipeline;

class StreamSink final : public FrameSink {
 public:
  /// `server` outlives the sink; `counter`: [stream] counter.
  StreamSink(StreamServer& server, bool counter) : server_(server), counter_(counter) {}

  [[nodiscard]] std::string_view name() const override { return "stream"; }
  void start(const StreamDescription& stream) override;
  void frame(const SinkFrame& frame) override;
  void gap(const SinkGap& gap) override;

 private:
  StreamServer& server_;
  bool counter_;
  std::vector<double> nan_frame_;  // a restart's frame without counters
};

/// The metadata port's reply: the pipeline's metadata and the stream's
/// frame layout, clients and connections.
nlohmann::json stream_metadata(const DaemonConfig& config, Pipeline& pipeline, const StreamServer& server);
/// The stream's clients, as the metadata lists them.
nlohmann::json stream_clients(const StreamServer& server);

}  // namespace dnfkit::daemon
