#pragma once
// Neuron activations and their derivatives, applied to a whole layer at once
// as Eigen array expressions (vectorised; the per-neuron std::tanh calls
// they replace cost a fifth of a DNF step at 100 taps).

#include <Eigen/Core>

#include <string>

namespace dnfkit::dnf {

enum class Activation {
  shifted_logistic,  ///< 1 / (1 + e^-v) - 0.5, f' = (0.5 + y)(0.5 - y)
  tanh,              ///< f' = 1 - y^2
  linear,            ///< f' = 1
  relu,              ///< f' = 1 for v > 0, else 0
};

/// y = f(v). tanh is computed as 1 - 2 / (e^{2v} + 1), which Eigen
/// vectorises (its tanh is scalar for double); the absolute error stays at
/// rounding level and it saturates to +-1 without overflow trouble.
inline void activate(Activation a, const Eigen::VectorXd& v, Eigen::VectorXd& y) {
  switch (a) {
    case Activation::shifted_logistic: y = 1.0 / (1.0 + (-v.array()).exp()) - 0.5; return;
    case Activation::tanh: y = 1.0 - 2.0 / ((2.0 * v.array()).exp() + 1.0); return;
    case Activation::linear: y = v; return;
    case Activation::relu: y = v.array().max(0.0); return;
  }
}

/// delta *= f'(v), with y = f(v).
inline void scale_by_derivative(Activation a, const Eigen::VectorXd& v, const Eigen::VectorXd& y,
                                Eigen::VectorXd& delta) {
  switch (a) {
    case Activation::shifted_logistic: delta.array() *= (0.5 + y.array()) * (0.5 - y.array()); return;
    case Activation::tanh: delta.array() *= 1.0 - y.array().square(); return;
    case Activation::linear: return;
    case Activation::relu: delta.array() *= (v.array() > 0.0).cast<double>(); return;
  }
}

Activation parse_activation(const std::string& name);
std::string to_string(Activation a);

}  // namespace dnfkit::dnf
