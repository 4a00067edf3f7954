// BrainVision (io::parse_brainvision): the input is the header, a NUL, the
// marker file, a NUL, then the data file's bytes (make_seeds writes its
// seeds so), as read_brainvision hands the three files to the parser.

#include <string_view>

#include "dnfkit/io/brainvision.hpp"
#include "fuzz_recording.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace dnfkit;
  const std::string_view all(reinterpret_cast<const char*>(data), size);
  const auto first = all.find('\0');
  const auto second = first == std::string_view::npos ? std::string_view::npos : all.find('\0', first + 1);
  const auto header = all.substr(0, first);
  const auto markers = first == std::string_view::npos ? std::string_view() : all.substr(first + 1, second - first - 1);
  const std::size_t body = second == std::string_view::npos ? size : second + 1;
  fuzz::parse_or_reject([&] {
    const auto recording = io::parse_brainvision(header, markers, {data + body, size - body}, "fuzz.vhdr");
    fuzz::check_recording(recording);
    fuzz::check(recording.units.size() == recording.channels.size(), "one unit per channel");
    fuzz::check(recording.fs > 0, "a positive rate");
  });
  return 0;
}
