#pragma once
// A Lab Streaming Layer stream as a source: any amplifier with an LSL
// driver (liblsl outlets and others that speak protocol 1.10).
//
// The constructor resolves the query and reads the stream's fullinfo, so
// that fs() and channels() are known before run(): the nominal rate is fs
// (irregular streams and string streams are refused with a message), the
// channels are desc/channels/channel/label (else channel1..N, which the
// daemon also reaches by position). With to_volts, channels in a voltage
// unit (microvolts, uV, millivolts, mV, volts, V, nanovolts, nV) are
// delivered in volts (unit "V"), others as sent with their unit.
//
// run() connects (LSL:streamfeed/110, the test patterns checked) and
// delivers each sample with its arrival time and its timestamp corrected
// to this host's lsl::local_clock() by the time service (LSL:timedata
// waves every 2 s, the offset of the least round trip). A broken
// connection, a malformed sample or a silence of watchdog_seconds is an
// outage: the source resolves the stream again by its source_id (with
// name, type, channel count and format, as liblsl inlets recover) and
// reconnects to it, or to the same outlet, and reports the outage as one
// gap when the samples flow again (its length from the timestamps when
// they agree with the host clock to within 1 s or half the outage, else
// from the host clock). Status messages say what happens. Within a
// connection LSL carries no sample counter, so losses inside the outlet
// are not seen.

#include <atomic>
#include <string>
#include <vector>

#include "dnfkit/lsl/config.hpp"
#include "dnfkit/lsl/stream_info.hpp"
#include "dnfkit/io/source.hpp"

namespace dnfkit::lsl {

struct LslInletConfig {
  /// Which stream: "name='Amp'", "type='EEG' and source_id='X'", ... (the
  /// subset of query.hpp). Exactly one stream may match.
  std::string query;
  LslConfig lsl;                       ///< where to look; load_lsl_config() reads liblsl's file
  double resolve_timeout_seconds = 10;  ///< how long the constructor looks
  double watchdog_seconds = 2;         ///< no sample for this long (and 10 periods): an outage
  double buffer_seconds = 10;          ///< Max-Buffer-Length asked of the outlet
  double reconnect_seconds = 0.5;      ///< between attempts
  bool to_volts = true;
  /// Throws std::invalid_argument naming the bad field.
  void validate() const;
};

class LslInletSource final : public io::Source {
 public:
  /// Throws std::invalid_argument for a bad configuration or query,
  /// std::runtime_error when no stream or several match within the
  /// timeout, or the stream cannot be a source (irregular rate, strings).
  explicit LslInletSource(LslInletConfig config);
  [[nodiscard]] double fs() const override { return fs_; }
  [[nodiscard]] const std::vector<io::ChannelInfo>& channels() const override { return channels_; }
  /// Reconnects after outages; an exception from the listener ends run()
  /// and is rethrown.
  void run(io::SourceListener& listener, std::stop_token stop) override;

  /// The stream's fullinfo as resolved at construction.
  [[nodiscard]] const lsl::StreamInfo& info() const noexcept { return info_; }
  /// The frame being delivered (valid in on_frame, on the source's thread):
  /// its timestamp on this host's clock, and as the outlet sent it.
  [[nodiscard]] double last_timestamp() const noexcept { return last_timestamp_; }
  [[nodiscard]] double last_source_timestamp() const noexcept { return last_source_timestamp_; }
  /// Seconds added to the outlet's timestamps (any thread; 0 before the
  /// first time wave), and the round trip it was measured with.
  [[nodiscard]] double time_correction() const noexcept { return correction_.load(); }
  [[nodiscard]] double time_uncertainty() const noexcept { return uncertainty_.load(); }

  struct Session;

 private:
  LslInletConfig config_;
  lsl::StreamInfo info_;
  double fs_ = 0;
  std::vector<io::ChannelInfo> channels_;
  std::vector<double> scale_;  // per channel: to volts, or 1
  double last_timestamp_ = 0, last_source_timestamp_ = 0;
  std::atomic<double> correction_{0.0}, uncertainty_{0.0};
};


}  // namespace dnfkit::lsl
