#pragma once
// The invariants of io::Recording that every reader must keep, whatever
// the file said: one label per channel, channels of one length, and (text
// tables) one line number per sample.

#include "dnfkit/io/recording.hpp"
#include "fuzz_support.hpp"

namespace dnfkit::fuzz {

inline void check_recording(const io::Recording& r) {
  check(r.labels.size() == r.channels.size(), "one label per channel");
  for (const auto& channel : r.channels) check(channel.size() == r.samples(), "channels of one length");
  check(r.lines.empty() || r.lines.size() == r.samples(), "one line number per sample");
}

}  // namespace dnfkit::fuzz
