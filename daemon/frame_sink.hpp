#pragma once
// What the daemon's pipeline hands on: a consumer of the cleaned stream (the
// BDF+ recording, the TCP stream). The pipeline (pipeline.hpp) calls every
// sink alike, on the source's thread and under its lock, so a sink needs no
// lock of its own for what these calls touch; it must not block for long
// (a slow consumer queues or drops, as StreamServer does).
//
// Adding a sink takes one file and one line: sink_types.hpp says which.

#include <chrono>
#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include <nlohmann/json.hpp>

#include "dnfkit/io/source.hpp"

namespace dnfkit::io {
class SampleQuantiser;
}

namespace dnfkit::daemon {

/// The stream every sink gets: what its frames hold.
struct StreamDescription {
  std::string id;  ///< the stream id ([stream] id, or derived from the source and channels)
  double fs = 0;   ///< samples per second
  /// The source's channels, in the order of SinkFrame::raw.
  std::vector<io::ChannelInfo> raw;
  /// The cleaned values, in the order of SinkFrame::cleaned: per configured
  /// channel its DNF output ("Cz"), then each baseline it computes
  /// ("Cz_lms"); full_scale 0.
  std::vector<io::ChannelInfo> cleaned;
  /// Per cleaned value, what computes it: "signal", "reference", "output"
  /// ("dnf" or the baseline's column) and "filter", the chain's settings as
  /// the metadata reply gives them.
  std::vector<nlohmann::json> cleaned_settings;
  /// The source channel streamed after the cleaned values ([stream] trigger).
  std::optional<io::ChannelInfo> trigger;
  /// Values per streamed frame: the cleaned ones and the trigger.
  [[nodiscard]] std::size_t frame_width() const noexcept { return cleaned.size() + (trigger ? 1 : 0); }
};

/// One sample instant.
struct SinkFrame {
  std::uint64_t sample = 0;  ///< the source's counter: 0, 1, 2, ... counting lost samples too
  std::chrono::steady_clock::time_point arrival;  ///< at the source, on the host's monotonic clock
  /// The source's own time stamp on lsl::local_clock() seconds (an LSL
  /// inlet's), 0 when it has none (io::SourceFrame::timestamp).
  double timestamp = 0;
  /// The source's values as the chains cleaned them: as a recording stores
  /// them when a sink records (FrameSink::raw_quantiser), else as received.
  std::span<const double> raw;
  /// The streamed frame: StreamDescription::cleaned, then the trigger.
  std::span<const double> cleaned;
  /// Per configured channel, what its DNF subtracted (the remover), in the
  /// chains' order.
  std::span<const double> removers;
};

/// Samples lost by the source, as the pipeline handled them (one decision
/// for every sink): up to [source] bridge_seconds after a valid sample the
/// chains bridge the gap, holding the last samples without learning; a
/// longer gap, or one before the first sample, restarts them.
struct SinkGap {
  std::uint64_t first = 0;  ///< counter of the first lost sample
  std::uint64_t count = 0;
  std::string_view reason;  ///< the source's ("drop", "stall", ...)
  bool bridged = false;     ///< bridged, else restarted
  /// The raw values held over the gap: the last frame's (zeros before the first).
  std::span<const double> held_raw;
  /// Bridged: the `count` frames the chains made for it, one after the
  /// other (count x frame_width values). Restarted: empty; every lost
  /// instant stands for a frame of NaN.
  std::span<const double> frames;
};

class FrameSink {
 public:
  virtual ~FrameSink() = default;
  /// For the log ("recording", "stream").
  [[nodiscard]] virtual std::string_view name() const = 0;
  /// Before the first frame. May throw: the daemon does not start then (an
  /// operator is there to see it, and nothing is lost yet).
  virtual void start(const StreamDescription& stream) = 0;
  virtual void frame(const SinkFrame& frame) = 0;
  virtual void gap(const SinkGap& gap) = 0;
  /// News at a stream sample that a sink may keep beside its frames (a
  /// change of a channel's do-no-harm guard, as an annotation's text).
  virtual void note(std::uint64_t /*sample*/, const std::string& /*text*/) {}
  /// Adds the sink's counters to the metadata's `counters` object.
  virtual void status(nlohmann::json& /*counters*/) const {}
  /// After the last frame (the recording pads and closes its file).
  virtual void stop() {}
  /// After stop(), outside the pipeline's lock: waits for the sink's own
  /// threads (which may be asking the pipeline for its status).
  virtual void join() {}
  /// The values this sink stores for the raw channels, when it stores them
  /// with fewer digits than it gets (a BDF's 24-bit steps). The pipeline
  /// then cleans those values, so that the stored file reproduces the
  /// stream (`dnfkit clean` on the recording). Asked after start(); at
  /// most one sink may have one.
  [[nodiscard]] virtual const io::SampleQuantiser* raw_quantiser() const { return nullptr; }
};

}  // namespace dnfkit::daemon
