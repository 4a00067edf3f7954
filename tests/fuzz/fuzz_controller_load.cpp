// A saved closed-loop controller (dnf::ClosedLoopController::load): its
// settings, filter memories and learner state (a network or ICO weights).

#include "dnfkit/dnf/closed_loop_controller.hpp"
#include "fuzz_text_format.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace dnfkit;
  fuzz::check_load_round_trip<dnf::ClosedLoopController>(fuzz::text(fuzz::bytes(data, size)));
  return 0;
}
