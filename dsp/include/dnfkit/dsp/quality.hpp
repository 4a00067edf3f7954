#pragma once
// Figures of merit for a cleaned signal against the known clean signal.

#include <span>
#include <vector>

namespace dnfkit::dsp {

/// g minimising |output - g clean|^2: how much of the clean signal survives.
double best_fit_gain(std::span<const double> output, std::span<const double> clean);
/// 10 log10(|clean|^2 / |output - clean|^2).
double snr_db(std::span<const double> output, std::span<const double> clean);
/// The DNF paper's noise power: the sum of Welch bins (scaling "spectrum",
/// nperseg = fs, i.e. 1 Hz bins) in [f_low, min(f_high, fs/2)]. NaN when x
/// is shorter than one second.
double noise_band_power(std::span<const double> x, double fs, double f_low = 5.0, double f_high = 125.0);
/// One octave band's power in an output against its input.
struct BandChange {
  double low = 0, high = 0;          ///< Hz
  double input = 0, output = 0;      ///< power in the band (V^2)
  [[nodiscard]] double change_db() const;  ///< 10 log10(output / input); 0 when both are 0
};
/// The benchmark notes' whole-band rule: Welch (Hann, 4 s segments, half
/// overlap, scaling "spectrum") of input and output, power in the octave
/// bands [1, 2), [2, 4), ... up to fs/2 (the last band ends there and is
/// at least half an octave wide). Empty when either is shorter than 4 s.
std::vector<BandChange> octave_band_changes(std::span<const double> input, std::span<const double> output, double fs);
/// The band whose output gains most over its input (bands holding less
/// than 1e-6 of the input's total power count as having none: a band
/// with nothing in it cannot be harmed by a remover of 0); nothing when
/// the list is empty.
const BandChange* worst_band(const std::vector<BandChange>& bands);

/// Scale-invariant SNR: the clean signal is first scaled by best_fit_gain.
double scale_invariant_snr_db(std::span<const double> output, std::span<const double> clean);

}  // namespace dnfkit::dsp
