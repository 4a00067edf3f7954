#pragma once
// A BDF+ file written while recording, for the daemon: one data record per
// second, each written whole with one system call as soon as it is full,
// and the header's record count rewritten after it. A crash (kill -9)
// therefore loses at most the last second and leaves a valid file that
// EDFlib, `dnfkit clean` and MNE (`read_raw_bdf`) open. Gaps and triggers
// go into the "BDF Annotations" signal.
//
// Until the first record is complete the file is FILE.part; a crash before
// then leaves that partial file, never a FILE without data. Nothing is ever
// overwritten: an existing FILE or FILE.part is an error (RecordingExists),
// and the rename into place refuses to replace a file that appeared since.
//
// A failed write (a full disk, a file-size limit) leaves a valid file: it is
// cut back to its last complete record, the recorder closes it and throws
// RecorderFailure; the recorder's own state stays valid whatever throws, and
// every later write() throws std::logic_error. RecordingSession (below) is
// the daemon's way of living with that: it stops, says why, and resumes in a
// new file.
//
// EDFlib writes the header only when the file is closed, so it cannot give
// this guarantee; the writer here keeps to the BDF+ layout that EDFlib
// reads (24-bit samples, "BDF+C", 1 s records).
//
// quantise() returns what a reader will get back for a value (the 24-bit
// step and EDFlib's physical formula), so that a live pipeline can process
// exactly the values on disk.

#include <cstdint>
#include <ctime>
#include <filesystem>
#include <optional>
#include <stdexcept>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "dnfkit/io/source.hpp"

namespace dnfkit::io {

struct RecorderChannel {
  std::string label;
  std::string unit = "uV";  ///< "uV" or "mV" (values given in volts), or a unit taken as is
  double physical_min = -100000, physical_max = 100000;  ///< in `unit`; integers keep the mapping exact
  std::string transducer;  ///< the header's transducer field: where a renamed channel came from
};

/// How a raw source channel is recorded. Volts go in as uV, mV or V,
/// whichever keeps the bound an integer of at most 7 digits (the header's 8
/// characters with the sign), at the full scale plus 0.01 % headroom (1 V
/// when unknown); other units are kept as is, bounds likewise. Digital
/// inputs (no unit) record physical = digital, -8388607..8388607, so that
/// integers stay exact. Every channel's digital range is symmetric, so that
/// 0 (V or otherwise) is recorded exactly.
///
/// Channel types go where EDF readers look for them. Volts keep their bare
/// label (EEG, every reader's default); a sensor in another unit gets the
/// EDF+ type prefix "MISC " (MNE's `infer_types=True` reads it as a misc
/// channel named by the label). Digital inputs: see recorder_channels().
RecorderChannel recorder_channel(const ChannelInfo& source_channel);
/// Every raw source channel as recorder_channel() records it, and a source's
/// one digital input under the name BDF readers take for the trigger channel,
/// "Status" (BioSemi's; MNE types it stim, so `mne.find_events` finds its
/// events), its own label kept in the transducer field. With several digital
/// inputs, or a channel already named "Status" or "trigger", none is renamed.
std::vector<RecorderChannel> recorder_channels(std::span<const ChannelInfo> source_channels);
/// How a cleaned (DNF output) channel is recorded: volts as uV, +-100000.
RecorderChannel cleaned_recorder_channel(const std::string& label);

/// The recording's note of a gap of the link, as the daemon writes it and
/// `dnfkit clean` reads it back: "gap N samples (REASON), bridged" for a gap
/// the chains bridged (the rows hold the last samples), ", restarted" for one
/// after which they restarted.
struct GapNote {
  std::uint64_t count = 0;
  bool bridged = false;
};
std::string gap_annotation(std::uint64_t count, const std::string& reason, bool bridged);
/// The note in an annotation's text, or nothing for other annotations.
std::optional<GapNote> parse_gap_annotation(std::string_view text);
/// Whether an annotation is one the live recording itself writes (a gap, the
/// padding of the last record, where a resumed file continues the stream, a
/// change of the do-no-harm guard), not an event of the experiment.
bool is_recorder_note(std::string_view text);
/// The note of a change of a channel's do-no-harm guard.
std::string guard_annotation(const std::string& channel, const std::string& state);

/// What a recorder writes for a value, and what a reader gets back: the
/// 24-bit step and EDFlib's physical formula, per channel. The recorder and a
/// live pipeline share it, so that the pipeline processes exactly the values
/// on disk, whether or not a file is open.
class SampleQuantiser {
 public:
  explicit SampleQuantiser(const std::vector<RecorderChannel>& channels);
  /// The digital value stored for `value` (NaN is stored as 0).
  [[nodiscard]] std::int32_t digital(std::size_t channel, double value) const;
  /// The value a reader gets back for `value` on `channel` (volts for "uV").
  [[nodiscard]] double quantise(std::size_t channel, double value) const;
  [[nodiscard]] std::size_t channels() const noexcept { return mapping_.size(); }

 private:
  struct Mapping {
    double bitvalue, offset, to_si;
  };
  std::vector<Mapping> mapping_;
};

/// FILE or FILE.part exists already: the recorder never overwrites.
struct RecordingExists : std::runtime_error {
  using std::runtime_error::runtime_error;
};
/// A write or rename failed; the file holds every complete record before it.
struct RecorderFailure : std::runtime_error {
  using std::runtime_error::runtime_error;
};

/// The header of a BDF file left by a recorder that did not close it (a
/// crash): complete records as its header counts them, and whether the file
/// is long enough to hold them. Nothing when it is no BDF of this layout.
struct PartialRecording {
  std::uint64_t records = 0;
  bool complete = false;  ///< the file holds every record the header counts
};
std::optional<PartialRecording> inspect_partial_recording(const std::filesystem::path& file);
/// Renames a crash's FILE.part to `file` unless `file` exists
/// (RecordingExists then; RecorderFailure for other errors).
void finalise_partial_recording(const std::filesystem::path& part, const std::filesystem::path& file);

/// A BDF record holds a whole number of samples: `seconds` long (1 for a
/// whole rate; 250.5 Hz takes 2 s records of 501 samples).
struct RecordLayout {
  std::uint32_t seconds = 1;
  std::size_t samples = 250;
};
/// The shortest record of 1 to kMaxRecordSeconds s holding a whole number
/// of samples at `fs` (BDF and EDF alike; EDFlib's longest is 60 s); throws
/// std::invalid_argument, naming the rate, when none does or the rate is
/// not positive.
RecordLayout record_layout(double fs);
inline constexpr std::uint32_t kMaxRecordSeconds = 60;

struct RecorderConfig {
  std::filesystem::path file;
  double fs = 250;  ///< Hz
  std::vector<RecorderChannel> channels;
  std::string recording = "dnfkitd";
  void validate() const;
};

class LiveRecorder {
 public:
  explicit LiveRecorder(RecorderConfig config);
  ~LiveRecorder();
  LiveRecorder(const LiveRecorder&) = delete;
  LiveRecorder& operator=(const LiveRecorder&) = delete;

  /// The value a reader gets back for `value` on channel c (volts for "uV").
  [[nodiscard]] double quantise(std::size_t channel, double value) const { return quantiser_.quantise(channel, value); }
  [[nodiscard]] const SampleQuantiser& quantiser() const noexcept { return quantiser_; }
  /// One sample instant, one value per channel (NaN is stored as 0).
  /// Throws RecorderFailure when the file cannot take it (the recorder is
  /// closed then), std::logic_error once closed.
  void write(std::span<const double> values);
  /// An annotation at `sample` (sample counter since the start).
  void annotate(std::uint64_t sample, const std::string& text);
  /// Pads the last record with zeros, annotated "no data" over the padding,
  /// and closes the file. A recording that never completed a record is
  /// removed: the file appears (renamed from FILE.part) with its first
  /// record, so that no reader ever finds a file without data.
  void close();
  [[nodiscard]] std::uint64_t records() const noexcept { return records_; }
  [[nodiscard]] std::uint64_t samples() const noexcept { return samples_; }
  /// Where the recording is now: FILE.part before its first record, FILE after.
  [[nodiscard]] std::filesystem::path current_file() const { return renamed_ ? config_.file : partial_file(); }
  [[nodiscard]] const std::filesystem::path& file() const noexcept { return config_.file; }

 private:
  void write_record();
  /// Cuts the file back to its complete records and closes it.
  void abandon() noexcept;
  [[nodiscard]] std::filesystem::path partial_file() const;
  [[nodiscard]] std::int64_t header_bytes() const noexcept;

  RecorderConfig config_;
  RecordLayout layout_;
  SampleQuantiser quantiser_;
  int fd_ = -1;
  bool renamed_ = false;
  std::vector<std::uint8_t> record_;
  std::size_t filled_ = 0;  // samples in the current record
  std::uint64_t records_ = 0, samples_ = 0;
  std::vector<std::pair<std::uint64_t, std::string>> annotations_;
  std::size_t annotation_bytes_ = 0;
  // An annotation at this "sample" is the padding note of the last record.
  static constexpr std::uint64_t kPaddingMark = ~std::uint64_t{0};
  std::size_t padding_from_ = 0;  // the first padded sample of the last record
};

}  // namespace dnfkit::io
