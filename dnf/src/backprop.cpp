#include "dnfkit/dnf/backprop.hpp"

#include "dnfkit/dnf/kernels.hpp"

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
  const auto& kernel = kernels::active<T>();
  for (std::size_t l = first; l <= last; ++l) {
    auto& layer = net.layer(l);
    kernel.update(layer.weights.data(), net.layer_input(l).data(), layer.delta.data(), rate, layer.neurons(),
                  layer.inputs());
    if (layer.bias.size() > 0) layer.bias.noalias() += rate * layer.delta;
  }
}

// Backward step and update fused layer by layer, from the output down: each
// layer's weights are read once for delta_{l-1} = W_l^T delta_l (with the
// weights before the update, as the rule requires) and written once; the
// first layer's update is deferred to the next forward pass.
template <class T>
void backprop(BasicNetwork<T>& net, double output_error, double eta) {
  const T rate = static_cast<T>(eta);
  const auto& kernel = kernels::active<T>();
  const std::size_t out = net.size() - 1;
  auto& top = net.layer(out);
  top.delta.setConstant(static_cast<T>(output_error));
  scale_by_derivative(top.activation, top.sum, top.output, top.delta);
  for (std::size_t l = out; l > 0; --l) {
    auto& layer = net.layer(l);
    auto& below = net.layer(l - 1);
    kernel.backward_update(layer.weights.data(), net.layer_input(l).data(), layer.delta.data(), rate,
                           below.delta.data(), layer.neurons(), layer.inputs());
    if (layer.bias.size() > 0) layer.bias.noalias() += rate * layer.delta;
    scale_by_derivative(below.activation, below.sum, below.output, below.delta);
  }
  // The first layer needs no backward step: its update waits for the next
  // forward pass, which does both in one sweep of the weights.
  auto& first = net.layer(0);
  if (first.bias.size() > 0) first.bias.noalias() += rate * first.delta;
  net.defer_first_layer_update(rate);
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
