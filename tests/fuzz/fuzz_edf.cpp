// EDF/EDF+ and BDF/BDF+ through the project's EDFlib wrapper
// (io::read_recording). EDFlib tells the two apart by the first byte
// (BDF: 0xff), the wrapper by the extension; both are given consistently.

#include "fuzz_recording.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace dnfkit;
  const bool bdf = size > 0 && data[0] == 0xff;
  const auto file = fuzz::scratch_file(fuzz::bytes(data, size), bdf ? ".bdf" : ".edf");
  fuzz::parse_or_reject([&] {
    const auto recording = io::read_recording(file);
    fuzz::check_recording(recording);
    fuzz::check(recording.lines.empty(), "no line numbers outside text tables");
  });
  return 0;
}
