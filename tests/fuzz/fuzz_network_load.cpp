// A saved network (dnf::Network::load), in both arithmetics.

#include "dnfkit/dnf/network.hpp"
#include "fuzz_text_format.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace dnfkit;
  const auto input = fuzz::text(fuzz::bytes(data, size));
  fuzz::check_load_round_trip<dnf::Network>(input);
  fuzz::check_load_round_trip<dnf::BasicNetwork<float>>(input);
  return 0;
}
