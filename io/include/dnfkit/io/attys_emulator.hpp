#pragma once
// The device side of the Attys protocol over a pseudo-terminal, for tests
// and for running the daemon without hardware: the command parser with
// OK/ERR, power-on defaults (streaming at once, text mode, 125 Hz), rates,
// gains, text and base64 modes, both frame layouts, the firmware's stale
// 500 Hz timestamp as an option, and faults on request. It plays any signal
// at real-time pace.

#include <cstdint>
#include <filesystem>
#include <functional>
#include <optional>
#include <stop_token>
#include <string>

#include "dnfkit/io/attys_protocol.hpp"

namespace dnfkit::io {

struct AttysFaults {
  double drop = 0.0;        ///< probability that a line is not sent
  double truncate = 0.0;    ///< ... that it is cut short
  double lf_only = 0.0;     ///< ... that it ends in LF without CR
  double garbage = 0.0;     ///< ... that random bytes precede it
  std::optional<double> stall_at;   ///< s after streaming starts: stop sending ...
  double stall_seconds = 3.0;       ///< ... for this long (samples still counted)
  std::optional<double> disconnect_at;  ///< s: close the pty, offer a new one after 0.5 s
  /// s: from here, for late_seconds, lines are held back and then sent at
  /// once (a host or link that delivers late: nothing is lost).
  std::optional<double> late_at;
  double late_seconds = 1.5;
  std::uint64_t seed = 1;
};

struct AttysEmulatorConfig {
  /// The signal, in volts, of sample n: {ch1, ch2}; DIN bits from `din`.
  std::function<std::pair<double, double>(std::uint64_t)> signal;
  std::function<int(std::uint64_t)> din;  ///< bit 0 DIN0, bit 1 DIN1; may be empty
  /// A symlink kept pointing at the current pty slave (stable across disconnects).
  std::filesystem::path link;
  bool stale_500hz_timestamp = true;  ///< the published firmware's behaviour
  AttysFaults faults;
  /// Called after each line is written with the first sample it carries
  /// (for latency measurements); may be empty.
  std::function<void(std::uint64_t sample)> on_emit;
};

struct AttysEmulatorCounters {
  std::uint64_t lines = 0, dropped = 0, truncated = 0, lf_only = 0, garbage = 0, commands = 0, errors = 0;
};

class AttysEmulator {
 public:
  explicit AttysEmulator(AttysEmulatorConfig config);
  ~AttysEmulator();
  AttysEmulator(const AttysEmulator&) = delete;
  AttysEmulator& operator=(const AttysEmulator&) = delete;
  /// Creates the pty and the link; returns the slave's path.
  std::filesystem::path open();
  /// Serves until stop is requested.
  void run(std::stop_token stop);
  [[nodiscard]] const AttysEmulatorCounters& counters() const noexcept { return counters_; }
  [[nodiscard]] std::uint64_t samples() const noexcept { return sample_; }

 private:
  void handle_command(const std::string& line);
  void send(const std::string& text);
  void emit_sample();
  void close_pty();

  AttysEmulatorConfig config_;
  int master_ = -1, slave_ = -1;
  std::filesystem::path slave_path_;
  // Device state.
  bool streaming_ = true, binary_ = false, ok_enabled_ = true;
  attys::Rate rate_ = attys::Rate::hz125;
  int gain1_ = 1, gain2_ = 1, accel_range_ = 3;
  std::size_t held_oks_ = 0;
  std::string command_;
  std::uint64_t sample_ = 0;
  std::uint8_t timestamp_ = 0, stale_timestamp_ = 0;
  AttysEmulatorCounters counters_;
};

}  // namespace dnfkit::io
