#include "dnfkit/closed_loop/learning_rules.hpp"

#include <array>
#include <cmath>
#include <stdexcept>

#include "dnfkit/dsp/enum_names.hpp"

namespace dnfkit::closed_loop {

using namespace dnf;  // the network and its building blocks

namespace {
constexpr std::array<dsp::EnumName<LearningRule>, 5> rule_names{{{LearningRule::cldl, "cldl"},
                                                                 {LearningRule::sar, "sar"},
                                                                 {LearningRule::pam, "pam"},
                                                                 {LearningRule::fcl, "fcl"},
                                                                 {LearningRule::echo, "echo"}}};
constexpr std::array<dsp::EnumName<ForwardNormalisation>, 2> normalisation_names{
    {{ForwardNormalisation::mean_weight, "mean_weight"}, {ForwardNormalisation::previous_layer, "previous_layer"}}};
}  // namespace

LearningRule parse_learning_rule(const std::string& name) { return dsp::from_name(rule_names, name, "learning rule"); }
std::string to_string(LearningRule rule) { return dsp::name_of(rule_names, rule); }

ForwardNormalisation parse_forward_normalisation(const std::string& name) {
  return dsp::from_name(normalisation_names, name, "forward normalisation");
}
std::string to_string(ForwardNormalisation normalisation) { return dsp::name_of(normalisation_names, normalisation); }

void RuleConfig::validate() const {
  if (!std::isfinite(eta) || eta < 0) throw std::invalid_argument("learning rule: eta must be finite and >= 0");
  if (!(echo_epsilon > 0)) throw std::invalid_argument("learning rule: echo epsilon must be positive");
  if (echo_max_passes == 0) throw std::invalid_argument("learning rule: echo needs at least one pass");
}

double pam_modulation(double error, double error_derivative, double cue) {
  return std::abs(std::exp(error * error_derivative) * cue);
}

namespace {

// The same error at every neuron of the output layer, through f'.
template <class T>
void inject_output(BasicNetwork<T>& net, double error) {
  auto& out = net.layer(net.size() - 1);
  out.delta.setConstant(static_cast<T>(error));
  scale_by_derivative(out.activation, out.sum, out.output, out.delta);
}

// PaM: each delta becomes its sign (the priming) times the global factor F_M.
template <class T>
void prime_with_sign(BasicNetwork<T>& net, double factor) {
  for (std::size_t l = 0; l < net.size(); ++l) {
    auto& d = net.layer(l).delta;
    d = d.array().sign() * static_cast<T>(factor);
  }
}

// SaR's final delta of layer l, from the travelling term T_l it holds:
// S_l R_l = sign(T_l) |f'(v_l) sum_k w_lk E|, the sum over the next layer's
// neurons (at the output, R = |f'(v) E|). Since f' >= 0 for every
// activation, it is sign(T_l) |sum_k w_lk E| scaled by f' in place: no
// per-layer store of R is needed, the rule keeps nothing in the layer.
template <class T>
void sar_finalise(BasicNetwork<T>& net, std::size_t l, double error) {
  auto& layer = net.layer(l);
  const T e = static_cast<T>(error);
  if (l + 1 == net.size()) {
    layer.delta = layer.delta.array().sign() * std::abs(e);
  } else {
    layer.delta = layer.delta.array().sign() * (net.layer(l + 1).weights.colwise().sum().transpose().array() * e).abs();
  }
  scale_by_derivative(layer.activation, layer.sum, layer.output, layer.delta);
}

// SaR: delta holds the travelling term (thesis: the sign; published: the
// raw delta) until the layer below has used it, then S R.
template <class T>
void sar_deltas(BasicNetwork<T>& net, double error, bool sign_at_update) {
  const std::size_t top = net.size() - 1;
  inject_output(net, error);
  for (std::size_t l = top; l-- > 0;) {
    auto& layer = net.layer(l);
    auto& next = net.layer(l + 1);
    if (!sign_at_update) next.delta = next.delta.array().sign();
    layer.delta.noalias() = next.weights.transpose() * next.delta;
    scale_by_derivative(layer.activation, layer.sum, layer.output, layer.delta);
    sar_finalise(net, l + 1, error);
  }
  sar_finalise(net, 0, error);
}

// delta_l = f'(v_l) (W_l delta_{l-1}) normalised, for l in [first, last], first >= 1.
template <class T>
void forward_from(BasicNetwork<T>& net, std::size_t first, std::size_t last, ForwardNormalisation n);

template <class T>
void normalise_forward(BasicLayer<T>& layer, ForwardNormalisation n) {
  if (n == ForwardNormalisation::mean_weight) {
    // Each neuron's mean |w| is formed as it is used (no stored copy).
    layer.delta.array() /= layer.weights.cwiseAbs().rowwise().mean().array().max(T(1e-30));
  } else {
    layer.delta *= static_cast<T>(layer.inputs());
  }
  scale_by_derivative(layer.activation, layer.sum, layer.output, layer.delta);
}

template <class T>
void forward_from(BasicNetwork<T>& net, std::size_t first, std::size_t last, ForwardNormalisation n) {
  for (std::size_t l = first; l <= last; ++l) {
    auto& layer = net.layer(l);
    layer.delta.noalias() = layer.weights * net.layer(l - 1).delta;
    normalise_forward(layer, n);
  }
}

// Sum over i, j of |eta delta_j x_i|: the summed absolute change the last
// update made to layer l (without keeping a copy of its weights).
template <class T>
double summed_change(const BasicNetwork<T>& net, std::size_t l, double eta) {
  return eta * static_cast<double>(net.layer(l).delta.cwiseAbs().sum()) *
         static_cast<double>(net.layer_input(l).cwiseAbs().sum());
}

}  // namespace

template <class T>
void propagate_forward(BasicNetwork<T>& net, const Eigen::Ref<const VectorT<std::type_identity_t<T>>>& first_layer_error,
                       std::size_t to, ForwardNormalisation normalisation) {
  auto& first = net.layer(0);
  if (first_layer_error.size() != first.delta.size()) {
    throw std::invalid_argument("propagate_forward: " + std::to_string(first_layer_error.size()) +
                                " errors for a first layer of " + std::to_string(first.neurons()) + " neurons");
  }
  first.delta = first_layer_error;
  forward_from(net, 1, std::min(to, net.size() - 1), normalisation);
}

template <class T>
std::size_t learn(BasicNetwork<T>& net, const RuleConfig& c, double error, double modulation) {
  const std::size_t top = net.size() - 1;
  switch (c.rule) {
    case LearningRule::cldl:
      inject_output(net, error);
      propagate_backward(net, top, 0);
      update_weights(net, c.eta, 0, top);
      return 1;
    case LearningRule::sar:
      sar_deltas(net, error, c.sar_sign_at_update);
      update_weights(net, c.eta, 0, top);
      return 1;
    case LearningRule::pam:
      inject_output(net, error);
      propagate_backward(net, top, 0);
      prime_with_sign(net, modulation);
      update_weights(net, c.eta, 0, top);
      return 1;
    case LearningRule::fcl:
      // E is the first layer's error as it stands (no weights, no f', no
      // normalisation: Porr & Miller's input layer is dnfkit's layer 0),
      // then it travels forward from layer 1.
      net.layer(0).delta.setConstant(static_cast<T>(error));
      forward_from(net, 1, top, c.fcl_normalisation);
      update_weights(net, c.eta, 0, top);
      return 1;
    case LearningRule::echo: {
      // Pass 1, 3, ...: CLDL down to layer 0; pass 2, 4, ...: layer 0's
      // internal errors forward (FCL) up to the output. Each pass ends when
      // its terminating layer changed by less than epsilon in total.
      std::size_t passes = 0;
      while (passes < 2 * c.echo_max_passes) {
        ++passes;
        inject_output(net, error);
        propagate_backward(net, top, 0);
        update_weights(net, c.eta, 0, top);
        if (top == 0 || summed_change(net, 0, c.eta) < c.echo_epsilon) break;
        ++passes;
        forward_from(net, 1, top, c.fcl_normalisation);
        update_weights(net, c.eta, 1, top);
        if (summed_change(net, top, c.eta) < c.echo_epsilon) break;
      }
      return passes;
    }
  }
  return 0;
}

#define DNFKIT_INSTANTIATE(T)                                                                                   \
  template void propagate_forward(BasicNetwork<T>&, const Eigen::Ref<const VectorT<T>>&, std::size_t,          \
                                  ForwardNormalisation);                                                        \
  template std::size_t learn(BasicNetwork<T>&, const RuleConfig&, double, double);
DNFKIT_INSTANTIATE(double)
DNFKIT_INSTANTIATE(float)
#undef DNFKIT_INSTANTIATE

}  // namespace dnfkit::closed_loop
