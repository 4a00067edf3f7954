#pragma once
// The closed-loop learning rules of the thesis, each a composition of the
// building blocks of backprop.hpp on the shared network (see
// ../shared/docs/closed-loop-learners.md for the equations):
//   CLDL  backprop of the closed-loop error E
//   SaR   the sign of the internal error travels back; the relevance
//         |f'(v_j) sum_k w_jk E| enters every layer
//   PaM   CLDL's sign (priming) times a global modulating factor
//   FCL   E injected at the first layer's neurons, travelling forward
//         through the weights, normalised (checked step by step against
//         the authors' implementation: tests/closed_loop/test_fcl_reference.cpp)
//   Echo  alternating CLDL and FCL passes until the terminating layer's
//         summed absolute weight change falls below epsilon
// A net with several output neurons gets the same E at each of them.

#include <cstddef>
#include <string>

#include "dnfkit/dnf/backprop.hpp"

namespace dnfkit::closed_loop {

// The shared network and its building blocks, from dnf/.
using dnf::BasicNetwork;
using dnf::Network;
using dnf::VectorT;

enum class LearningRule { cldl, sar, pam, fcl, echo };
LearningRule parse_learning_rule(const std::string& name);
std::string to_string(LearningRule rule);

/// FCL's normalisation of the forward-travelling error.
enum class ForwardNormalisation {
  mean_weight,     ///< divide by mean_i |w_ij| of the neuron (thesis)
  previous_layer,  ///< multiply by the previous layer's size (later published code)
};
/// mean_weight or previous_layer; anything else is std::invalid_argument.
ForwardNormalisation parse_forward_normalisation(const std::string& name);
std::string to_string(ForwardNormalisation normalisation);

struct RuleConfig {
  LearningRule rule = LearningRule::cldl;
  double eta = 0.01;
  /// SaR: the published code propagates raw deltas and takes the sign only
  /// where the weights learn; the thesis propagates the sign.
  bool sar_sign_at_update = false;
  ForwardNormalisation fcl_normalisation = ForwardNormalisation::mean_weight;
  double echo_epsilon = 1e-6;       ///< thesis
  std::size_t echo_max_passes = 10; ///< cap on CLDL+FCL pass pairs (2x this many passes)
  void validate() const;
};

/// FCL's forward pass of the error: delta_0 = first_layer_error (one value
/// per neuron of layer 0, taken as it is), then for l = 1 .. to:
/// delta_l = f'(v_l) (W_l delta_{l-1}) normalised.
template <class T>
void propagate_forward(BasicNetwork<T>& net,
                       const Eigen::Ref<const VectorT<std::type_identity_t<T>>>& first_layer_error, std::size_t to,
                       ForwardNormalisation normalisation);

/// One learning step after a forward pass. `modulation` is PaM's global
/// factor F_M (ignored by the other rules; see pam_modulation). Returns the
/// number of passes (1, Echo: the passes run). Allocates nothing.
template <class T>
std::size_t learn(BasicNetwork<T>& net, const RuleConfig& config, double error, double modulation = 1.0);

/// PaM's modulating factor F_M = |R_C(E) L_C| with R_C = exp(E dE/dt) and
/// L_C the environment cue (line following: |atan(h / d)|).
double pam_modulation(double error, double error_derivative, double cue);

}  // namespace dnfkit::closed_loop
