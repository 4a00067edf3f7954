#pragma once
// The Deep Neuronal Filter: a funnel-shaped feed-forward net fed by a tapped
// delay line of the reference (the ring electrode) predicts the noise in the
// signal (the inner electrode); the prediction, the remover, is subtracted
// from the delayed signal. The difference is the output and also the error
// that trains the net by backpropagation, every sample.
//
// Timing: filter(s[n], r[n]) returns  s[n - D] - remover[n]  where D =
// signal_delay (default taps / 2) and the remover sees r[n] .. r[n - taps + 1].
// So the output lags the input by exactly D samples (the trigger, if any,
// must be delayed by D as well).

#include <array>
#include <cstddef>
#include <cstdint>
#include <iosfwd>
#include <optional>
#include <span>
#include <tuple>
#include <vector>

#include "dnfkit/dnf/network.hpp"
#include "dnfkit/dsp/biquad.hpp"
#include "dnfkit/dsp/delay_line.hpp"
#include "dnfkit/dsp/running_power.hpp"

namespace dnfkit::dnf {

struct DnfConfig {
  std::size_t taps = 50;  ///< delay-line taps per reference
  /// K references, each with its delay line of `taps` samples: the first
  /// layer sees K x taps inputs (each reference in units of its own RMS).
  std::size_t references = 1;
  /// Including the output neuron. The paper uses 6; 3 learns faster and
  /// scored better on every simulation we measured (docs/design/signal-preservation.md).
  std::size_t layers = 3;
  std::optional<std::size_t> signal_delay;  ///< samples; default taps / 2
  double learning_rate = 0.01;
  /// Samples before learning starts; meanwhile the remover is 0 and the
  /// output is the delayed signal.
  std::size_t warmup = 0;
  Activation activation = Activation::tanh;  ///< hidden layers
  /// The published filter uses tanh here, which caps the remover at +-1 in
  /// the net's units; linear lets it take any amplitude.
  Activation output_activation = Activation::linear;
  /// The net sees the reference divided by its running RMS (and by taps, as
  /// the published filter divides its delay line) and learns the signal
  /// divided by the signal's running RMS (the remover is scaled back), so
  /// the step does not depend on the recording's amplitude or units.
  /// Off: raw values times input_gain (the published form).
  bool normalise = true;
  double power_time_constant = 2500.0;  ///< samples, for the running RMS
  double input_gain = 1.0;              ///< multiplies the net's inputs when normalise is off
  bool bias = false;
  std::uint64_t seed = 1;
  /// Start the output neuron's weights at 0 (the others uniform in
  /// [-0.5, 0.5)), so that the untrained filter removes nothing.
  bool zero_output_weights = true;
  /// Divergence when |net output| exceeds this (in the net's units: signal
  /// RMS when normalising) or anything turns non-finite.
  double divergence_bound = 1e3;
  /// Adaptation mode control: "adapt where the noise dominates". Each step
  /// is scaled by q / mean(q), q = (P_short / P_long)^burst_exponent of the
  /// reference (short: burst_time_constant, long: power_time_constant
  /// samples), clipped at burst_weight_max. The filter then fits the loud
  /// stretches of noise, where a trace of the signal in the reference matters
  /// least, instead of the quiet ones, where cancelling the signal through
  /// that trace is all that is left to gain (docs/design/signal-preservation.md). 0 = off.
  double burst_exponent = 0.0;
  double burst_time_constant = 250.0;
  double burst_weight_max = 20.0;
  /// The linear stage (0 = none): an NLMS FIR of the reference windows
  /// with this step, learning from its own error, so that it equals the
  /// chain's NLMS column; the net then learns what the stage leaves (the
  /// remover is the sum of the two). A canceller built this way starts from
  /// the linear canceller's figure and the net adds the nonlinear part
  /// (docs/design/signal-preservation.md, attempt 11).
  double linear_rate = 0.0;
  /// With the linear stage: the net also sees the stage's prediction, so
  /// that a static nonlinearity after a linear path (an electrode that
  /// compresses strong bursts) is a function of one of its inputs.
  bool linear_feeds_net = true;

  /// With the linear stage: the net's target is the stage's residual
  /// high-passed here (2nd-order Butterworth; in cycles per sample, the
  /// chain gives it in Hz), so that it learns the noise's band only: below
  /// it the residual is mostly the signal, which the net cannot predict and
  /// whose band it would only fill with its own junk (an 80 uV member put
  /// +2.7 dB into 8-16 Hz). 0 = the whole band.
  double net_highpass = 0.0;

  /// With the linear stage: a static nonlinearity after it (a Wiener model:
  /// a linear filter, then a memoryless function), the shape of an electrode
  /// that compresses strong bursts. Its output is a weighted sum of fixed odd
  /// shapes of the stage's prediction p, z = p / RMS(p): tanh(4z), tanh(2z),
  /// tanh(z), tanh(z / 2) (knees from 0.25 to 2 RMS) and z|z| / 4 (the other
  /// curvature); the weights learn by NLMS with this step (0 = none) from
  /// the stage's residual. A memoryless function has the same weights at
  /// every frequency, so they are learned in the band above
  /// `wiener_highpass`, where the residual is noise, and applied to the whole
  /// band, where the distortion's products also fall among the signal's
  /// (docs/design/signal-preservation.md, attempt 12).
  double wiener_rate = 0.0;
  /// In cycles per sample (the chain gives it in Hz): where the Wiener
  /// stage learns (2nd-order Butterworth high-pass of its shapes and of its
  /// target alike, the filtered-x form); 0 = the whole band.
  double wiener_highpass = 0.0;

  [[nodiscard]] bool feeds_net() const noexcept { return linear_rate > 0.0 && linear_feeds_net; }
  [[nodiscard]] bool has_wiener_stage() const noexcept { return linear_rate > 0.0 && wiener_rate > 0.0; }
  /// The net's inputs: the K windows, and with feeds_net() the stage's
  /// prediction, padded with zero inputs to a multiple of 8 so that each
  /// row of the first layer's weights stays cache-line aligned (101 inputs
  /// at 100 taps cost 17 % of the throughput, 104 do not).
  [[nodiscard]] std::size_t net_inputs() const noexcept {
    const std::size_t windows = taps * references;
    return feeds_net() ? (windows + 1 + 7) / 8 * 8 : windows;
  }
  /// Equal when they make the same filter: every field of dnf_fields()
  /// (dnf_fields.hpp) alike, an unset delay equal to taps / 2.
  bool operator==(const DnfConfig& o) const;
  void validate() const;
  [[nodiscard]] std::size_t delay() const noexcept { return signal_delay.value_or(taps / 2); }
  /// n_l = ceil(taps / b^l), b = exp(ln(taps) / (L - 1)), l = 0 .. L-1; last = 1.
  [[nodiscard]] std::vector<std::size_t> layer_sizes() const;
};

/// The Wiener stage's shapes (DnfConfig::wiener_rate).
inline constexpr std::size_t kWienerShapes = 5;

/// Samples are double at the interface; T is the net's arithmetic (double,
/// or float for speed).
template <class T>
class BasicDeepNeuronalFilter {
 public:
  explicit BasicDeepNeuronalFilter(const DnfConfig& config);

  /// One sample of signal and reference in, the cleaned (delayed) sample out.
  /// A non-finite input gives NaN for this sample, clears the delay lines and
  /// running powers (weights stay) and is counted.
  double filter(double signal, double reference) { return filter(signal, std::span<const double>(&reference, 1), true); }
  /// learn = false: the same output, without a learning step (an instant
  /// bridged over a gap of the link, whose inputs are not measurements).
  double filter(double signal, double reference, bool learn) {
    return filter(signal, std::span<const double>(&reference, 1), learn);
  }
  /// The same with the K references of config().references.
  double filter(double signal, std::span<const double> references, bool learn);

  [[nodiscard]] double remover() const noexcept { return remover_; }
  /// The net's part of the last remover, in the signal's units (the rest is
  /// the linear stage's); 0 during the warm-up.
  [[nodiscard]] double net_remover() const noexcept { return net_remover_; }
  /// The Wiener stage's part of the last remover, in the signal's units.
  [[nodiscard]] double wiener_remover() const noexcept { return wiener_remover_; }
  /// The Wiener stage's weights, one per shape (zero without the stage).
  [[nodiscard]] const std::array<double, kWienerShapes>& wiener_weights() const noexcept { return wiener_weights_; }
  [[nodiscard]] double delayed_signal() const noexcept { return delayed_signal_; }
  /// Equals the output: delayed signal minus remover.
  [[nodiscard]] double error() const noexcept { return error_; }
  [[nodiscard]] std::size_t delay() const noexcept { return config_.delay(); }
  [[nodiscard]] std::size_t divergence_events() const noexcept { return divergences_; }
  [[nodiscard]] std::size_t nonfinite_events() const noexcept { return nonfinite_; }
  /// Samples since construction or the last reset.
  [[nodiscard]] std::size_t samples() const noexcept { return samples_; }
  /// Running mean squares of the inputs (after the last filter() call);
  /// tracked only when normalising, 0 otherwise.
  [[nodiscard]] double reference_power() const noexcept { return reference_power_.front().value(); }  ///< the first reference's
  [[nodiscard]] double signal_power() const noexcept { return signal_power_.value(); }
  [[nodiscard]] const BasicNetwork<T>& network() const noexcept { return net_; }
  /// The linear path's weights (empty without one), newest tap first.
  [[nodiscard]] const std::vector<T>& linear_weights() const noexcept { return linear_; }
  /// The step scale of the last sample (1 without adaptation mode control).
  [[nodiscard]] double adaptation_weight() const noexcept { return adaptation_weight_; }
  [[nodiscard]] const DnfConfig& config() const noexcept { return config_; }

  /// Clears the delay lines, running powers and sample count; keeps weights.
  void reset();
  /// After a long gap: clears the delay lines only, keeping weights and
  /// running powers, and learns again once the lines hold new samples only.
  void restart();
  /// The whole running state: weights, delay lines, input powers, counters
  /// (dsp/state_archive.hpp); restored into a filter of the same settings it
  /// continues bit for bit.
  void archive(dsp::StateArchive& a);

  /// Settings and weights, so a trained filter can be resumed (format in
  /// docs/design/signal-preservation.md).
  void save(std::ostream& out) const;
  static BasicDeepNeuronalFilter load(std::istream& in);

 private:
  void diverged();
  void reset_band_filters();
  double next_adaptation_weight();

  DnfConfig config_;
  BasicNetwork<T> net_;
  std::vector<dsp::DelayLine<double>> reference_lines_;  // one per reference
  dsp::DelayLine<double> signal_line_;
  std::vector<dsp::RunningPower> reference_power_;       // long-term, one per reference
  dsp::RunningPower signal_power_;
  std::vector<dsp::RunningPower> burst_power_;           // short-term, one per reference
  dsp::RunningMean burst_mean_;
  std::vector<T> net_input_;
  std::vector<T> linear_;
  std::optional<dsp::BiquadCascade<double>> net_target_filter_;  // net_highpass, with the linear stage
  // The Wiener stage: its weights, the running power of the linear
  // prediction, and the learning band's filters of its shapes and target.
  std::array<double, kWienerShapes> wiener_weights_{};
  dsp::RunningPower wiener_power_;
  std::vector<dsp::BiquadCascade<double>> wiener_shape_filters_;
  std::optional<dsp::BiquadCascade<double>> wiener_target_filter_;
  double wiener_remover_ = 0.0;
  double adaptation_weight_ = 1.0;
  double remover_ = 0.0, delayed_signal_ = 0.0, error_ = 0.0, net_remover_ = 0.0;
  std::size_t samples_ = 0, divergences_ = 0, nonfinite_ = 0;
  std::size_t frozen_until_ = 0;  // no learning step up to this sample count (after a restart)
};

using DeepNeuronalFilter = BasicDeepNeuronalFilter<double>;
using DeepNeuronalFilterFloat = BasicDeepNeuronalFilter<float>;
extern template class BasicDeepNeuronalFilter<double>;
extern template class BasicDeepNeuronalFilter<float>;

}  // namespace dnfkit::dnf
