#include "dnfkit/closed_loop/controller.hpp"

#include <array>
#include <cmath>
#include <istream>
#include <ostream>
#include <stdexcept>

#include "dnfkit/dnf/text_format.hpp"
#include "dnfkit/dsp/enum_names.hpp"

namespace dnfkit::closed_loop {

using namespace dnf;  // the network and its building blocks
namespace {

constexpr std::string_view kMagic = "dnfkit-controller";
// 2: the learner's state alone after the filter banks (1 held both ICO's
// and a network's), enums by name.
constexpr int kFormatVersion = 2;

NetworkConfig network_config(const ControllerConfig& c) {
  NetworkConfig n{.inputs = c.inputs(), .seed = c.seed};
  for (const auto h : c.hidden) n.layers.push_back({h, c.activation});
  n.layers.push_back({c.outputs, c.activation});
  return n;
}

LearningRule rule_of(Learner l) {
  switch (l) {
    case Learner::sar: return LearningRule::sar;
    case Learner::pam: return LearningRule::pam;
    case Learner::fcl: return LearningRule::fcl;
    case Learner::echo: return LearningRule::echo;
    default: return LearningRule::cldl;
  }
}

std::unique_ptr<PredictiveLearner> make_learner(const ControllerConfig& c) {
  switch (c.learner) {
    case Learner::ico: return std::make_unique<IcoLearner>(c);
    case Learner::none:
    case Learner::cldl:
    case Learner::sar:
    case Learner::pam:
    case Learner::fcl:
    case Learner::echo: return std::make_unique<NetworkLearner>(c);
  }
  throw std::invalid_argument("controller: unknown learner");
}

dsp::FilterBankType parse_filter_bank_type(const std::string& name) {
  if (name == "resonator") return dsp::FilterBankType::resonator;
  if (name == "delay") return dsp::FilterBankType::delay;
  throw std::invalid_argument("unknown filter bank type '" + name + "'");
}

const char* to_string(dsp::FilterBankType type) {
  return type == dsp::FilterBankType::delay ? "delay" : "resonator";
}

}  // namespace

namespace {
constexpr std::array<dsp::EnumName<Learner>, 7> learner_names{{{Learner::none, "none"},
                                                               {Learner::cldl, "cldl"},
                                                               {Learner::sar, "sar"},
                                                               {Learner::pam, "pam"},
                                                               {Learner::fcl, "fcl"},
                                                               {Learner::echo, "echo"},
                                                               {Learner::ico, "ico"}}};
}  // namespace

Learner parse_learner(const std::string& name) { return dsp::from_name(learner_names, name, "learner"); }
std::string to_string(Learner learner) { return dsp::name_of(learner_names, learner); }

void ControllerConfig::validate() const {
  if (predictors == 0) throw std::invalid_argument("controller: needs at least one predictor");
  filter_bank.validate();
  // Bounded before the banks are built (a controller file may say anything).
  constexpr std::size_t max_inputs = 1'000'000;
  if (predictors > max_inputs || filter_bank.filters > max_inputs / predictors) {
    throw std::invalid_argument("controller: " + std::to_string(predictors) + " predictors x " +
                                std::to_string(filter_bank.filters) + " filters, at most " +
                                std::to_string(max_inputs) + " inputs");
  }
  if (outputs == 0) throw std::invalid_argument("controller: needs at least one output neuron");
  if (!output_weights.empty() && output_weights.size() != outputs) {
    throw std::invalid_argument("controller: " + std::to_string(output_weights.size()) + " output weights for " +
                                std::to_string(outputs) + " output neurons");
  }
  if (!std::isfinite(input_gain)) throw std::invalid_argument("controller: input gain must be finite");
  rule.validate();
}

// --- the network learners

NetworkLearner::NetworkLearner(const ControllerConfig& config)
    : net_(network_config(config)),
      rule_(config.rule),
      output_weights_(config.output_weights),
      learning_(config.learner != Learner::none) {
  rule_.rule = rule_of(config.learner);
  if (output_weights_.empty()) output_weights_.assign(config.outputs, 1.0);
  if (config.learner == Learner::fcl) {
    // FCL's error travels the activity's path, so every output learns to
    // respond to the predictors with the sign of its forward gain from the
    // first layer. With weights of both signs that sign is the seed's: the
    // learned action opposes the reflex on most seeds and the error grows
    // (docs/design/closed-loop.md, "FCL and the authors' implementation"). Non-negative
    // weights, as the thesis' own simulator draws them, make every forward
    // gain positive.
    for (std::size_t l = 0; l < net_.size(); ++l) {
      auto& layer = net_.layer(l);
      layer.weights = layer.weights.cwiseAbs();
      layer.initial_weights = layer.weights;
    }
  }
}

double NetworkLearner::step(std::span<const double> inputs, double reflex_error, double modulation, bool error_valid) {
  const auto& out = net_.forward(inputs);
  double action = 0.0;
  for (std::size_t k = 0; k < output_weights_.size(); ++k) action += output_weights_[k] * out(static_cast<Eigen::Index>(k));
  if (learning_ && error_valid) {
    (void)learn(net_, rule_, reflex_error, modulation);
    if (!net_.finite()) net_.reset_weights();  // an overflow must not stick
  }
  return action;
}

std::vector<double> NetworkLearner::weight_distances() const {
  std::vector<double> d;
  for (std::size_t l = 0; l < net_.size(); ++l) d.push_back(net_.weight_distance(l));
  return d;
}

void NetworkLearner::save(TextWriter& out) const {
  out.line("network");
  net_.save(out.stream());
}

void NetworkLearner::load(TextReader& in) {
  in.expect("network");
  Network loaded = Network::load(in.stream());
  bool same_shape = loaded.inputs() == net_.inputs() && loaded.size() == net_.size();
  for (std::size_t l = 0; same_shape && l < net_.size(); ++l) {
    same_shape = loaded.layer(l).neurons() == net_.layer(l).neurons() &&
                 loaded.layer(l).activation == net_.layer(l).activation;
  }
  if (!same_shape) throw in.error("the network does not match the controller's settings");
  net_ = std::move(loaded);
}

std::unique_ptr<PredictiveLearner> NetworkLearner::clone() const { return std::make_unique<NetworkLearner>(*this); }

// --- ICO

IcoLearner::IcoLearner(const ControllerConfig& config)
    : eta_(config.rule.eta),
      weights_(config.inputs(), 0.0),
      initial_(weights_),
      last_correlation_(config.inputs(), 0.0),
      reflex_(std::vector{dsp::resonator_section(config.filter_bank.longest_period, config.filter_bank.q)}) {}

double IcoLearner::step(std::span<const double> inputs, double reflex_error, double /*modulation*/, bool error_valid) {
  double action = 0.0;
  for (std::size_t i = 0; i < inputs.size(); ++i) action += weights_[i] * inputs[i];
  const double u0 = reflex_.filter(error_valid ? reflex_error : 0.0);
  const double derivative = u0 - last_u0_;
  last_u0_ = u0;
  if (error_valid) {
    // Differential Hebbian: dw_i = eta u_i du0/dt, trapezoidal in time.
    for (std::size_t i = 0; i < inputs.size(); ++i) {
      const double c = derivative * inputs[i];
      weights_[i] += eta_ * 0.5 * (c + last_correlation_[i]);
      last_correlation_[i] = c;
    }
  }
  return action;
}

std::vector<double> IcoLearner::weight_distances() const {
  double d2 = 0.0;
  for (std::size_t i = 0; i < weights_.size(); ++i) d2 += (weights_[i] - initial_[i]) * (weights_[i] - initial_[i]);
  return {std::sqrt(d2)};
}

void IcoLearner::save(TextWriter& out) const {
  out.line("ico", weights_.size(), last_u0_);
  for (std::size_t i = 0; i < weights_.size(); ++i) out.line("w", weights_[i], initial_[i], last_correlation_[i]);
  out.sequence("reflex", reflex_.memory());
}

void IcoLearner::load(TextReader& in) {
  const auto n = in.field<std::size_t>("ico");
  if (n != weights_.size()) throw in.error(std::to_string(weights_.size()) + " ICO weights", std::to_string(n));
  last_u0_ = in.finite("ico u0");
  for (std::size_t i = 0; i < n; ++i) {
    in.expect("w");
    weights_[i] = in.finite("ico weight");
    initial_[i] = in.finite("ico initial weight");
    last_correlation_[i] = in.finite("ico correlation");
  }
  in.expect("reflex");
  std::vector<double> memory(reflex_.memory().size());
  for (auto& v : memory) v = in.finite("reflex memory");
  reflex_.set_memory(memory);
}

std::unique_ptr<PredictiveLearner> IcoLearner::clone() const { return std::make_unique<IcoLearner>(*this); }

// --- the controller

ClosedLoopController::ClosedLoopController(const ControllerConfig& config) : config_(config) {
  config_.validate();
  if (config_.output_weights.empty()) config_.output_weights.assign(config_.outputs, 1.0);
  config_.rule.rule = rule_of(config_.learner);
  for (std::size_t p = 0; p < config_.predictors; ++p) banks_.emplace_back(config_.filter_bank);
  inputs_.assign(config_.inputs(), 0.0);
  filtered_.assign(config_.filter_bank.filters, 0.0);
  learner_ = make_learner(config_);
}

ClosedLoopController::ClosedLoopController(const ClosedLoopController& other)
    : config_(other.config_),
      banks_(other.banks_),
      inputs_(other.inputs_),
      filtered_(other.filtered_),
      learner_(other.learner_->clone()),
      steps_(other.steps_) {}

ClosedLoopController& ClosedLoopController::operator=(const ClosedLoopController& other) {
  if (this != &other) *this = ClosedLoopController(other);
  return *this;
}

double ClosedLoopController::step(std::span<const double> predictors, double reflex_error, double modulation) {
  if (predictors.size() != config_.predictors) {
    throw std::invalid_argument("controller: " + std::to_string(predictors.size()) + " predictors, configured for " +
                                std::to_string(config_.predictors));
  }
  // A non-finite error or predictor would poison every weight: skip learning.
  const bool finite = std::isfinite(reflex_error) && std::isfinite(modulation);
  const std::size_t width = config_.filter_bank.filters;
  for (std::size_t p = 0; p < predictors.size(); ++p) {
    banks_[p].filter(std::isfinite(predictors[p]) ? predictors[p] : 0.0, filtered_);
    for (std::size_t k = 0; k < width; ++k) inputs_[p * width + k] = config_.input_gain * filtered_[k];
  }
  ++steps_;
  return learner_->step(inputs_, reflex_error, modulation, finite);
}

void ClosedLoopController::save(std::ostream& stream) const {
  TextWriter out(stream);
  const auto& c = config_;
  const auto& bank = c.filter_bank;
  out.line(kMagic, kFormatVersion)
      .line("learner", to_string(c.learner))
      .line("predictors", c.predictors)
      .line("filter_bank", to_string(bank.type), bank.filters, bank.longest_period, bank.shortest_period, bank.q)
      .line("hidden_layers", c.hidden.size());
  out.sequence("hidden_sizes", c.hidden)
      .line("outputs", c.outputs)
      .line("activation", to_string(c.activation))
      .line("rule", c.rule.eta, c.rule.sar_sign_at_update, to_string(c.rule.fcl_normalisation), c.rule.echo_epsilon,
            c.rule.echo_max_passes)
      .sequence("output_weights", c.output_weights)
      .line("input_gain", c.input_gain)
      .line("seed", c.seed)
      .line("steps", steps_)
      .line("banks", banks_.size());
  for (const auto& b : banks_) out.sequence("bank", b.memory());
  learner_->save(out);
}

ClosedLoopController ClosedLoopController::load(std::istream& stream) {
  TextReader in(stream, "controller file");
  in.header(kMagic, kFormatVersion);
  ControllerConfig c;
  in.expect("learner");
  c.learner = in.parsed("a learner (none, cldl, sar, pam, fcl, echo or ico)", parse_learner);
  c.predictors = in.field<std::size_t>("predictors");
  in.expect("filter_bank");
  c.filter_bank.type = in.parsed("a filter bank type (resonator or delay)", parse_filter_bank_type);
  c.filter_bank.filters = in.value<std::size_t>("filters");
  c.filter_bank.longest_period = in.value<double>("longest period");
  c.filter_bank.shortest_period = in.value<double>("shortest period");
  c.filter_bank.q = in.value<double>("q");
  // Sizes are checked before they size anything: a corrupted count must not
  // allocate without bound.
  const auto hidden = in.field<std::size_t>("hidden_layers");
  if (hidden > 10000) throw in.error("hidden_layers (at most 10000)", std::to_string(hidden));
  in.expect("hidden_sizes");
  c.hidden.assign(hidden, 0);
  for (auto& h : c.hidden) h = in.value<std::size_t>("hidden size");
  c.outputs = in.field<std::size_t>("outputs");
  if (c.outputs == 0 || c.outputs > 100000) throw in.error("outputs (1 to 100000)", std::to_string(c.outputs));
  in.expect("activation");
  c.activation = in.parsed("an activation (" + std::string(activation_names) + ")", parse_activation);
  in.expect("rule");
  c.rule.eta = in.value<double>("eta");
  c.rule.sar_sign_at_update = in.value<bool>("SaR variant");
  c.rule.fcl_normalisation = in.parsed("an FCL normalisation (mean_weight or previous_layer)", parse_forward_normalisation);
  c.rule.echo_epsilon = in.value<double>("echo epsilon");
  c.rule.echo_max_passes = in.value<std::size_t>("echo passes");
  in.expect("output_weights");
  c.output_weights.assign(c.outputs, 0.0);
  for (auto& w : c.output_weights) w = in.value<double>("output weight");
  c.input_gain = in.field<double>("input_gain");
  c.seed = in.field<std::uint64_t>("seed");
  ClosedLoopController controller = [&] {
    try {
      return ClosedLoopController(c);
    } catch (const std::invalid_argument& e) {
      throw in.error(std::string("invalid settings: ") + e.what());
    }
  }();
  controller.steps_ = in.field<std::size_t>("steps");
  const auto banks = in.field<std::size_t>("banks");
  if (banks != controller.banks_.size()) throw in.error(std::to_string(controller.banks_.size()) + " banks", std::to_string(banks));
  for (auto& b : controller.banks_) {
    in.expect("bank");
    std::vector<double> memory(b.memory().size());
    for (auto& v : memory) v = in.finite("filter memory");
    b.set_memory(memory);
  }
  controller.learner_->load(in);
  return controller;
}

SuccessDetector::SuccessDetector(double fraction, std::size_t hold, std::size_t after)
    : fraction_(fraction), hold_(hold), after_(after) {}

bool SuccessDetector::update(double error) {
  ++step_;
  const double e = std::abs(error);
  if (std::isfinite(e)) max_ = std::max(max_, e);
  if (success_) return true;
  if (step_ <= after_) return false;
  run_ = std::isfinite(e) && e < fraction_ * max_ ? run_ + 1 : 0;
  if (run_ >= hold_) success_ = step_;
  return success_.has_value();
}

}  // namespace dnfkit::closed_loop
