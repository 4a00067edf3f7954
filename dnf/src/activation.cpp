#include "dnfkit/dnf/activation.hpp"

#include <stdexcept>

namespace dnfkit::dnf {

Activation parse_activation(const std::string& name) {
  if (name == "shifted_logistic" || name == "logistic" || name == "sigmoid") return Activation::shifted_logistic;
  if (name == "tanh") return Activation::tanh;
  if (name == "linear") return Activation::linear;
  if (name == "relu") return Activation::relu;
  throw std::invalid_argument("unknown activation '" + name + "' (expected " + std::string(activation_names) + ")");
}

std::string to_string(Activation a) {
  switch (a) {
    case Activation::shifted_logistic: return "shifted_logistic";
    case Activation::tanh: return "tanh";
    case Activation::linear: return "linear";
    case Activation::relu: return "relu";
  }
  return "unknown";
}

}  // namespace dnfkit::dnf
