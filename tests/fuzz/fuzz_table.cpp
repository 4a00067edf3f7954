// The text table reader, as `dnfkit clean` reaches it: io::read_recording
// on a file that is neither EDF/BDF nor audio goes through io::read_table.

#include "fuzz_recording.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace dnfkit;
  const auto file = fuzz::scratch_file(fuzz::bytes(data, size), ".tsv");
  fuzz::parse_or_reject([&] { fuzz::check_recording(io::read_recording(file)); });
  return 0;
}
