#pragma once
// Frequency bands as the filter designs take them (butterworth, firwin),
// with one check of the sampling rate and the edges.

#include <string_view>

namespace dnfkit::dsp {

enum class BandType { lowpass, highpass, bandpass, bandstop };

/// Band-pass and band-stop have two edges, low- and high-pass one.
[[nodiscard]] constexpr bool has_two_edges(BandType type) noexcept {
  return type == BandType::bandpass || type == BandType::bandstop;
}

/// Throws std::invalid_argument, its message starting with "DESIGN: ", unless
/// fs is positive and finite and the band's edges (Hz) lie strictly between 0
/// and fs/2: `low` always, `high` (above `low`) for two-edged bands only.
void validate_band(std::string_view design, BandType type, double fs, double low, double high);

}  // namespace dnfkit::dsp
