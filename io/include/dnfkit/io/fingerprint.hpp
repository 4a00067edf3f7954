#pragma once
// FNV-1a, 64 bit: a stable fingerprint of bytes (not a cryptographic
// hash), for names and checks that must come out the same on every run and
// machine: the daemon's derived stream id, `dnfkit bids`' provenance.

#include <cstdint>
#include <string_view>

namespace dnfkit::io {

inline constexpr std::uint64_t kFnv1a64Start = 1469598103934665603ULL;

/// `bytes` folded into `h` (kFnv1a64Start for the first): chunks folded in
/// turn give the fingerprint of their concatenation.
constexpr std::uint64_t fnv1a64(std::string_view bytes, std::uint64_t h = kFnv1a64Start) noexcept {
  for (const char c : bytes) h = (h ^ static_cast<unsigned char>(c)) * 1099511628211ULL;
  return h;
}

}  // namespace dnfkit::io
