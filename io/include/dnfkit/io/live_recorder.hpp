#pragma once
// A BDF+ file written while recording, for the daemon: one data record per
// second, each written whole with one system call as soon as it is full,
// and the header's record count rewritten after it. A crash (kill -9)
// therefore loses at most the last second and leaves a valid file that
// EDFlib, `dnfkit clean` and MNE (`read_raw_bdf`) open. Gaps and triggers
// go into the "BDF Annotations" signal.
//
// Until the first record is complete the file is FILE.part; a crash before
// then leaves that partial file, never a FILE without data.
//
// EDFlib writes the header only when the file is closed, so it cannot give
// this guarantee; the writer here keeps to the BDF+ layout that EDFlib
// reads (24-bit samples, "BDF+C", 1 s records).
//
// quantise() returns what a reader will get back for a value (the 24-bit
// step and EDFlib's physical formula), so that a live pipeline can process
// exactly the values on disk.

#include <cstdint>
#include <filesystem>
#include <optional>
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
};

/// How a raw source channel is recorded. Volts go in as uV, mV or V,
/// whichever keeps the bound an integer of at most 7 digits (the header's 8
/// characters with the sign), at the full scale plus 0.01 % headroom (1 V
/// when unknown); other units are kept as is, bounds likewise. Digital
/// inputs (no unit) record physical = digital, -8388607..8388607, so that
/// integers stay exact. Every channel's digital range is symmetric, so that
/// 0 (V or otherwise) is recorded exactly.
RecorderChannel recorder_channel(const ChannelInfo& source_channel);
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

struct RecorderConfig {
  std::filesystem::path file;
  int fs = 250;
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
  [[nodiscard]] double quantise(std::size_t channel, double value) const;
  /// One sample instant, one value per channel (NaN is stored as 0).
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

 private:
  void write_record();
  [[nodiscard]] std::filesystem::path partial_file() const;

  struct Mapping {
    double bitvalue, offset, to_si;
  };
  RecorderConfig config_;
  std::vector<Mapping> mapping_;
  int fd_ = -1;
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
