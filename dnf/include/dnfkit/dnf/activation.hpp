#pragma once
// Neuron activations and their derivatives (expressed through v and y =
// f(v), whichever is cheaper).

#include <cmath>
#include <string>

namespace dnfkit::dnf {

enum class Activation {
  shifted_logistic,  ///< 1 / (1 + e^-v) - 0.5, f' = (0.5 + y)(0.5 - y)
  tanh,              ///< f' = 1 - y^2
  linear,            ///< f' = 1
  relu,              ///< f' = 1 for v > 0, else 0
};

[[nodiscard]] inline double activate(Activation a, double v) noexcept {
  switch (a) {
    case Activation::shifted_logistic: return 1.0 / (1.0 + std::exp(-v)) - 0.5;
    case Activation::tanh: return std::tanh(v);
    case Activation::linear: return v;
    case Activation::relu: return v > 0.0 ? v : 0.0;
  }
  return v;
}

[[nodiscard]] inline double derivative(Activation a, double v, double y) noexcept {
  switch (a) {
    case Activation::shifted_logistic: return (0.5 + y) * (0.5 - y);
    case Activation::tanh: return 1.0 - y * y;
    case Activation::linear: return 1.0;
    case Activation::relu: return v > 0.0 ? 1.0 : 0.0;
  }
  return 1.0;
}

Activation parse_activation(const std::string& name);
std::string to_string(Activation a);

}  // namespace dnfkit::dnf
