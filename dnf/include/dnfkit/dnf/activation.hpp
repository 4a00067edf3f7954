#pragma once
// Neuron activations and their derivatives, applied to a whole layer at once
// as Eigen array expressions (vectorised; the per-neuron std::tanh calls
// they replace cost a fifth of a DNF step at 100 taps).

#include <Eigen/Core>

#include <cstddef>

#include <string>
#include <string_view>

#include "dnfkit/dnf/kernels.hpp"

namespace dnfkit::dnf {

template <class T>
using VectorT = Eigen::Matrix<T, Eigen::Dynamic, 1>;

enum class Activation {
  shifted_logistic,  ///< 1 / (1 + e^-v) - 0.5, f' = (0.5 + y)(0.5 - y)
  tanh,              ///< f' = 1 - y^2
  linear,            ///< f' = 1
  relu,              ///< f' = 1 for v > 0, else 0
};

/// y = f(v). tanh is the active kernel set's (built on SLEEF's vector exp at
/// the CPU's width, kernels.hpp): Eigen's own tanh is scalar for double.
template <class T>
void activate(Activation a, const VectorT<T>& v, VectorT<T>& y) {
  const T half(0.5), one(1);
  switch (a) {
    case Activation::shifted_logistic: y = one / (one + (-v.array()).exp()) - half; return;
    case Activation::tanh:
      y.resize(v.size());  // allocates only on a change of size
      kernels::active<T>().tanh(v.data(), y.data(), static_cast<std::size_t>(v.size()));
      return;
    case Activation::linear: y = v; return;
    case Activation::relu: y = v.array().max(T(0)); return;
  }
}

/// delta *= f'(v), with y = f(v).
template <class T>
void scale_by_derivative(Activation a, const VectorT<T>& v, const VectorT<T>& y, VectorT<T>& delta) {
  const T half(0.5), one(1);
  switch (a) {
    case Activation::shifted_logistic: delta.array() *= (half + y.array()) * (half - y.array()); return;
    case Activation::tanh: delta.array() *= one - y.array().square(); return;
    case Activation::linear: return;
    case Activation::relu: delta.array() *= (v.array() > T(0)).template cast<T>(); return;
  }
}

/// What parse_activation accepts, for messages.
inline constexpr std::string_view activation_names = "shifted_logistic, tanh, linear or relu";
/// By name (also logistic, sigmoid); an unknown name is std::invalid_argument.
Activation parse_activation(const std::string& name);
std::string to_string(Activation a);

}  // namespace dnfkit::dnf
