#pragma once
// Sample sources: an amplifier, an emulator, a file played back. A source
// runs on its own thread and hands each sample instant to a listener with
// its sample counter and the host's monotonic arrival time, and says
// explicitly when samples were lost (a gap), so that no consumer has to
// guess from timing.

#include <atomic>
#include <chrono>
#include <cstdint>
#include <span>
#include <stop_token>
#include <string>
#include <string_view>
#include <vector>

namespace dnfkit::io {

struct ChannelInfo {
  std::string label;
  std::string unit;  ///< SI: "V", "m/s^2", "T", "" for digital inputs
  double full_scale = 0;  ///< largest magnitude the channel can carry (0: unknown)
};

struct SourceFrame {
  std::uint64_t sample = 0;  ///< 0, 1, 2, ... counting lost samples too
  std::chrono::steady_clock::time_point arrival;
  std::span<const double> values;  ///< one per channel, valid during the call
  /// The source's own time stamp of the sample on this host's
  /// lsl::local_clock() (CLOCK_MONOTONIC seconds); 0 when it has none (an
  /// LSL inlet has one: the outlet's, corrected by the time service).
  double timestamp = 0;
};

struct SourceGap {
  std::uint64_t first = 0;  ///< counter of the first lost sample
  std::uint64_t count = 0;
  std::string reason;
  /// False where the source's data keeps breaking (SourceCounters::broken):
  /// bridging such gaps would make a smooth stream of mostly held values,
  /// so a consumer restarts instead.
  bool bridgeable = true;
};

class SourceListener {
 public:
  virtual ~SourceListener() = default;
  virtual void on_frame(const SourceFrame& frame) = 0;
  virtual void on_gap(const SourceGap& gap) = 0;
  /// Connection changes and other news, for the log.
  virtual void on_status(std::string_view /*message*/) {}
};

/// What a source has seen, readable from any thread.
struct SourceCounters {
  std::atomic<std::uint64_t> received{0}, lost{0}, malformed{0}, reconnects{0};
  /// The source's data keeps breaking (an LSL outlet whose framing fails
  /// again and again): its gaps come unbridgeable until it holds again.
  std::atomic<bool> broken{false};
};

class Source {
 public:
  virtual ~Source() = default;
  [[nodiscard]] virtual double fs() const = 0;
  [[nodiscard]] virtual const std::vector<ChannelInfo>& channels() const = 0;
  /// Runs until `stop` is requested or the source ends (a file); returns
  /// normally then. Throws for errors it cannot recover from.
  virtual void run(SourceListener& listener, std::stop_token stop) = 0;
  [[nodiscard]] const SourceCounters& counters() const noexcept { return counters_; }

 protected:
  SourceCounters counters_;
};

}  // namespace dnfkit::io
