#pragma once
// Figures of merit for a cleaned signal against the known clean signal.

#include <span>

namespace dnfkit::dsp {

/// g minimising |output - g clean|^2: how much of the clean signal survives.
double best_fit_gain(std::span<const double> output, std::span<const double> clean);
/// 10 log10(|clean|^2 / |output - clean|^2).
double snr_db(std::span<const double> output, std::span<const double> clean);
/// The DNF paper's noise power: the sum of Welch bins (scaling "spectrum",
/// nperseg = fs, i.e. 1 Hz bins) in [f_low, min(f_high, fs/2)]. NaN when x
/// is shorter than one second.
double noise_band_power(std::span<const double> x, double fs, double f_low = 5.0, double f_high = 125.0);
/// Scale-invariant SNR: the clean signal is first scaled by best_fit_gain.
double scale_invariant_snr_db(std::span<const double> output, std::span<const double> clean);

}  // namespace dnfkit::dsp
