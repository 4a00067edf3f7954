#pragma once
// The streamed frames as a Lab Streaming Layer outlet ([lsl]), so
// that LabRecorder, OpenViBE, MNE-LSL, ... read the cleaned stream:
//
//  - the data outlet: the TCP stream's values in its order (each cleaned
//    value, then the trigger), at the nominal rate fs, double64 or float32;
//    desc/channels gives each channel's label, unit (LSL's spelling:
//    "volts", "microvolts"), type ("EEG", "Trigger") and, for the cleaned
//    ones, <dnf> with the settings of the chain that computes it;
//  - the markers outlet (type "Markers", name + "-markers", source_id +
//    "-markers"): "trigger V" when the trigger changes to a non-zero V, the
//    gaps as the recording annotates them ("gap N samples (REASON),
//    bridged"), and the do-no-harm guard's notes.
//
// Timestamps are lsl::local_clock() seconds (CLOCK_MONOTONIC, liblsl's
// clock): the source's own when it has one (an LSL inlet), else the
// frame's arrival at the source (frames read together from a link share
// it, as with liblsl drivers that stamp each sample on arrival). They are
// checked against the sample clock (dsp::StampClock): a stamp
// off it by more than 0.25 s, or non-finite, is replaced by the clock and
// counted (status lsl.stamps_replaced; a marker when a run of them
// starts), so that one glitch costs one stamp; a source clock that steps
// for good is followed after 2 s (lsl.clock_reanchored, a marker with the
// step). With [lsl] dejitter (the default) every stamp is the fitted
// clock's: the chunks' shared arrival times spread out at 1/fs. A bridged
// gap's frames go out too, one per lost instant, stamped at 1/fs steps
// after the last frame, so that an inlet gets one sample per sample
// instant as a TCP client does; a restarted gap sends no frames (the
// timestamps jump, and a marker says why), as the TCP stream with sample
// counters. Stamps never decrease but at a re-anchor: a frame that arrived
// before the last bridged stamp takes that stamp.
//
// LslOutlet::push never waits for an inlet: a slow inlet loses its oldest
// samples (counted under "dropped"), the daemon goes on.

#include <memory>
#include <optional>
#include <vector>

#include <filesystem>
#include <string>

#include "dnfkit/dsp/stamp_clock.hpp"
#include "dnfkit/dsp/trigger_onsets.hpp"
#include "dnfkit/lsl/config.hpp"
#include "dnfkit/lsl/outlet.hpp"
#include "dnfkit/lsl/stream_info.hpp"
#include "frame_sink.hpp"
#include "sink_types.hpp"

namespace dnfkit::daemon {

/// [lsl]: the streamed frames as a Lab Streaming Layer outlet, with a
/// second outlet of markers (lsl_sink.hpp).
struct LslSinkSettings final : SinkSettings {
  bool enabled = false;
  std::string name = "dnfkit";  ///< the markers' outlet: name + "-markers"
  std::string type = "EEG";
  /// Stable across restarts, so that inlets recover by themselves: the
  /// stream id unless given (the markers': source_id + "-markers").
  std::string source_id;
  lsl::ChannelFormat channel_format = lsl::ChannelFormat::double64;  ///< or float32
  /// Sockets on 127.0.0.1 only, as the TCP stream's default: other
  /// machines neither find nor reach the outlets.
  bool loopback_only = true;
  /// The data outlet's stamps on the fitted sample clock (dsp::StampClock),
  /// not as the source gave them: a regular stream's jitter removed. Either
  /// way a stamp off the clock (a glitch) is replaced.
  bool dejitter = true;
  /// [lsl] config: an lsl_api.cfg (ports, SessionID, the scope) read when
  /// the configuration is; empty: liblsl's defaults.
  std::filesystem::path api_file;
  lsl::LslConfig api;

  [[nodiscard]] std::string summary() const override;
  /// The outlets when enabled, else nothing.
  [[nodiscard]] std::unique_ptr<FrameSink> make(const SinkContext& context) const override;
};



class LslSink final : public FrameSink {
 public:
  explicit LslSink(LslSinkSettings settings);

  [[nodiscard]] std::string_view name() const override { return "lsl"; }
  /// Builds both outlets (binds their sockets); throws when it cannot.
  void start(const StreamDescription& stream) override;
  void frame(const SinkFrame& frame) override;
  void gap(const SinkGap& gap) override;
  void note(std::uint64_t sample, const std::string& text) override;
  /// Adds "lsl": the outlets' names, inlets connected, samples pushed and
  /// dropped (over all inlets), markers pushed, stamps replaced and the
  /// clock's re-anchors.
  void status(nlohmann::json& counters) const override;

  /// The outlets' descriptions, for the tests (valid after start()).
  [[nodiscard]] const lsl::LslOutlet& data() const { return *data_; }
  [[nodiscard]] const lsl::LslOutlet& markers() const { return *markers_; }

 private:
  // Stamp of sample `sample`, counted from the last frame's.
  [[nodiscard]] double stamp_of(std::uint64_t sample) const;
  void push_marker(const std::string& text, double timestamp);
  // One streamed frame, and its trigger's marker when it rises.
  void push_frame(std::span<const double> values, double stamp);

  LslSinkSettings settings_;
  double fs_ = 0;
  std::size_t width_ = 0;
  bool has_trigger_ = false;
  std::unique_ptr<lsl::LslOutlet> data_, markers_;
  // The last frame's counter and stamp: gaps and notes are stamped from it.
  std::optional<std::uint64_t> last_sample_;
  double last_stamp_ = 0;
  std::optional<dsp::StampClock> clock_;
  bool replacing_ = false;  // the last frame's stamp was replaced
  dsp::TriggerOnsets trigger_;  // the frames' trigger events
};

/// The outlet's configuration for `stream`: channels, units, types, desc.
lsl::LslOutletConfig lsl_outlet_config(const LslSinkSettings& settings, const StreamDescription& stream);

/// LSL's spelling of a unit ("V" -> "volts", "uV" -> "microvolts"); others as given.
std::string lsl_unit(std::string_view unit);

}  // namespace dnfkit::daemon
