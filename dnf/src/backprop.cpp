#include "dnfkit/dnf/backprop.hpp"

namespace dnfkit::dnf {

void inject_error(Network& net, std::size_t l, const Eigen::Ref<const Vector>& error) {
  auto& layer = net.layer(l);
  layer.delta = error;
  scale_by_derivative(layer.activation, layer.sum, layer.output, layer.delta);
}

void propagate_backward(Network& net, std::size_t from, std::size_t to) {
  for (std::size_t l = from; l-- > to;) {
    auto& layer = net.layer(l);
    const auto& next = net.layer(l + 1);
    layer.delta.noalias() = next.weights.transpose() * next.delta;
    scale_by_derivative(layer.activation, layer.sum, layer.output, layer.delta);
  }
}

void update_weights(Network& net, double eta, std::size_t first, std::size_t last) {
  for (std::size_t l = first; l <= last; ++l) {
    auto& layer = net.layer(l);
    layer.weights.noalias() += (eta * layer.delta) * net.layer_input(l).transpose();
    if (layer.bias.size() > 0) layer.bias.noalias() += eta * layer.delta;
  }
}

void backprop(Network& net, double output_error, double eta) {
  const std::size_t out = net.size() - 1;
  auto& layer = net.layer(out);
  layer.delta.setConstant(output_error);
  scale_by_derivative(layer.activation, layer.sum, layer.output, layer.delta);
  propagate_backward(net, out, 0);
  update_weights(net, eta, 0, out);
}

}  // namespace dnfkit::dnf
