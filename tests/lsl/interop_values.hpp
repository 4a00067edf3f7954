#pragma once
// The samples both sides of the liblsl interoperability tests generate and
// check, so that every sample can be checked on its own: channel 0 is the
// run (an outlet started again counts one up), channel 1 the sample's index
// within the run, the others values that no conversion keeps by accident
// (signed zero, subnormals, very large and very small numbers). Included by
// dnfkit's peer (peer.cpp) and by the liblsl partner (partner/partner.cpp).

#include <cmath>
#include <cstdint>

namespace dnfkit::lsl_interop {

inline double value(std::uint64_t run, std::uint64_t index, std::uint32_t channel) {
  if (channel == 0) return static_cast<double>(run);
  if (channel == 1) return static_cast<double>(index);
  const std::uint64_t k = (run * 1000003 + index) * 31 + channel;
  switch (k % 6) {
    case 0: return -0.0;
    case 1: return std::ldexp(1.0, -1074 + static_cast<int>(k % 50));  // subnormal
    case 2: return 1e300 / static_cast<double>(k + 1);
    case 3: return -std::sin(static_cast<double>(k)) * 1e-6;  // microvolt-sized
    case 4: return static_cast<double>(k % 100000) + 0.125;
    default: return std::ldexp(static_cast<double>(k % 8191) - 4095.0, -30);
  }
}

/// The timestamp of sample `index` of a run pushed one by one from `t0`.
inline double timestamp(double t0, std::uint64_t index, double rate) { return t0 + static_cast<double>(index) / rate; }

}  // namespace dnfkit::lsl_interop
