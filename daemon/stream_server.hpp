#pragma once
// The TCP outputs of dnfkitd, on one Boost.Asio thread:
//  - the data port: on connect the 32-byte preamble of
//    ../shared/docs/stream-protocol.md, then one frame of float64 LE per
//    sample instant (optionally preceded by a uint64 LE sample counter);
//  - the metadata port: line-oriented JSON, one request per line
//    ({"request": "metadata"} or {"request": "status"}), one reply per line.
// Clients beyond loopback (or everywhere, when a token is set) must first
// send the shared token as a line, within [stream] auth_seconds; until then
// they wait outside the clients (Admission) and hold no slot. Each
// client has a bounded queue; a slow one loses its oldest frames (counted)
// or is disconnected, as configured; the acquisition thread never waits.

#include <atomic>
#include <cstdint>
#include <functional>
#include <memory>
#include <span>
#include <string>

#include <nlohmann/json.hpp>

#include "config.hpp"

namespace dnfkit::daemon {

struct ClientStats {
  std::uint64_t id = 0;
  std::string peer;
  std::uint64_t sent = 0, dropped = 0;
  std::size_t queued = 0;
};

class StreamServer {
 public:
  /// metadata() is called on the server thread to answer requests.
  StreamServer(const DaemonConfig& config, double fs, std::size_t channels, std::function<std::string()> metadata);
  ~StreamServer();
  StreamServer(const StreamServer&) = delete;
  StreamServer& operator=(const StreamServer&) = delete;

  /// Any thread: queues one frame for every client. Never blocks.
  void publish(std::uint64_t sample, std::span<const double> values);
  /// Consecutive frames from `first` on, values.size() / channels of them,
  /// produced at once (a gap): every client queues the whole burst on top of
  /// its bound, so that a fast client loses neither frames nor its link.
  void publish_burst(std::uint64_t first, std::span<const double> values);
  /// One frame `copies` times over, as a burst (a restart's NaN frames on a
  /// stream without counters): one queue entry per client however many, so
  /// that a long outage at a high rate costs no memory. Throws
  /// std::logic_error on a stream with counters (its frames differ).
  void publish_repeated(std::uint64_t first, std::span<const double> values, std::uint64_t copies);
  /// Runs the server (and the signals' handling) until stop(): `on_signal`
  /// is called on SIGINT or SIGTERM, `on_hangup` on every SIGHUP, on the
  /// server's thread.
  void run(std::function<void()> on_signal, std::function<void()> on_hangup = {});
  void stop();
  [[nodiscard]] std::vector<ClientStats> clients() const;
  [[nodiscard]] std::uint64_t frames_dropped() const noexcept;
  [[nodiscard]] std::size_t client_count() const;
  /// Per port: connections waiting for their token, admitted, timed out,
  /// refused, evicted (Admission::counters), and refused for want of a slot.
  [[nodiscard]] nlohmann::json connections() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace dnfkit::daemon
