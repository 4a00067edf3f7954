// The libsndfile path of io::read_recording. The seeds are WAV; libsndfile
// recognises a file by its content, so mutations reach its other formats.

#include "fuzz_recording.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace dnfkit;
  const auto file = fuzz::scratch_file(fuzz::bytes(data, size), ".wav");
  fuzz::parse_or_reject([&] {
    const auto recording = io::read_recording(file);
    fuzz::check_recording(recording);
    fuzz::check(recording.lines.empty(), "no line numbers outside text tables");
  });
  return 0;
}
