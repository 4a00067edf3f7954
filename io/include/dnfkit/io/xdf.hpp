#pragma once
// XDF (Extensible Data Format, what LabRecorder writes: the LSL streams of
// a session in one file), read into a Recording:
//
//  - one stream, by name (`stream`), else the first of type EEG, else the
//    first regular numeric stream; its channels by the labels and units of
//    its header (microvolts, millivolts, volts into volts; others as they
//    are); double64, float32 and the integer formats, doubles kept whole;
//  - every stream's stamps mapped to the recorder's clock by its clock
//    offsets (a least-squares line through them, as pyxdf syncs), the
//    chosen stream's stamps fitted to its rate segment by segment as pyxdf
//    dejitters (a new segment where a step is over 0.1 s or 20 samples,
//    forwards or back), and a gap between segments filled with NaN rows and noted
//    as the daemon notes a gap of its link ("gap N samples (xdf), bridged"
//    up to 0.5 s, else restarted), so that cleaning bridges it as dnfkitd did;
//  - the marker streams (string, or numeric at rate 0) as events with
//    their texts, each at the sample nearest its time.
//
// The parser is dnfkit's own (libxdf, which tests check it against, keeps
// samples as float). Malformed input is a std::runtime_error naming the
// file and the byte offset.

#include <cstdint>
#include <filesystem>
#include <span>
#include <string>

#include "dnfkit/io/recording.hpp"

namespace dnfkit::io {

/// The stream to read: its name; empty: the first EEG stream (else the
/// first regular numeric one).
Recording read_xdf(const std::filesystem::path& file, const std::string& stream = {});
/// The same on the file's bytes; `name` starts the messages.
Recording parse_xdf(std::span<const std::uint8_t> bytes, const std::string& name, const std::string& stream = {});

}  // namespace dnfkit::io
