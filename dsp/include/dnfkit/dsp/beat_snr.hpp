#pragma once
// The ECG beat-locked ensemble SNR: a signal-aware score for real
// recordings of ECG under muscle noise (definition in the project's
// benchmark notes). A filter that cancels the ECG with the noise lowers
// this SNR and the "beat kept" gain; one that removes only noise raises it.
//
// 1. R-peaks once, on the input column: zero-phase 2nd-order Butterworth
//    band-pass 5-20 Hz, the sign flipped when the 99.5th percentile of the
//    negated trace is larger, peaks >= 40 % of the 99th percentile and at
//    least 0.33 s apart (scipy's find_peaks). Every column uses these beats.
// 2. Each column band-passed 0.5-45 Hz (the same filter kind), epochs from
//    -0.25 s to +0.45 s (floor(0.25 fs) samples before, floor(0.45 fs)
//    after), only epochs starting after the first 30 s and ending in the data.
// 3. SNR = 10 log10(mean((T - mean T)^2) / mean((epoch - T)^2)), T the mean
//    epoch; beat kept = <T_out, T_in> / <T_in, T_in>.

#include <cstddef>
#include <span>
#include <vector>

namespace dnfkit::dsp {

struct BeatSnrConfig {
  double fs = 250.0;
  double detect_low = 5.0, detect_high = 20.0;  ///< Hz, R-peak detection band
  double height_fraction = 0.4;                 ///< of the 99th percentile
  double min_interval = 0.33;                   ///< s between beats
  double band_low = 0.5, band_high = 45.0;      ///< Hz, the scored band
  double before = 0.25, after = 0.45;           ///< s around each beat
  double skip = 30.0;                           ///< s at the start left out

  void validate() const;
};

/// R-peak sample indices of `input` (throws if it is too short to filter).
std::vector<std::size_t> find_r_peaks(std::span<const double> input, const BeatSnrConfig& config);

struct BeatScore {
  double snr_db = 0;
  double beat_kept = 0;  ///< least-squares gain of this column's mean beat on the input's
  std::size_t beats = 0;  ///< epochs used
};

/// Scores `column` on the beats `peaks`, against the input column's mean
/// beat. Throws std::invalid_argument when no epoch fits.
BeatScore beat_locked_snr(std::span<const double> column, std::span<const double> input,
                          std::span<const std::size_t> peaks, const BeatSnrConfig& config);

}  // namespace dnfkit::dsp
