#pragma once
// The recording as a sink: io::RecordingSession's BDF+ files ([record]
// file), the raw channels and then the cleaned ones, gaps and the guard's
// changes as annotations, and the events of the digital inputs (a raw
// channel without a unit, such as the Attys' DIN): each change to a
// non-zero value is an annotation "LABEL VALUE" at its sample ("din 1"),
// which MNE reads as an event (mne.events_from_annotations).
//
// Rows are sample counters from 0. The recording starts with the first
// valid sample: the instants a source lost before it are written when it
// arrives (raw zeros, cleaned nothing), so a link that never delivers
// leaves no file. A bridged gap's rows hold the last raw samples and the
// frames the chains made; a restarted one's the last raw samples and
// nothing in the cleaned channels. Its raw_quantiser() makes the chains
// clean exactly the values on disk.

#include <filesystem>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "dnfkit/io/recording_session.hpp"
#include "dnfkit/dsp/trigger_onsets.hpp"
#include "frame_sink.hpp"

namespace dnfkit::daemon {

class RecordingSink final : public FrameSink {
 public:
  /// `file`: a name or a strftime pattern (io::RecordingSession); the file
  /// opens in start(). `log` takes the session's news.
  RecordingSink(std::filesystem::path file, io::RecordingSession::Log log);

  [[nodiscard]] std::string_view name() const override { return "recording"; }
  void start(const StreamDescription& stream) override;
  void frame(const SinkFrame& frame) override;
  void gap(const SinkGap& gap) override;
  void note(std::uint64_t sample, const std::string& text) override;
  void status(nlohmann::json& counters) const override;
  void stop() override;
  [[nodiscard]] const io::SampleQuantiser* raw_quantiser() const override;

 private:
  // One row: the raw values, then the first cleaned_ values of `cleaned`.
  void write(std::span<const double> raw, std::span<const double> cleaned);

  std::filesystem::path file_;
  io::RecordingSession::Log log_;
  std::optional<io::RecordingSession> session_;
  std::size_t width_ = 0;             // values per streamed frame
  std::size_t cleaned_ = 0;           // of which cleaned channels (the rest: the trigger, not recorded)
  bool delivered_ = false;            // a frame has arrived
  std::uint64_t rows_before_first_ = 0;  // instants lost before it, not yet written
  std::vector<double> row_, nan_frame_, zeros_;
  struct DigitalInput {
    std::size_t channel;
    std::string label;
    dsp::TriggerOnsets onsets;
  };
  std::vector<DigitalInput> digital_;  // the raw channels without a unit
};

}  // namespace dnfkit::daemon
