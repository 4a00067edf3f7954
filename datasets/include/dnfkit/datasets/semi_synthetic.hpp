#pragma once
// Semi-synthetic P300 recordings: a known evoked potential added to real
// two-channel EEG, so that a filter's effect on the signal can be measured
// where no ground truth exists. Into the inner channel goes the waveform at
// random intervals; into the ring channel alpha times it (the crosstalk a
// ring electrode picks up); a trigger column marks each onset.

#include <cstdint>
#include <span>
#include <vector>

namespace dnfkit::datasets {

struct SemiSyntheticConfig {
  double fs = 250.0;
  double alpha = 0.1;          ///< fraction of the evoked potential in the ring channel
  double peak = 10e-6;         ///< V, peak of the P300-like waveform at 300 ms
  double min_interval = 7.0;   ///< s between onsets, drawn uniformly
  double max_interval = 13.0;  ///< s
  double first_onset = 0.0;    ///< s; onsets start after this plus one interval
  std::uint64_t seed = 1;
  void validate() const;
};

struct SemiSyntheticRecording {
  std::vector<double> inner, outer, trigger;
  std::vector<double> evoked;  ///< what was added to the inner channel
  std::vector<std::size_t> onsets;
};

/// Onsets are at least one second before the end, so every 1 s epoch fits.
SemiSyntheticRecording add_evoked_potentials(std::span<const double> inner, std::span<const double> outer,
                                             const SemiSyntheticConfig& config);

}  // namespace dnfkit::datasets
