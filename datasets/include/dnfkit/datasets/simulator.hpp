#pragma once
// Simulated two-channel ring-electrode recordings with ground truth.
//
// `published`: the model of the DNF paper's simulation -- fs 500 Hz, 120 s;
//   noise = white N(0, 15 uV) through a 2nd-order Butterworth band-pass
//   15-85 Hz (centred at 50 Hz, 70 Hz wide), times 5 for 1.5 s every 15 s;
//   signal = white N(0, 35 uV) through a 2nd-order Butterworth low-pass at
//   17 Hz; inner = noise + signal, ring = noise + 0.4 signal.
// `ring` (default): EEG-like signal (1/f background + 10 Hz alpha) plus a
//   P300-like evoked potential (10 uV positive peak at 300 ms) at random
//   7-13 s intervals with a trigger; EMG band-limited 20-120 Hz with
//   jaw-clench bursts (5x for 1.5 s every 15 s); the muscle reaches the two
//   electrodes through different short FIR paths (so that a plain
//   subtraction is not optimal) and the ring picks up `crosstalk` times the
//   signal (default 0.1).
//
// Signal-aware variants, both off by default so that the default
// output stays bit-identical:
// - crosstalk: `crosstalk` (ring) and `published_crosstalk` (published) are
//   the fraction of the clean signal added to the ring/outer channel: outer =
//   noise_ring + crosstalk * clean, so the least-squares gain of (outer -
//   noise_ring) on clean is exactly that fraction.
// - nonlinear noise path (`nonlinear_knee` > 0): the noise reaches the inner
//   electrode through a static tanh compression, n = k tanh(x / k), with
//   the knee k = nonlinear_knee times the RMS of x outside the bursts (so
//   the strong bursts are compressed far more than the background: at a
//   knee of 3 the background keeps about 0.92 of its RMS and a burst 5x the
//   background about 0.45). x is the inner path's filtered noise: `ring`'s inner FIR
//   (which already differs from the ring's); `published` gains an inner FIR
//   {0.9, 0.35, -0.1} while its ring keeps the noise as it is. The ring path
//   stays linear. `noise` holds the compressed inner noise (inner = clean +
//   noise still holds). No random numbers are drawn for it: for a seed the
//   signal and the noise source are those of the linear model.

#include <cstdint>
#include <string>
#include <vector>

namespace dnfkit::datasets {

enum class SimModel { ring, published };

struct SimConfig {
  SimModel model = SimModel::ring;
  double fs = 250.0;          ///< ignored by `published` (500 Hz)
  double seconds = 120.0;
  std::uint64_t seed = 1;
  double crosstalk = 0.1;     ///< signal fraction in the ring electrode (`ring`)
  double published_crosstalk = 0.4;  ///< the same for `published` (the paper's 0.4)
  /// 0: linear noise paths (default). > 0: tanh compression of the inner
  /// electrode's noise, knee at this many times its RMS outside the bursts.
  double nonlinear_knee = 0.0;
  double burst_gain = 5.0;
  double burst_period = 15.0; ///< s
  double burst_length = 1.5;  ///< s

  void validate() const;
};

struct SimRecording {
  double fs = 0;
  std::vector<double> inner, outer, trigger;
  std::vector<double> clean;  ///< the signal part of the inner electrode (EEG + evoked potential)
  std::vector<double> noise;  ///< the noise part of the inner electrode
};

SimRecording simulate(const SimConfig& config);

/// The P300-like evoked potential of the `ring` model: 800 ms long, a
/// positive Gaussian peak of `peak` volts at 300 ms (sd 50 ms) and a small
/// negative dip (a fifth of the peak) at 150 ms.
std::vector<double> p300_waveform(double fs, double peak = 10e-6);

SimModel parse_sim_model(const std::string& name);

}  // namespace dnfkit::datasets
