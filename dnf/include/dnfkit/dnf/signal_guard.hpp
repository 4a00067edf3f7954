#pragma once
// The do-no-harm guard and monitor: how much of the remover the
// chain applies, decided at run time from the chain's own evidence, causally
// and without the truth; and whether what it applies probably removes signal.
//
// Why. A canceller minimises its output power. Where the inner channel
// holds little noise, there is little to gain, and what the remover does
// then is mostly harm: it cancels the signal through its trace in the
// reference and adds its own misadjustment, which at a high input SNR is
// larger than the noise it removes (docs/design/guard.md: quiet EEG
// and ECG lose up to 17 dB). Doing nothing is then the right answer. The
// guard estimates, from the chain's own signals, how much noise the signal
// band holds, and applies the remover only in proportion to it.
//
// The estimate. Muscle noise and the signal occupy different bands: the
// signal (EEG, evoked potentials, the QRS) lies mostly below the reference
// high-pass f_r, and above it the inner channel holds mostly noise. The
// remover's power removal above f_r, R_H = 2 <d_H y_H> - <y_H^2> (d the
// delayed input, y the remover, H their parts above f_r: x - LP(x), LP a
// 2nd-order Butterworth low-pass at f_r), measures the noise it finds there;
// muscle noise below f_r has about `noise_share` of its power above it, so
// the noise in the signal band is N = noise_share * R_H, the signal S =
// <d_L^2> - N, and the signal band's SNR S / N. All averages are running
// over `time_constant` samples (5 s by default: short enough to follow a
// burst, long enough to average a heartbeat).
//
// The gate. The output is d - a y, with the applied fraction a = 1 at an
// SNR of `noisy_db` or less, 0 at `quiet_db` or more, linear in dB between.
// Learning is not gated: the net keeps learning the noise path, so that the
// remover is ready when the noise returns. Off (`enabled` false), a = 1 and
// the guard only watches.
//
// The bands. Before the gate, the remover is split into octave bands
// (a complementary tree of 2nd-order low-passes at 2, 4, 8, ... Hz: the
// bands add up to the remover exactly) and each band is scaled by its
// least-squares gain on the delayed input, <d_b y_b> / <y_b^2>, clipped to
// [0, 1] (running averages over `time_constant`). That gain is the scale
// that leaves the least output power in the band, and any scale in [0, g]
// leaves less than the input had: a band where the remover is the
// canceller's own junk (misadjustment, a net's artefacts above the noise's
// band) is shrunk instead of added (the benchmark notes' whole-band rule).
// Where the remover matches the noise, g is about 1 and nothing changes.
//
// The monitor. What the applied remover takes out of the signal band beyond
// the noise there, 2 <d_L (a y_L)> - <(a y_L)^2> - N, and what it puts in
// beyond it, <(a y_L)^2> - N, both against the signal S: a loss of more
// than 0.5 dB, or an addition of more than 1 % of S (at a 20 dB input SNR
// that doubles the error), is reported as probable harm. Over the last
// time constant (live) and over the whole run after the warm-up (files).

#include <cstddef>
#include <string>
#include <vector>

#include <optional>

#include "dnfkit/dsp/biquad.hpp"
#include "dnfkit/dsp/quality.hpp"
#include "dnfkit/dsp/running_power.hpp"

namespace dnfkit::dnf {

struct GuardConfig {
  bool enabled = true;       ///< apply the gate; off: the guard only watches
  double noise_share = 0.5;  ///< muscle noise's power below f_r over its power above
  double noisy_db = 5.0;     ///< signal-band SNR at or below which the whole remover is applied
  double quiet_db = 11.0;    ///< at or above which none of it is
  double time_constant = 1250.0;  ///< samples of the running averages
  /// Hz: the gate's SNR counts the signal from here up to f_r (2nd-order
  /// high-pass); 0 = the whole band below f_r. Muscle noise holds almost
  /// nothing below a few Hz, while eye movements and drifts there can hold
  /// most of a recording's power: counted as signal, they make a noisy
  /// recording look quiet to the gate although the remover never touches
  /// their band. The monitor's loss and addition stay on the whole band.
  double gate_low = 0.0;
  /// Where the SNR gate holds the remover back, apply it still at the
  /// largest fraction a that its own evidence allows (0: off, the SNR gate
  /// alone). With N the estimated noise in the signal band, P = <y_L^2> and
  /// C = <d_L y_L>: a <= N / P, the least-error scale of a remover that is
  /// the noise plus junk uncorrelated with it, and the power it takes out
  /// of the signal band, 2 a C - a^2 P, at most `matched_removal` times N
  /// (a remover that also holds a trace of the signal takes out more than
  /// the noise there). Off by default: it gains 0.5-1.7 dB on the EEG
  /// families' quiet members but harms 4 more of the report part's
  /// (docs/design/signal-preservation.md, attempt 13).
  double matched_removal = 0.0;
  /// Scale the remover per octave band (above). Off by default: on the
  /// families it cost 0.1-0.6 dB and no family broke the whole-band rule
  /// without it (docs/design/signal-preservation.md, attempt 11).
  bool bands = false;
  /// Each baseline column through a guard of its own (its remover: the
  /// delayed input minus its output). Off by default: the baselines are
  /// the references a canceller is judged against, as published.
  bool baselines = false;
  bool operator==(const GuardConfig&) const = default;
  void validate() const;
};

/// What the monitor sees: the signal band's state, and the harm it suspects.
struct GuardReading {
  double applied = 1.0;       ///< the fraction of the remover applied
  double snr_db = 0.0;        ///< estimated signal over noise in the signal band (capped at +-kSnrCapDb)
  double loss_db = 0.0;       ///< signal-band power taken out beyond the noise, dB (<= 0)
  double added = 0.0;         ///< power put in beyond the noise, as a share of the signal
  [[nodiscard]] bool harm() const noexcept { return loss_db < kLossDb || added > kAdded; }
  /// A capped SNR is no measurement: in words, "no noise found yet" (the
  /// DNF finds no noise above f_r: +kSnrCapDb) or "noise everywhere:
  /// estimate capped" (no signal left beside the noise: -kSnrCapDb);
  /// nullptr for a measured one.
  [[nodiscard]] const char* snr_words() const noexcept {
    return snr_db >= kSnrCapDb ? "no noise found yet" : snr_db <= -kSnrCapDb ? "noise everywhere: estimate capped" : nullptr;
  }
  /// The SNR as said: "+13.1 dB" (`decimals` of them), or snr_words().
  [[nodiscard]] std::string snr_text(int decimals = 1) const;
  static constexpr double kSnrCapDb = 99.0;
  static constexpr double kLossDb = -0.5;
  static constexpr double kAdded = 0.01;
};

class SignalGuard {
 public:
  /// `reference_highpass` is f_r in Hz.
  SignalGuard(const GuardConfig& config, double fs, double reference_highpass);

  /// The output for the delayed input d and the remover y. `active`: the
  /// chain's warm-up is over (before it the pre-filters still ring and the
  /// remover is 0: the averages start after it); `counted`: the sample also
  /// enters the run's overall reading (not over bridged gaps).
  double apply(double d, double y, bool active, bool counted) noexcept;
  /// The remover applied by the last apply(): d - output.
  [[nodiscard]] double applied_remover() const noexcept { return applied_remover_; }
  /// Over the last time constant.
  [[nodiscard]] GuardReading recent() const noexcept;
  /// Over every counted sample (the run).
  [[nodiscard]] GuardReading overall() const noexcept;
  /// Counted samples, and the share of them with less than half the remover applied.
  [[nodiscard]] std::size_t counted() const noexcept { return counted_; }
  [[nodiscard]] double held_back_share() const noexcept;
  [[nodiscard]] double reference_highpass() const noexcept { return reference_highpass_; }
  /// The octave bands' current least-squares gains, lowest band first
  /// (empty without bands), and their upper edges in Hz (the last band
  /// runs to fs/2).
  [[nodiscard]] const std::vector<double>& band_gains() const noexcept { return band_gain_; }
  [[nodiscard]] const std::vector<double>& band_edges() const noexcept { return band_edges_; }
  /// The whole-band rule watched live, once watch_bands() was called (the
  /// daemon's status; a file's run measures it from the output's spectra,
  /// and the monitor's band-passes would cost it 10-15 % at 50 taps): the
  /// octave band where the output gains most over the delayed input
  /// (dsp::OctaveBandMonitor), over the last time constant and over the
  /// run; nothing before the warm-up ends or without watching. The monitor
  /// is not part of the running state: after a restore it starts again.
  void watch_bands();
  [[nodiscard]] std::optional<dsp::BandChange> worst_band_recent() const;
  [[nodiscard]] std::optional<dsp::BandChange> worst_band_overall() const;
  [[nodiscard]] const GuardConfig& config() const noexcept { return config_; }
  /// Filters and averages from rest (a restart after a gap); the run's totals stay.
  void reset() noexcept;
  /// Its filters, averages and the run's sums (dsp/state_archive.hpp).
  void archive(dsp::StateArchive& a);

 private:
  /// The averages a reading is made of.
  struct Moments {
    double noise_cross = 0, noise_remover = 0;  // <d_H y_H>, <y_H^2>
    double signal_input = 0;                    // <d_L^2>
    double applied_cross = 0, applied_power = 0;  // <d_L a y_L>, <(a y_L)^2>
    double applied = 0;                         // <a>
    double gate_signal = 0;                     // <d_G^2>, the gate's band (gate_low .. f_r)
  };
  [[nodiscard]] GuardReading reading(const Moments& m) const noexcept;
  /// N: noise_share times the remover's power removal above f_r.
  [[nodiscard]] double noise_in_signal_band(const Moments& m) const noexcept;
  [[nodiscard]] double fraction_for(double snr_db) const noexcept;
  /// <d_G^2> over the last time constant: the gate band's, or the whole band's without one.
  [[nodiscard]] double gate_signal() const noexcept;
  /// The remover with each band scaled by its gain so far (then updated).
  double scaled_by_band(double d, double y) noexcept;

  GuardConfig config_;
  double reference_highpass_;
  dsp::BiquadCascade<double> d_low_, y_low_;
  std::optional<dsp::BiquadCascade<double>> gate_highpass_;  // with gate_low
  dsp::RunningMean noise_cross_, noise_remover_, signal_input_, applied_cross_, applied_power_, applied_;
  dsp::RunningMean gate_signal_;  // with gate_low
  std::optional<dsp::RunningMean> remover_low_, cross_low_;  // <y_L^2>, <d_L y_L>, with matched_removal
  /// The largest fraction the signal band's evidence allows (matched_removal).
  [[nodiscard]] double matched_fraction(double noise) const noexcept;
  Moments total_;  // sums over the counted samples
  std::size_t counted_ = 0, held_ = 0;
  // The bands: one low-pass per edge for d and for y, each band's <d y> and <y^2>.
  std::vector<double> band_edges_;
  std::vector<dsp::BiquadCascade<double>> band_d_, band_y_;
  std::vector<dsp::RunningMean> band_cross_, band_power_;
  std::vector<double> band_gain_;
  double fs_;
  std::optional<dsp::OctaveBandMonitor> octaves_;  // input and output by octave, with watch_bands()
  double fraction_ = 0.0;  // for the next sample: from the averages so far
  double applied_remover_ = 0.0;
};

/// The run's reading in words, for summaries: what the guard found and did,
/// and whether the output probably lost signal ("WARNING: ..." if so).
std::string guard_summary(const SignalGuard& guard);

}  // namespace dnfkit::dnf
