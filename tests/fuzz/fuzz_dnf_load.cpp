// A saved Deep Neuronal Filter (dnf::DeepNeuronalFilter::load, formats 1
// and 2), in both arithmetics.

#include "dnfkit/dnf/deep_neuronal_filter.hpp"
#include "fuzz_text_format.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace dnfkit;
  const auto input = fuzz::text(fuzz::bytes(data, size));
  fuzz::check_load_round_trip<dnf::DeepNeuronalFilter>(input);
  fuzz::check_load_round_trip<dnf::DeepNeuronalFilterFloat>(input);
  return 0;
}
