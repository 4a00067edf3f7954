#include "dnfkit/dnf/closed_loop_controller.hpp"

#include <cmath>
#include <istream>
#include <limits>
#include <ostream>
#include <stdexcept>

namespace dnfkit::dnf {
namespace {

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

void expect(std::istream& in, const std::string& word) {
  std::string got;
  if (!(in >> got) || got != word) {
    throw std::runtime_error("controller file: expected '" + word + "', found '" + got + "'");
  }
}

template <class T>
T read(std::istream& in, const char* what) {
  T v{};
  if (!(in >> v)) throw std::runtime_error(std::string("controller file: cannot read ") + what);
  return v;
}

}  // namespace

Learner parse_learner(const std::string& name) {
  if (name == "none") return Learner::none;
  if (name == "ico") return Learner::ico;
  if (name == "cldl") return Learner::cldl;
  if (name == "sar") return Learner::sar;
  if (name == "pam") return Learner::pam;
  if (name == "fcl") return Learner::fcl;
  if (name == "echo") return Learner::echo;
  throw std::invalid_argument("unknown learner '" + name + "' (expected none, cldl, sar, pam, fcl, echo or ico)");
}

std::string to_string(Learner learner) {
  switch (learner) {
    case Learner::none: return "none";
    case Learner::ico: return "ico";
    default: return to_string(rule_of(learner));
  }
}

void ControllerConfig::validate() const {
  if (predictors == 0) throw std::invalid_argument("controller: needs at least one predictor");
  filter_bank.validate();
  if (outputs == 0) throw std::invalid_argument("controller: needs at least one output neuron");
  if (!output_weights.empty() && output_weights.size() != outputs) {
    throw std::invalid_argument("controller: " + std::to_string(output_weights.size()) + " output weights for " +
                                std::to_string(outputs) + " output neurons");
  }
  if (!std::isfinite(input_gain)) throw std::invalid_argument("controller: input gain must be finite");
  rule.validate();
}

ClosedLoopController::ClosedLoopController(const ControllerConfig& config)
    : config_(config),
      net_((config_.validate(), network_config(config_))),
      ico_reflex_(std::vector{dsp::resonator_section(config_.filter_bank.longest_period, config_.filter_bank.q)}) {
  if (config_.output_weights.empty()) config_.output_weights.assign(config_.outputs, 1.0);
  config_.rule.rule = rule_of(config_.learner);
  for (std::size_t p = 0; p < config_.predictors; ++p) banks_.emplace_back(config_.filter_bank);
  inputs_.assign(config_.inputs(), 0.0);
  filtered_.assign(config_.filter_bank.filters, 0.0);
  if (config_.learner == Learner::ico) {
    ico_weights_.assign(config_.inputs(), 0.0);
    ico_initial_ = ico_weights_;
    ico_last_c_.assign(config_.inputs(), 0.0);
  }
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
  if (config_.learner == Learner::ico) {
    double action = 0.0;
    for (std::size_t i = 0; i < inputs_.size(); ++i) action += ico_weights_[i] * inputs_[i];
    const double u0 = ico_reflex_.filter(finite ? reflex_error : 0.0);
    const double derivative = u0 - ico_last_u0_;
    ico_last_u0_ = u0;
    if (finite) {
      // Differential Hebbian: dw_i = eta u_i du0/dt, trapezoidal in time.
      for (std::size_t i = 0; i < inputs_.size(); ++i) {
        const double c = derivative * inputs_[i];
        ico_weights_[i] += config_.rule.eta * 0.5 * (c + ico_last_c_[i]);
        ico_last_c_[i] = c;
      }
    }
    return action;
  }
  const auto& out = net_.forward(inputs_);
  double action = 0.0;
  for (std::size_t k = 0; k < config_.outputs; ++k) action += config_.output_weights[k] * out(static_cast<Eigen::Index>(k));
  if (config_.learner != Learner::none && finite) {
    (void)learn(net_, config_.rule, reflex_error, modulation);
    if (!net_.finite()) net_.reset_weights();  // an overflow must not stick
  }
  return action;
}

std::vector<double> ClosedLoopController::weight_distances() const {
  if (config_.learner == Learner::ico) {
    double d2 = 0.0;
    for (std::size_t i = 0; i < ico_weights_.size(); ++i) d2 += (ico_weights_[i] - ico_initial_[i]) * (ico_weights_[i] - ico_initial_[i]);
    return {std::sqrt(d2)};
  }
  std::vector<double> d;
  for (std::size_t l = 0; l < net_.size(); ++l) d.push_back(net_.weight_distance(l));
  return d;
}

void ClosedLoopController::save(std::ostream& out) const {
  const auto precision = out.precision(std::numeric_limits<double>::max_digits10);
  const auto& c = config_;
  out << "dnfkit-controller 1\n"
      << "learner " << to_string(c.learner) << "\npredictors " << c.predictors << "\nfilter_bank "
      << (c.filter_bank.type == dsp::FilterBankType::resonator ? "resonator" : "delay") << ' ' << c.filter_bank.filters
      << ' ' << c.filter_bank.longest_period << ' ' << c.filter_bank.shortest_period << ' ' << c.filter_bank.q
      << "\nhidden " << c.hidden.size();
  for (const auto h : c.hidden) out << ' ' << h;
  out << "\noutputs " << c.outputs << "\nactivation " << static_cast<int>(c.activation) << "\nrule " << c.rule.eta << ' '
      << c.rule.sar_sign_at_update << ' ' << static_cast<int>(c.rule.fcl_normalisation) << ' ' << c.rule.echo_epsilon
      << ' ' << c.rule.echo_max_passes << "\noutput_weights";
  for (const double w : c.output_weights) out << ' ' << w;
  out << "\ninput_gain " << c.input_gain << "\nseed " << c.seed << "\nsteps " << steps_ << "\nbanks\n";
  for (const auto& b : banks_) {
    for (const double v : b.memory()) out << v << ' ';
    out << '\n';
  }
  out << "ico " << ico_weights_.size() << ' ' << ico_last_u0_ << '\n';
  for (std::size_t i = 0; i < ico_weights_.size(); ++i) {
    out << ico_weights_[i] << ' ' << ico_initial_[i] << ' ' << ico_last_c_[i] << '\n';
  }
  for (const double v : ico_reflex_.memory()) out << v << ' ';
  out << "\nnetwork\n";
  net_.save(out);
  out.precision(precision);
}

ClosedLoopController ClosedLoopController::load(std::istream& in) {
  expect(in, "dnfkit-controller");
  if (read<int>(in, "version") != 1) throw std::runtime_error("controller file: unknown version");
  ControllerConfig c;
  expect(in, "learner");
  c.learner = parse_learner(read<std::string>(in, "learner"));
  expect(in, "predictors");
  c.predictors = read<std::size_t>(in, "predictors");
  expect(in, "filter_bank");
  c.filter_bank.type = read<std::string>(in, "filter bank type") == "delay" ? dsp::FilterBankType::delay
                                                                            : dsp::FilterBankType::resonator;
  c.filter_bank.filters = read<std::size_t>(in, "filters");
  c.filter_bank.longest_period = read<double>(in, "period");
  c.filter_bank.shortest_period = read<double>(in, "period");
  c.filter_bank.q = read<double>(in, "q");
  expect(in, "hidden");
  c.hidden.assign(read<std::size_t>(in, "hidden layers"), 0);
  for (auto& h : c.hidden) h = read<std::size_t>(in, "hidden size");
  expect(in, "outputs");
  c.outputs = read<std::size_t>(in, "outputs");
  expect(in, "activation");
  c.activation = static_cast<Activation>(read<int>(in, "activation"));
  expect(in, "rule");
  c.rule.eta = read<double>(in, "eta");
  c.rule.sar_sign_at_update = read<bool>(in, "sar variant");
  c.rule.fcl_normalisation = static_cast<ForwardNormalisation>(read<int>(in, "fcl variant"));
  c.rule.echo_epsilon = read<double>(in, "echo epsilon");
  c.rule.echo_max_passes = read<std::size_t>(in, "echo passes");
  expect(in, "output_weights");
  c.output_weights.assign(c.outputs, 0.0);
  for (auto& w : c.output_weights) w = read<double>(in, "output weight");
  expect(in, "input_gain");
  c.input_gain = read<double>(in, "input gain");
  expect(in, "seed");
  c.seed = read<std::uint64_t>(in, "seed");
  ClosedLoopController controller(c);
  expect(in, "steps");
  controller.steps_ = read<std::size_t>(in, "steps");
  expect(in, "banks");
  for (auto& b : controller.banks_) {
    std::vector<double> m(b.memory().size());
    for (auto& v : m) v = read<double>(in, "filter memory");
    b.set_memory(m);
  }
  expect(in, "ico");
  const auto n = read<std::size_t>(in, "ico size");
  if (n != controller.ico_weights_.size()) throw std::runtime_error("controller file: ICO weights of the wrong size");
  controller.ico_last_u0_ = read<double>(in, "ico u0");
  for (std::size_t i = 0; i < n; ++i) {
    controller.ico_weights_[i] = read<double>(in, "ico weight");
    controller.ico_initial_[i] = read<double>(in, "ico weight");
    controller.ico_last_c_[i] = read<double>(in, "ico trace");
  }
  std::vector<double> reflex(2);
  for (auto& v : reflex) v = read<double>(in, "reflex memory");
  controller.ico_reflex_.set_memory(reflex);
  expect(in, "network");
  controller.net_ = Network::load(in);
  if (controller.net_.inputs() != c.inputs()) throw std::runtime_error("controller file: network of the wrong shape");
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

}  // namespace dnfkit::dnf
