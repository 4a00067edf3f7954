#include "dnfkit/dnf/deep_neuronal_filter.hpp"

#include <algorithm>
#include <cmath>
#include <istream>
#include <limits>
#include <ostream>
#include <stdexcept>
#include <string>

#include "dnfkit/dnf/backprop.hpp"
#include "dnfkit/dnf/dnf_fields.hpp"
#include "dnfkit/dnf/text_format.hpp"
#include "dnfkit/dsp/butterworth.hpp"
#include "dnfkit/dsp/format.hpp"

namespace dnfkit::dnf {
namespace {

using dsp::format_number;

NetworkConfig network_config(const DnfConfig& c) {
  c.validate();
  NetworkConfig n;
  n.inputs = c.net_inputs();
  n.bias = c.bias;
  n.seed = c.seed;
  const auto sizes = c.layer_sizes();
  for (std::size_t l = 0; l < sizes.size(); ++l) {
    n.layers.push_back({sizes[l], l + 1 == sizes.size() ? c.output_activation : c.activation});
  }
  return n;
}


// Version 3 added the references; a one-reference filter keeps writing 2,
// which every earlier reader reads.
// Version 4 made the linear path a stage before the net (and added
// linear_feeds_net and net_highpass): a filter with that stage writes 4.
// Version 5 added the Wiener stage (wiener_rate, wiener_highpass and its
// weights), written only by a filter that has it.
int format_version(const DnfConfig& c) {
  if (c.wiener_rate > 0.0 || c.wiener_highpass > 0.0) return 5;
  if (c.linear_rate > 0.0 || !c.linear_feeds_net || c.net_highpass > 0.0) return 4;
  return c.references == 1 ? 2 : 3;
}

}  // namespace

void DnfConfig::validate() const {
  if (taps < 1) throw std::invalid_argument("DNF: taps must be at least 1, got 0");
  if (references < 1 || references > 64) {
    throw std::invalid_argument("DNF: " + std::to_string(references) + " references, expected 1..64");
  }
  if (taps * references > 4000) {
    throw std::invalid_argument("DNF: " + std::to_string(taps) + " taps x " + std::to_string(references) +
                                " references, at most 4000 inputs");
  }
  if (layers < 1) throw std::invalid_argument("DNF: layers must be at least 1, got 0");
  // Before layer_sizes() allocates: the net (taps x taps weights in its
  // first layer) must fit the network's bounds.
  if (taps > 4000) throw std::invalid_argument("DNF: " + std::to_string(taps) + " taps, at most 4000");
  if (layers > NetworkConfig::kMaxLayers) {
    throw std::invalid_argument("DNF: " + std::to_string(layers) + " layers, at most " +
                                std::to_string(NetworkConfig::kMaxLayers));
  }
  if (delay() > 10'000'000) {
    throw std::invalid_argument("DNF: signal delay " + std::to_string(delay()) + " samples is implausibly long");
  }
  if (!std::isfinite(learning_rate) || learning_rate < 0.0) {
    throw std::invalid_argument("DNF: learning rate " + format_number(learning_rate) +
                                " must be finite and non-negative");
  }
  if (!std::isfinite(power_time_constant) || power_time_constant < 1.0) {
    throw std::invalid_argument("DNF: power time constant " + format_number(power_time_constant) +
                                " samples must be at least 1");
  }
  if (!std::isfinite(input_gain) || input_gain == 0.0) {
    throw std::invalid_argument("DNF: input gain " + format_number(input_gain) + " must be finite and non-zero");
  }
  if (!std::isfinite(burst_exponent) || burst_exponent < 0.0 || burst_exponent > 16.0) {
    throw std::invalid_argument("DNF: burst exponent " + format_number(burst_exponent) + " must lie in 0..16");
  }
  if (!std::isfinite(burst_time_constant) || burst_time_constant < 1.0) {
    throw std::invalid_argument("DNF: burst time constant " + format_number(burst_time_constant) +
                                " samples must be at least 1");
  }
  if (!(burst_weight_max >= 1.0) || !std::isfinite(burst_weight_max)) {
    throw std::invalid_argument("DNF: burst weight limit " + format_number(burst_weight_max) +
                                " must be finite and at least 1");
  }
  if (!std::isfinite(linear_rate) || linear_rate < 0.0 || linear_rate >= 1.0) {
    throw std::invalid_argument("DNF: linear path step " + format_number(linear_rate) + " must lie in [0, 1)");
  }
  if (!std::isfinite(net_highpass) || net_highpass < 0.0 || net_highpass >= 0.5) {
    throw std::invalid_argument("DNF: net high-pass " + format_number(net_highpass) +
                                " cycles per sample must lie in [0, 0.5) (below Nyquist)");
  }
  if (!std::isfinite(wiener_rate) || wiener_rate < 0.0 || wiener_rate >= 1.0) {
    throw std::invalid_argument("DNF: Wiener stage step " + format_number(wiener_rate) + " must lie in [0, 1)");
  }
  if (!std::isfinite(wiener_highpass) || wiener_highpass < 0.0 || wiener_highpass >= 0.5) {
    throw std::invalid_argument("DNF: Wiener stage high-pass " + format_number(wiener_highpass) +
                                " cycles per sample must lie in [0, 0.5) (below Nyquist)");
  }
  if (!(divergence_bound > 0.0)) {
    throw std::invalid_argument("DNF: divergence bound " + format_number(divergence_bound) + " must be positive");
  }
}

std::vector<std::size_t> DnfConfig::layer_sizes() const {
  std::vector<std::size_t> sizes;
  if (layers == 1) return {1};
  const double b = std::exp(std::log(static_cast<double>(taps)) / static_cast<double>(layers - 1));
  for (std::size_t l = 0; l + 1 < layers; ++l) {
    const double n = static_cast<double>(taps) / std::pow(b, static_cast<double>(l));
    // Guard against ceil(2.0000000000004) = 3 from rounding in pow.
    sizes.push_back(std::max<std::size_t>(1, static_cast<std::size_t>(std::ceil(n - 1e-9))));
  }
  sizes.push_back(1);  // taps / b^(L-1) = 1 exactly
  return sizes;
}

template <class T>
BasicDeepNeuronalFilter<T>::BasicDeepNeuronalFilter(const DnfConfig& config)
    : config_(config),
      net_(network_config(config)),
      reference_lines_(config.references, dsp::DelayLine<double>(config.taps)),
      signal_line_(config.delay() + 1),
      reference_power_(config.references, dsp::RunningPower(config.power_time_constant)),
      signal_power_(config.power_time_constant),
      burst_power_(config.references, dsp::RunningPower(config.burst_time_constant)),
      burst_mean_(config.power_time_constant),
      net_input_(config.net_inputs(), 0.0),
      linear_(config.linear_rate > 0.0 ? config.taps * config.references : 0, T(0)),
      wiener_power_(config.power_time_constant) {
  if (config_.linear_rate > 0.0 && config_.net_highpass > 0.0) {
    net_target_filter_.emplace(dsp::butterworth_highpass(2, 1.0, config_.net_highpass));
  }
  if (config_.has_wiener_stage() && config_.wiener_highpass > 0.0) {
    const auto band = dsp::butterworth_highpass(2, 1.0, config_.wiener_highpass);
    wiener_shape_filters_.assign(kWienerShapes, dsp::BiquadCascade<double>(band));
    wiener_target_filter_.emplace(band);
  }
  if (config_.zero_output_weights) {
    // A random output layer makes the untrained remover a random filter of
    // the reference, added to the output until learning undoes it; from zero
    // the remover starts silent (as LMS does) and the gradient reaches the
    // hidden layers as soon as the output weights move.
    auto& out = net_.layer(net_.size() - 1);
    out.weights.setZero();
    out.initial_weights.setZero();
  }
}

template <class T>
double BasicDeepNeuronalFilter<T>::filter(double signal, std::span<const double> references, bool learn) {
  const std::size_t k_refs = reference_lines_.size();
  bool finite = std::isfinite(signal) && references.size() == k_refs;
  for (const double r : references) finite = finite && std::isfinite(r);
  if (!finite) {
    ++nonfinite_;
    reset();
    remover_ = delayed_signal_ = error_ = std::numeric_limits<double>::quiet_NaN();
    return error_;
  }
  ++samples_;
  signal_line_.push(signal);
  delayed_signal_ = signal_line_[config_.delay()];

  double out_scale = 1.0;
  // The long-term reference powers are needed to normalise and to weigh bursts.
  const bool track_powers = config_.normalise || config_.burst_exponent > 0.0;
  // Unit-RMS references, divided by the number of inputs as in the published
  // filter (its taps), keep the first layer's sums O(1) for any shape.
  const auto inputs = static_cast<double>(config_.taps * k_refs);
  if (config_.normalise) out_scale = std::sqrt(signal_power_.push(signal));
  for (std::size_t k = 0; k < k_refs; ++k) {
    reference_lines_[k].push(references[k]);
    const double power = track_powers ? reference_power_[k].push(references[k]) : 0.0;
    const double in_scale = config_.normalise ? dsp::inverse_rms(power) / inputs : config_.input_gain;
    const auto window = reference_lines_[k].newest_first();
    T* input = net_input_.data() + k * config_.taps;
    for (std::size_t i = 0; i < config_.taps; ++i) input[i] = static_cast<T>(window[i] * in_scale);
  }
  // The linear stage first: NLMS on the reference windows (the chain's
  // NLMS column, but for where the running RMS scales a window), learning
  // from its own error; the net predicts
  // what it leaves, seeing its prediction beside the windows (a static
  // nonlinearity after a linear path, such as an electrode's compression,
  // is then a function of one input).
  T input_energy = 0;
  double linear_output = 0.0;
  const std::size_t window_inputs = config_.taps * k_refs;
  if (!linear_.empty()) {
    T sum = 0;
    for (std::size_t k = 0; k < window_inputs; ++k) {
      sum += linear_[k] * net_input_[k];
      input_energy += net_input_[k] * net_input_[k];
    }
    linear_output = static_cast<double>(sum);
    if (config_.feeds_net()) net_input_[window_inputs] = static_cast<T>(linear_output);
  }
  // The Wiener stage: fixed odd shapes of the linear prediction, weighted.
  std::array<double, kWienerShapes> shapes{};
  double wiener_output = 0.0;
  if (config_.has_wiener_stage()) {
    const double p_power = wiener_power_.push(linear_output);
    const double z = linear_output * dsp::inverse_rms(p_power);
    shapes = {std::tanh(4.0 * z), std::tanh(2.0 * z), std::tanh(z), std::tanh(0.5 * z), 0.25 * z * std::abs(z)};
    for (std::size_t i = 0; i < kWienerShapes; ++i) wiener_output += wiener_weights_[i] * shapes[i];
  }
  const double net_output = static_cast<double>(net_.forward(net_input_)(0));
  const double y = linear_output + wiener_output + net_output;
  // The untrained net's output is arbitrary: subtract it only once the
  // net learns, so that the warm-up passes the signal through unchanged.
  const bool learning = samples_ > config_.warmup && config_.learning_rate > 0.0;
  remover_ = learning ? y * out_scale : 0.0;
  net_remover_ = learning ? net_output * out_scale : 0.0;
  wiener_remover_ = learning ? wiener_output * out_scale : 0.0;
  // With a band for the net: its target, the residual of the stages before it there.
  const double net_target = net_target_filter_ ? net_target_filter_->filter(delayed_signal_ - (linear_output + wiener_output) *
                                                                                                  out_scale)
                                               : 0.0;
  // The Wiener stage's shapes and target in its learning band (filtered-x:
  // the same filter on both, so that the weights fitted there are the
  // weights of the whole band). The target is the linear stage's residual.
  // The linear stage's residual in the net's units: what the stage learns
  // from, and the Wiener stage's target.
  const double linear_residual = config_.normalise
                                     ? (out_scale > 0.0 ? (delayed_signal_ / out_scale) - linear_output : 0.0)
                                     : delayed_signal_ - linear_output;
  std::array<double, kWienerShapes> band_shapes = shapes;
  double wiener_target = 0.0;
  if (config_.has_wiener_stage()) {
    wiener_target = linear_residual;
    if (wiener_target_filter_) {
      wiener_target = wiener_target_filter_->filter(linear_residual);
      for (std::size_t i = 0; i < kWienerShapes; ++i) band_shapes[i] = wiener_shape_filters_[i].filter(shapes[i]);
    }
  }
  const bool update = learning && learn && samples_ > frozen_until_;
  error_ = delayed_signal_ - remover_;
  if (!std::isfinite(y) || std::abs(y) > config_.divergence_bound || !std::isfinite(error_)) {
    diverged();
    return error_;
  }
  adaptation_weight_ = config_.burst_exponent > 0.0 ? next_adaptation_weight() : 1.0;
  if (update) {
    // The error in the net's units: signal RMS when normalising. With a
    // band for the net, its target is the linear stage's residual there.
    double net_error_signal = error_;
    if (net_target_filter_) net_error_signal = net_target - net_remover_;
    const double net_error = config_.normalise ? (out_scale > 0.0 ? net_error_signal / out_scale : 0.0) : net_error_signal;
    backprop(net_, net_error, config_.learning_rate * adaptation_weight_);
    if (!linear_.empty() && input_energy > T(0)) {
      // NLMS on the linear stage's own error: a fraction of it, whatever the
      // input's size, and no burst weighting, as the NLMS baseline learns
      // (LinearStage.EqualsTheNlmsColumn: within 2.5 % of the remover).
      const T step = static_cast<T>(config_.linear_rate * linear_residual) / input_energy;
      for (std::size_t k = 0; k < window_inputs; ++k) linear_[k] += step * net_input_[k];
    }
    if (config_.has_wiener_stage()) {
      // NLMS on the shapes in the learning band. They are bounded and of
      // order 1, so the regulariser 1 (a shape energy of about 1) keeps a
      // step small where they all pass near 0.
      double band_output = 0.0, energy = 1.0;
      for (std::size_t i = 0; i < kWienerShapes; ++i) {
        band_output += wiener_weights_[i] * band_shapes[i];
        energy += band_shapes[i] * band_shapes[i];
      }
      const double step = config_.wiener_rate * (wiener_target - band_output) / energy;
      for (std::size_t i = 0; i < kWienerShapes; ++i) wiener_weights_[i] += step * band_shapes[i];
    }
    // A cheap periodic scan catches weights that overflowed without (yet)
    // reaching the output.
    if (samples_ % 1024 == 0 && !net_.finite()) diverged();
  }
  return error_;
}

template <class T>
double BasicDeepNeuronalFilter<T>::next_adaptation_weight() {
  // Each reference's short over long power; their mean makes q, and the mean
  // of the inverse ratios the NLMS-like division below.
  double ratio = 0.0, inverse = 0.0;
  bool silent = false;
  for (std::size_t k = 0; k < reference_lines_.size(); ++k) {
    const double short_power = burst_power_[k].push(reference_lines_[k][0]);
    const double long_power = reference_power_[k].value();
    silent = silent || !(short_power > 0.0);
    if (long_power > 0.0 && short_power > 0.0) {
      ratio += short_power / long_power;
      inverse += long_power / short_power;
    }
  }
  const auto k_refs = static_cast<double>(reference_lines_.size());
  const double q = ratio > 0.0 ? std::pow(ratio / k_refs, config_.burst_exponent) : 0.0;
  const double mean = burst_mean_.push(q);
  if (!(mean > 0.0) || silent) return 0.0;
  // Divided by the burst's own power ratio, as NLMS divides by the input's
  // energy: a loud stretch already makes the gradient that much larger.
  return std::min(config_.burst_weight_max, q / mean) * (inverse / k_refs);
}

template <class T>
void BasicDeepNeuronalFilter<T>::diverged() {
  ++divergences_;
  net_.reset_weights();
  std::fill(linear_.begin(), linear_.end(), T(0));
  wiener_weights_.fill(0.0);
  remover_ = net_remover_ = wiener_remover_ = 0.0;
  error_ = delayed_signal_;
}

template <class T>
void BasicDeepNeuronalFilter<T>::reset() {
  for (auto& l : reference_lines_) l.reset();
  signal_line_.reset();
  for (auto& p : reference_power_) p.reset();
  signal_power_.reset();
  for (auto& p : burst_power_) p.reset();
  burst_mean_.reset();
  samples_ = 0;
  frozen_until_ = 0;
  wiener_power_.reset();
  reset_band_filters();
}

template <class T>
void BasicDeepNeuronalFilter<T>::reset_band_filters() {
  if (net_target_filter_) net_target_filter_->reset();
  if (wiener_target_filter_) wiener_target_filter_->reset();
  for (auto& f : wiener_shape_filters_) f.reset();
}

template <class T>
void BasicDeepNeuronalFilter<T>::restart() {
  for (auto& l : reference_lines_) l.reset();
  signal_line_.reset();
  reset_band_filters();
  frozen_until_ = samples_ + config_.taps + config_.delay();
}

template <class T>
void BasicDeepNeuronalFilter<T>::archive(dsp::StateArchive& a) {
  net_.archive(a);
  for (auto& l : reference_lines_) l.archive(a);
  signal_line_.archive(a);
  for (auto& p : reference_power_) p.archive(a);
  signal_power_.archive(a);
  for (auto& p : burst_power_) p.archive(a);
  burst_mean_.archive(a);
  a.values(std::span<T>(net_input_));
  a.values(std::span<T>(linear_));
  if (net_target_filter_) net_target_filter_->archive(a);
  a.values(std::span<double>(wiener_weights_));
  wiener_power_.archive(a);
  if (wiener_target_filter_) wiener_target_filter_->archive(a);
  for (auto& f : wiener_shape_filters_) f.archive(a);
  for (double* x : {&adaptation_weight_, &remover_, &delayed_signal_, &error_, &net_remover_, &wiener_remover_}) {
    a.value(*x);
  }
  for (std::size_t* n : {&samples_, &divergences_, &nonfinite_, &frozen_until_}) a.value(*n);
}

template <class T>
void BasicDeepNeuronalFilter<T>::save(std::ostream& stream) const {
  TextWriter out(stream);
  out.line("dnfkit-dnf", format_version(config_));
  for (const auto& field : dnf_fields()) {
    if (field.since > format_version(config_)) continue;
    std::visit([&](const auto& v) { out.line(field.name, v); }, field.get(config_));
  }
  net_.save(stream);
  out.sequence("linear", linear_);
  if (format_version(config_) >= 5) out.sequence("wiener", wiener_weights_);
}

template <class T>
BasicDeepNeuronalFilter<T> BasicDeepNeuronalFilter<T>::load(std::istream& stream) {
  TextReader in(stream, "DNF file");
  // Version 1 had neither adaptation mode control nor the linear path; 3 has K references.
  const int version = in.header("dnfkit-dnf", 1, 5);
  DnfConfig c;
  for (const auto& field : dnf_fields()) {
    if (field.since > version) continue;  // a field the file predates keeps its default
    in.expect(field.name);
    switch (field.type) {
      case SettingType::count: field.set(c, in.value<std::uint64_t>(field.name)); break;
      case SettingType::number: field.set(c, in.value<double>(field.name)); break;
      case SettingType::boolean: field.set(c, in.value<bool>(field.name)); break;
      case SettingType::activation:
        field.set(c, in.parsed("an activation (" + std::string(activation_names) + ")", [](const std::string& name) {
          (void)parse_activation(name);  // throws std::invalid_argument for a bad name
          return name;
        }));
        break;
    }
  }
  // Before version 4 the net did not see the linear path's prediction.
  if (version < 4 && c.linear_rate > 0.0) c.linear_feeds_net = false;
  BasicDeepNeuronalFilter f(c);
  BasicNetwork<T> net = BasicNetwork<T>::load(stream);
  if (net.inputs() != f.net_.inputs() || net.size() != f.net_.size()) {
    throw in.error("the network does not match the settings");
  }
  f.net_ = std::move(net);
  if (version >= 2) {
    in.expect("linear");
    for (auto& w : f.linear_) w = in.finite_as<T>("a linear path weight");
  }
  if (version >= 5) {
    in.expect("wiener");
    for (auto& w : f.wiener_weights_) w = in.finite_as<double>("a Wiener stage weight");
  }
  return f;
}

template class BasicDeepNeuronalFilter<double>;
template class BasicDeepNeuronalFilter<float>;

}  // namespace dnfkit::dnf
