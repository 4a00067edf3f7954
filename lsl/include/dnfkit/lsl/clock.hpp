#pragma once
// LSL's clock, which stamps every sample: liblsl's lsl_local_clock().

#include <chrono>

namespace dnfkit::lsl {

/// liblsl's lsl_local_clock(): std::chrono::steady_clock in seconds
/// (CLOCK_MONOTONIC on Linux, the time since boot).
double local_clock() noexcept;
double to_local_clock(std::chrono::steady_clock::time_point t) noexcept;
std::chrono::steady_clock::time_point from_local_clock(double seconds) noexcept;

}  // namespace dnfkit::lsl
