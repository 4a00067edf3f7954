#pragma once
// Figures of merit for a cleaned signal against the known clean signal.

#include <span>

namespace dnfkit::dsp {

/// g minimising |output - g clean|^2: how much of the clean signal survives.
double best_fit_gain(std::span<const double> output, std::span<const double> clean);
/// 10 log10(|clean|^2 / |output - clean|^2).
double snr_db(std::span<const double> output, std::span<const double> clean);
/// Scale-invariant SNR: the clean signal is first scaled by best_fit_gain.
double scale_invariant_snr_db(std::span<const double> output, std::span<const double> clean);

}  // namespace dnfkit::dsp
