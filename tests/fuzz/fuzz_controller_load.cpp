// A saved closed-loop controller (closed_loop::ClosedLoopController::load): its
// settings, filter memories and learner state (a network or ICO weights).

#include "dnfkit/closed_loop/controller.hpp"
#include "fuzz_text_format.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace dnfkit;
  fuzz::check_load_round_trip<closed_loop::ClosedLoopController>(fuzz::text(fuzz::bytes(data, size)));
  return 0;
}
