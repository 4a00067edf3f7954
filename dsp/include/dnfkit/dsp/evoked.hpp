#pragma once
// The DNF paper's event-related analysis (thesis eq. 7.19 and its published
// script): the evoked potential is the mean of fixed windows starting at
// every sample whose trigger exceeds a threshold, with no baseline and no
// rejection, after skipping the first `start` seconds; its signal power is
// the median of its square between 0.3 and 0.5 s; the noise power is the sum
// of Welch "spectrum" bins (nperseg = fs, 1 Hz bins) in a band.

#include <cstddef>
#include <span>
#include <stdexcept>
#include <vector>

namespace dnfkit::dsp {

struct PaperEvokedConfig {
  double fs = 250.0;
  double start = 0.0;      ///< s skipped at the beginning
  double window = 1.0;     ///< s from each trigger sample
  double threshold = 0.5;  ///< a trigger sample counts when it exceeds this
  /// Windows that run past the end of the data: dropped and counted when
  /// true; when false the analysis throws IncompleteEpoch.
  bool drop_incomplete = false;
  void validate() const;
};

struct PaperEvoked {
  std::vector<double> times;    ///< 0, 1/fs, ... (window * fs samples)
  std::vector<double> average;  ///< NaN when no window was used
  std::size_t used = 0;
  std::size_t incomplete = 0;   ///< windows past the end, dropped
};

/// An epoch runs past the end of the data (and dropping was not asked for).
struct IncompleteEpoch : std::invalid_argument {
  IncompleteEpoch(std::size_t event, std::size_t needed, std::size_t available);
  std::size_t event;  ///< sample index of the trigger
};

/// Throws std::invalid_argument for a non-finite sample in a used window
/// (naming its index) or signals of different lengths.
PaperEvoked paper_evoked(std::span<const double> x, std::span<const double> trigger, const PaperEvokedConfig& config);

/// Trigger samples the paper's analysis would use: index >= start * fs and
/// trigger > threshold.
std::vector<std::size_t> paper_trigger_samples(std::span<const double> trigger, const PaperEvokedConfig& config);

struct PaperSnrConfig {
  PaperEvokedConfig evoked;
  double band_low = 5.0;       ///< Hz
  double band_high = 125.0;    ///< Hz (the published script used 100)
  double signal_from = 0.3;    ///< s, start of the signal-power window
  double signal_to = 0.5;      ///< s, end (excluded, as a Python slice)
};

struct PaperSnr {
  double signal_power = 0.0;  ///< V^2
  double noise_power = 0.0;   ///< V^2
  double snr_db = 0.0;
  double band_low = 0.0, band_high = 0.0;  ///< the band used (upper edge clipped at fs/2)
  std::size_t epochs = 0, incomplete = 0;
  PaperEvoked evoked;
};

/// median(vep[int(from fs) : int(to fs)]^2), as the published script.
double evoked_signal_power(std::span<const double> vep, double fs, double from = 0.3, double to = 0.5);

/// Eq. 7.19 for one signal. The noise power is taken over the same samples
/// as the epochs (after `start`). Throws std::invalid_argument with a plain
/// message for no trigger, an empty band, too short data or non-finite values.
PaperSnr paper_snr(std::span<const double> x, std::span<const double> trigger, const PaperSnrConfig& config);

}  // namespace dnfkit::dsp
