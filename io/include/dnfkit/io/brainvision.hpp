#pragma once
// BrainVision Core Data Format 1.0 (Brain Products; what mne-bids and many
// amplifiers' programs write): a text header (.vhdr) naming a binary data
// file (.eeg) and a marker file (.vmrk).
//
// Read: binary data, INT_16, INT_32 or IEEE_FLOAT_32, little endian,
// MULTIPLEXED or VECTORIZED; each channel's resolution and unit (uV, mV,
// nV and V into volts, any other kept as is); the markers as events
// "TYPE/DESCRIPTION" ("Stimulus/S  1", as MNE names them) at their
// 0-based sample, the "New Segment" marker's date as the start time.
// Written: IEEE_FLOAT_32, multiplexed, volts in uV, the events back as
// markers (an event read as "Stimulus/S  1" written as that Stimulus).

#include <cstdint>
#include <filesystem>
#include <span>
#include <string>
#include <string_view>

#include "dnfkit/io/recording.hpp"

namespace dnfkit::io {

/// The recording a .vhdr names (its data and marker files beside it).
/// Throws std::runtime_error naming the file, the line and the value.
Recording read_brainvision(const std::filesystem::path& header_file);

/// The data and marker files a .vhdr names, beside it (no marker file:
/// empty), each checked to exist; what read_brainvision reads.
struct BrainVisionFiles {
  std::filesystem::path data, markers;
};
BrainVisionFiles brainvision_files(const std::filesystem::path& header_file);

/// The parser itself, on the files' contents: `header` (.vhdr), `markers`
/// (.vmrk, empty when there is none) and `data` (.eeg); `name` starts the
/// messages. read_brainvision reads the files and calls it.
Recording parse_brainvision(std::string_view header, std::string_view markers, std::span<const std::uint8_t> data,
                            const std::string& name);

/// header_file's three files, each atomically (the header last: readers
/// open it first). Needs fs > 0.
void write_brainvision(const std::filesystem::path& header_file, const Recording& recording);

}  // namespace dnfkit::io
