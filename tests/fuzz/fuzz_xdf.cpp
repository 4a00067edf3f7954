// XDF (io::parse_xdf): chunks, stream headers (XML), samples of every
// format, clock offsets; then the choice of stream, the clock sync, the
// dejitter and the gaps filled.

#include "dnfkit/io/xdf.hpp"
#include "fuzz_recording.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace dnfkit;
  fuzz::parse_or_reject([&] {
    const auto recording = io::parse_xdf({data, size}, "fuzz.xdf");
    fuzz::check_recording(recording);
    fuzz::check(recording.fs > 0, "a positive rate");
    for (const auto& e : recording.events) fuzz::check(e.sample <= recording.samples(), "events within the rows");
  });
  return 0;
}
