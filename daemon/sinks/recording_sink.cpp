#include "sinks/recording_sink.hpp"

#include <algorithm>
#include <cmath>
#include <ctime>
#include <limits>

#include "config.hpp"
#include "dnfkit/dsp/format.hpp"

namespace dnfkit::daemon {

RecordingSink::RecordingSink(std::filesystem::path file, io::RecordingSession::Log log)
    : file_(std::move(file)), log_(std::move(log)) {}

void RecordingSink::start(const StreamDescription& stream) {
  io::RecordingSessionConfig rc{.file = file_, .fs = stream.fs};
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

namespace {

constexpr std::string_view keys[] = {"file"};

// [record] file: the recording's name, or a pattern with the start time
// (%Y%m%d-%H%M%S, io::RecordingSession); none: no recording.
struct RecordingSettings final : SinkSettings {
  std::filesystem::path file;

  [[nodiscard]] std::string summary() const override { return file.empty() ? "off" : file.string(); }
  [[nodiscard]] std::unique_ptr<FrameSink> make(const SinkContext& context) const override {
    if (file.empty()) return nullptr;
    return std::make_unique<RecordingSink>(file, context.log);
  }
  // A BDF record holds whole samples: 250.5 Hz takes 2 s records, an odd
  // rate that no record of up to 60 s fits is refused before it starts.
  void check(const DaemonConfig& config, const StreamDescription& stream) const override {
    if (file.empty()) return;
    try {
      (void)io::record_layout(stream.fs);
    } catch (const std::invalid_argument& e) {
      throw std::runtime_error(config.where("record.file") + ": the source's rate: " + e.what());
    }
  }
};

std::unique_ptr<SinkSettings> read(const toml::table* rec, const pipeline::TomlReader& r, const DaemonConfig& c) {
  auto s = std::make_unique<RecordingSettings>();
  if (!rec) return s;
  const auto f = r.string(*rec, "record.", "file");
  if ((!f || f->empty()) && c.chains.empty()) {
    r.fail(rec, "record.file", "missing (a .bdf file to write, or chains = a file for the trained chains)");
  }
  if (!f) return s;
  const auto* at = rec->get("file");
  if (f->empty()) r.fail(at, "record.file", "must name a .bdf file");
  s->file = writable_path(*f, c.file, at, r, "record.file");
  std::filesystem::path first;
  try {
    first = io::expand_recording_name(s->file, std::time(nullptr));
  } catch (const std::invalid_argument& e) {
    r.fail(at, "record.file", e.what());
  }
  if (first.extension() != ".bdf") r.fail(at, "record.file", "must end in .bdf (BDF+, 24 bit)");
  if (std::filesystem::is_directory(first)) {
    r.fail(at, "record.file", first.string() + " is a directory (give a file name in it)");
  }
  return s;
}

}  // namespace

extern const SinkType recording_sink_type{.table = "record", .title = "recording", .keys = keys, .read = read};

}  // namespace dnfkit::daemon
