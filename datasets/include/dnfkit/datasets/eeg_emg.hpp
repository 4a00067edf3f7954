#pragma once
// Semi-synthetic EEG with real muscle noise (the definition is in
// ../shared/docs/benchmarks.md): real two-channel EEG from the `ring-eeg`
// recordings, with real EMG from the `ecg-emg` recordings' reference
// channel added. The truth is the recorded inner channel, so a filter's
// effect on the signal can be scored where the noise is real.
//
// The mix, for a recording (inner r_i, ring r_o) and an EMG sequence e:
//   inner = r_i + s * n_i,  n_i = k tanh(x / k),  x = H_i e,
//                           k = knee * RMS(x)                (compressed)
//   outer = r_o + s * n_o + leak * (r_i - mean r_i),
//                           n_o = ring_gain * H_o e[n - ring_delay]
//   truth = r_i             (the recording without the added noise)
// H_i: 1st-order Butterworth low-pass at 90 Hz; H_o: 2nd-order Butterworth
// low-pass at 60 Hz (two tissue paths that dull the EMG differently); the
// ring's noise lags by ring_delay samples (8 ms) and has 0.8 of the size;
// only the inner electrode compresses (tanh, knee 2.5 times the RMS of x:
// samples under the knee pass nearly unchanged, the strongest spikes keep
// about a third of their size; on this EMG the linear part keeps 0.85 of
// the noise and the rest, about -16 dB, no linear filter of the ring can
// predict).
// s sets the level (or noise_rms, the RMS of s * x before the compression,
// in volts): the added inner noise has the recorded inner channel's
// power in 1-40 Hz divided by 10^(input_snr_db / 10) (both measured after a
// 2nd-order 1-40 Hz zero-phase Butterworth band-pass, mean removed).
// 15 % of the recorded EEG leaks into the ring (the middle of the 10-20 %
// the benchmark asks for), on top of what the ring electrode recorded
// itself (in 1-40 Hz the recorded ring already follows the inner channel
// with a least-squares gain of 0.5-0.97 in 10 of the 12 recordings).
//
// The EMG sequence: the reference channel (column 3) of every ecg-emg
// recording, high-passed at 20 Hz (4th-order Butterworth, zero phase) so
// that no DC and little ECG goes in (the beat-locked ECG left is about
// 20 dB or more below the EMG); cut into 1 s windows (the first and
// last 2 s dropped); the windows whose power (which, after the high-pass,
// is the 20-125 Hz power) is at or above the 75th percentile of all windows
// of all recordings are kept, where muscle activity dominates; adjacent
// kept windows join into segments. For a seed, the segments are taken in a
// random order (Fisher-Yates on mt19937_64), starting at a random offset in
// the first, and cycled until the recording is covered, joined by 50 ms
// equal-power (sine/cosine) cross-fades. Everything random derives from the
// seed; the k-th ring-eeg file (sorted by name) uses seed + k.

#include <cstdint>
#include <filesystem>
#include <span>
#include <string>
#include <vector>

namespace dnfkit::datasets {

struct EegEmgConfig {
  double fs = 250.0;              ///< Hz, the rate of both data sets
  std::uint64_t seed = 1;
  double emg_highpass = 20.0;     ///< Hz, 4th order, zero phase
  double window = 1.0;            ///< s, selection windows
  double quantile = 0.75;         ///< windows at or above this power quantile are kept
  double crossfade = 0.05;        ///< s
  double input_snr_db = 0.0;      ///< recorded inner / added noise, power in 1-40 Hz
  double leak = 0.15;             ///< fraction of the recorded EEG added to the ring
  std::size_t ring_delay = 2;     ///< samples the ring's noise lags the inner's
  double ring_gain = 0.8;         ///< size of the ring's noise path
  double knee = 2.5;              ///< inner tanh compression knee, in RMS of its noise; 0 = linear
  /// > 0: the level set as the inner noise's RMS in volts before the
  /// compression (the EMG's size at the electrode, as a lab states it:
  /// "40 uV of EMG") instead of by input_snr_db.
  double noise_rms = 0.0;
  void validate() const;
};

/// Muscle-dominated EMG segments (the selection rule above), from the EMG
/// reference channels of several recordings at config.fs.
std::vector<std::vector<double>> muscle_segments(std::span<const std::vector<double>> emg_channels,
                                                 const EegEmgConfig& config);

/// An EMG sequence of n samples from the segments, for config.seed.
std::vector<double> emg_sequence(std::span<const std::vector<double>> segments, std::size_t n,
                                 const EegEmgConfig& config);

struct EegEmgRecording {
  std::string name;                  ///< the ring-eeg file's name (empty for mix_eeg_emg)
  double fs = 0;
  std::vector<double> inner, outer;  ///< the mix: the filter's signal and reference
  std::vector<double> truth;         ///< the recorded inner channel
  std::vector<double> noise_inner;   ///< s * n_i: inner = truth + noise_inner
  std::vector<double> noise_outer;   ///< s * n_o (the leak not included)
  double scale = 0;                  ///< s
};

/// Mixes `emg` (a sequence as long as the recording) into a recording.
EegEmgRecording mix_eeg_emg(std::span<const double> inner, std::span<const double> outer,
                            std::span<const double> emg, const EegEmgConfig& config);

/// The whole set from the shared data sets folder (holding ring-eeg/ and
/// ecg-emg/): one mix per ring-eeg recording, in file-name order. Throws
/// std::runtime_error naming the folder when either is missing or empty.
std::vector<EegEmgRecording> load_eeg_emg(const std::filesystem::path& datasets, const EegEmgConfig& config = {});

}  // namespace dnfkit::datasets
