#include "recording_sink.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "dnfkit/dsp/format.hpp"

namespace dnfkit::daemon {

RecordingSink::RecordingSink(std::filesystem::path file, io::RecordingSession::Log log)
    : file_(std::move(file)), log_(std::move(log)) {}

void RecordingSink::start(const StreamDescription& stream) {
  io::RecordingSessionConfig rc{.file = file_, .fs = static_cast<int>(std::lround(stream.fs))};
  rc.channels = io::recorder_channels(stream.raw);
  digital_.clear();
  for (std::size_t k = 0; k < stream.raw.size(); ++k) {
    if (stream.raw[k].unit.empty()) digital_.push_back({k, stream.raw[k].label});
  }
  for (const auto& c : stream.cleaned) rc.channels.push_back(io::cleaned_recorder_channel(c.label));
  width_ = stream.frame_width();
  cleaned_ = stream.cleaned.size();
  row_.resize(stream.raw.size() + cleaned_);
  nan_frame_.assign(width_, std::numeric_limits<double>::quiet_NaN());
  zeros_.assign(stream.raw.size(), 0.0);
  session_.emplace(std::move(rc), log_);
}

const io::SampleQuantiser* RecordingSink::raw_quantiser() const { return session_ ? &session_->quantiser() : nullptr; }

void RecordingSink::write(std::span<const double> raw, std::span<const double> cleaned) {
  std::copy(raw.begin(), raw.end(), row_.begin());
  std::copy_n(cleaned.begin(), cleaned_, row_.begin() + static_cast<std::ptrdiff_t>(raw.size()));
  session_->write(row_);
}

void RecordingSink::frame(const SinkFrame& f) {
  if (!delivered_) {
    // The instants lost before the first sample, now that there is one:
    // no link that never delivered leaves a recording of nothing but
    // zeros, and rows stay counters.
    delivered_ = true;
    for (std::uint64_t k = 0; k < rows_before_first_; ++k) write(zeros_, nan_frame_);
  }
  write(f.raw, f.cleaned);
  for (auto& d : digital_) {
    if (d.onsets.onset(f.raw[d.channel])) session_->annotate(f.sample, d.label + " " + dsp::format_number(d.onsets.code()));
  }
}

void RecordingSink::gap(const SinkGap& g) {
  session_->annotate(g.first, io::gap_annotation(g.count, std::string(g.reason), g.bridged));
  if (g.bridged) {
    for (std::uint64_t k = 0; k < g.count; ++k) write(g.held_raw, g.frames.subspan(k * width_, width_));
  } else if (delivered_) {
    for (std::uint64_t k = 0; k < g.count; ++k) write(g.held_raw, nan_frame_);
  } else {
    rows_before_first_ += g.count;
  }
}

void RecordingSink::note(std::uint64_t sample, const std::string& text) { session_->annotate(sample, text); }

void RecordingSink::status(nlohmann::json& j) const {
  // The recorder's own state: a failed write stops it, not the stream.
  const auto r = session_->status();
  j["recorded_seconds"] = r.seconds_recorded;
  nlohmann::json files = nlohmann::json::array();
  for (const auto& f : r.files) files.push_back(f.string());
  j["recording"] = {{"state", r.recording ? "recording" : "stopped"},
                    {"file", r.file.string()},
                    {"files", files},
                    {"failures", r.failures},
                    {"error", r.error},
                    {"samples_not_recorded", r.samples_not_recorded},
                    {"notes_not_recorded", r.notes_not_recorded}};
  if (r.retry_in_seconds) j["recording"]["retry_in_seconds"] = *r.retry_in_seconds;
  if (!delivered_) j["recording"]["waiting_for_first_sample"] = true;
}

void RecordingSink::stop() { session_->close(); }

}  // namespace dnfkit::daemon
