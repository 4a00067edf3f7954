#include "dnfkit/dnf/backprop.hpp"

namespace dnfkit::dnf {

template <class T>
void inject_error(BasicNetwork<T>& net, std::size_t l, const Eigen::Ref<const VectorT<std::type_identity_t<T>>>& error) {
  auto& layer = net.layer(l);
  layer.delta = error;
  scale_by_derivative(layer.activation, layer.sum, layer.output, layer.delta);
}

template <class T>
void propagate_backward(BasicNetwork<T>& net, std::size_t from, std::size_t to) {
  for (std::size_t l = from; l-- > to;) {
    auto& layer = net.layer(l);
    const auto& next = net.layer(l + 1);
    layer.delta.noalias() = next.weights.transpose() * next.delta;
    scale_by_derivative(layer.activation, layer.sum, layer.output, layer.delta);
  }
}

template <class T>
void update_weights(BasicNetwork<T>& net, double eta, std::size_t first, std::size_t last) {
  const T rate = static_cast<T>(eta);
  for (std::size_t l = first; l <= last; ++l) {
    auto& layer = net.layer(l);
    layer.weights.noalias() += (rate * layer.delta) * net.layer_input(l).transpose();
    if (layer.bias.size() > 0) layer.bias.noalias() += rate * layer.delta;
  }
}

template <class T>
void backprop(BasicNetwork<T>& net, double output_error, double eta) {
  const std::size_t out = net.size() - 1;
  auto& layer = net.layer(out);
  layer.delta.setConstant(static_cast<T>(output_error));
  scale_by_derivative(layer.activation, layer.sum, layer.output, layer.delta);
  propagate_backward(net, out, 0);
  update_weights(net, eta, 0, out);
}

#define DNFKIT_INSTANTIATE(T)                                                                         \
  template void inject_error(BasicNetwork<T>&, std::size_t, const Eigen::Ref<const VectorT<T>>&);   \
  template void propagate_backward(BasicNetwork<T>&, std::size_t, std::size_t);                    \
  template void update_weights(BasicNetwork<T>&, double, std::size_t, std::size_t);                \
  template void backprop(BasicNetwork<T>&, double, double);
DNFKIT_INSTANTIATE(double)
DNFKIT_INSTANTIATE(float)
#undef DNFKIT_INSTANTIATE

}  // namespace dnfkit::dnf
