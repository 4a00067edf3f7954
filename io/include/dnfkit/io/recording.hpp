#pragma once
// Multi-channel recordings in the file formats `dnfkit clean` reads and
// writes, chosen by extension:
//   .edf / .bdf              EDF+/BDF+ via EDFlib (uV and mV scaled to volts;
//                            annotations become events)
//   .vhdr                    BrainVision (io/brainvision.hpp: .vhdr, .vmrk, .eeg)
//   .xdf                     XDF, LabRecorder's (io/xdf.hpp; read only)
//   .wav .flac .ogg .aiff .au .caf   via libsndfile
//   anything else            a text table (io/table.hpp)

#include <cstddef>
#include <filesystem>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace dnfkit::io {

struct Event {
  std::size_t sample = 0;
  std::string text;
};

/// The label of a text table's time column (seconds), as `dnfkit clean` writes it.
inline constexpr std::string_view time_column_label = "time";

/// When a recording started, as EDF+'s header keeps it (the clock of the
/// amplifier's computer; EDF keeps no time zone).
struct StartTime {
  int year = 1985, month = 1, day = 1, hour = 0, minute = 0, second = 0;
  long long subsecond = 0;  ///< 100 ns units, below 10'000'000
  bool operator==(const StartTime&) const = default;
};

/// The unit of a channel in volts (EDF's uV and mV are read into it).
inline constexpr std::string_view volts = "V";

struct Recording {
  double fs = 0.0;  ///< the rate the file's header gives (EDF/BDF, audio); 0 for text tables
  /// A text table with a "time" column: the rate its uniform steps give
  /// (from the whole span, so that the steps' rounding averages out).
  /// Steps may differ from the first by 1 %: enough for times written with
  /// few digits, far below a dropped or repeated sample (100 %).
  std::optional<double> time_column_fs;
  /// Why a text table's "time" column gives no rate, for a message that
  /// ends with how to give it: "FILE:LINE: the time column is not uniform
  /// (step 0.008 s after 1.2 s; the first step is 0.004 s), so it gives no
  /// sampling rate". Empty when it gives one or there is no time column.
  std::string time_column_problem;
  std::vector<std::string> labels;
  std::vector<std::vector<double>> channels;  ///< [channel][sample]
  std::vector<Event> events;
  /// Each channel's unit: "V" (io::volts: its samples in volts), or what the
  /// file says for any other ("" for a trigger or a counter, "g" for an
  /// accelerometer), its samples as the file has them. Empty, or shorter
  /// than `channels`: the rest in volts.
  std::vector<std::string> units;
  /// When the recording started, where the file says (EDF/BDF).
  std::optional<StartTime> start;
  [[nodiscard]] std::string_view unit(std::size_t channel) const noexcept {
    return channel < units.size() ? std::string_view(units[channel]) : volts;
  }
  /// Text tables: the 1-based line of each sample in the file, for error
  /// messages. Empty for other formats.
  std::vector<std::size_t> lines;
  /// "FILE:LINE" for a text table, "FILE: sample N" otherwise.
  [[nodiscard]] std::string where(const std::filesystem::path& file, std::size_t sample) const;

  [[nodiscard]] std::size_t samples() const noexcept { return channels.empty() ? 0 : channels.front().size(); }
};

enum class FileKind { text, audio, edf, bdf, brainvision, xdf };
FileKind file_kind(const std::filesystem::path& file);

/// What a file with several streams needs to be read as one recording.
struct ReadOptions {
  std::string stream;  ///< XDF: the stream's name (empty: the first EEG stream)
};
Recording read_recording(const std::filesystem::path& file, const ReadOptions& options = {});
/// What read_recording does for a text table: the rate of its "time" column
/// into r.time_column_fs, or why it gives none into r.time_column_problem
/// (at the first line where the steps stop being uniform). Also for the
/// rows of a table read as it streams (io::TableReader's first block).
void infer_rate_from_time_column(const std::filesystem::path& file, Recording& r);

/// The files in `folder` whose names end in `extension` (".tsv"), sorted by
/// name; empty when there are none. Throws when the folder cannot be read.
std::vector<std::filesystem::path> files_in(const std::filesystem::path& folder, const std::string& extension);

/// Writes atomically (temporary file, then rename). EDF/BDF store the
/// channels in volts in uV and the others in their units, with their labels,
/// the start time and the events as annotations; audio stores doubles in
/// WAV (exact) and 24-bit integers in FLAC (full scale 1 V); text stores a
/// header row of the labels, and of the events only the recorder's notes
/// (gaps: io::is_recorder_note), each a comment line "# TEXT" before its row.
void write_recording(const std::filesystem::path& file, const Recording& recording);

}  // namespace dnfkit::io
