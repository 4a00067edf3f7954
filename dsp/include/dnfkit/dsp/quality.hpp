#pragma once
// Figures of merit for a cleaned signal against the known clean signal.

#include <span>
#include <utility>
#include <vector>

#include "dnfkit/dsp/biquad.hpp"
#include "dnfkit/dsp/running_power.hpp"
#include "dnfkit/dsp/state_archive.hpp"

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
/// The octave bands of the whole-band rule at fs: [1, 2), [2, 4), ... up to
/// fs/2 (the last band ends there and is at least half an octave wide).
std::vector<std::pair<double, double>> octave_bands(double fs);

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

/// The same bands followed live, sample by sample, for a stream (the
/// daemon's status): each octave_bands() band of input and output through a
/// 2nd-order Butterworth band-pass (high-pass for the last), their powers
/// over `time_constant` samples (recent) and over every counted sample
/// (overall). A filter's skirts are wider than Welch's bins, so a band's
/// figure also holds some of its neighbours': a monitor, not the rule's
/// measurement (octave_band_changes).
class OctaveBandMonitor {
 public:
  OctaveBandMonitor(double fs, double time_constant);
  /// One instant; `counted` also enters the overall figures.
  void push(double input, double output, bool counted) noexcept;
  [[nodiscard]] std::vector<BandChange> recent() const;
  [[nodiscard]] std::vector<BandChange> overall() const;
  void reset() noexcept;  ///< filters and recent powers from rest; the overall sums stay
  void archive(StateArchive& a);

 private:
  struct Band {
    double low, high;
    BiquadCascade<double> input_filter, output_filter;
    RunningMean input_power, output_power;
    double input_sum = 0, output_sum = 0;
  };
  std::vector<Band> bands_;
  std::size_t counted_ = 0;
};

/// Scale-invariant SNR: the clean signal is first scaled by best_fit_gain.
double scale_invariant_snr_db(std::span<const double> output, std::span<const double> clean);

}  // namespace dnfkit::dsp
