// dnfkitd's configuration loader (daemon/config.cpp with its source and
// sink types), and the rate it promises.

#include "config.hpp"
#include "fuzz_support.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace dnfkit;
  const auto file = fuzz::scratch_file(fuzz::bytes(data, size), ".toml");
  fuzz::parse_or_reject([&] {
    const auto config = daemon::load_config(file);
    fuzz::check(!config.channels.empty(), "a loaded configuration has a channel");
    const auto fs = config.source->nominal_fs();
    fuzz::check(!fs || *fs > 0, "a positive sampling rate, where the configuration gives one");
  });
  return 0;
}
