#pragma once
// Multi-channel recordings in the file formats `dnfkit clean` reads and
// writes, chosen by extension:
//   .edf / .bdf              EDF+/BDF+ via EDFlib (uV and mV scaled to volts;
//                            annotations become events)
//   .wav .flac .ogg .aiff .au .caf   via libsndfile
//   anything else            a text table (io/table.hpp)

#include <cstddef>
#include <filesystem>
#include <string>
#include <vector>

namespace dnfkit::io {

struct Event {
  std::size_t sample = 0;
  std::string text;
};

struct Recording {
  double fs = 0.0;  ///< 0 when the file does not carry a rate (text tables)
  std::vector<std::string> labels;
  std::vector<std::vector<double>> channels;  ///< [channel][sample]
  std::vector<Event> events;
  /// Text tables: the 1-based line of each sample in the file, for error
  /// messages. Empty for other formats.
  std::vector<std::size_t> lines;
  /// "FILE:LINE" for a text table, "FILE: sample N" otherwise.
  [[nodiscard]] std::string where(const std::filesystem::path& file, std::size_t sample) const;

  [[nodiscard]] std::size_t samples() const noexcept { return channels.empty() ? 0 : channels.front().size(); }
};

enum class FileKind { text, audio, edf, bdf };
FileKind file_kind(const std::filesystem::path& file);

Recording read_recording(const std::filesystem::path& file);

/// The files in `folder` whose names end in `extension` (".tsv"), sorted by
/// name; empty when there are none. Throws when the folder cannot be read.
std::vector<std::filesystem::path> files_in(const std::filesystem::path& folder, const std::string& extension);

/// Writes atomically (temporary file, then rename). EDF/BDF store the
/// channels in uV with the events as annotations; audio stores doubles in
/// WAV (exact) and 24-bit integers in FLAC (full scale 1 V); text stores a
/// header row of the labels.
void write_recording(const std::filesystem::path& file, const Recording& recording);

}  // namespace dnfkit::io
