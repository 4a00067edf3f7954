#pragma once
// Building blocks of the learning rules: error injection at any layer, its
// propagation backwards (through the transposed weights) or forwards
// (through the weights, as FCL does), and the weight update
// dw_ij = eta * delta_j * x_i. Backprop, the DNF's rule, is their
// composition.

#include <Eigen/Core>

#include <type_traits>

#include "dnfkit/dnf/network.hpp"

namespace dnfkit::dnf {

/// delta_l = error (elementwise) f'(v_l).
template <class T>
void inject_error(BasicNetwork<T>& net, std::size_t layer,
                  const Eigen::Ref<const VectorT<std::type_identity_t<T>>>& error);

/// For l = from - 1 down to `to`: delta_l = f'(v_l) (W_{l+1}^T delta_{l+1}).
template <class T>
void propagate_backward(BasicNetwork<T>& net, std::size_t from, std::size_t to = 0);

/// W_l += eta delta_l x_l^T (and bias += eta delta_l) for l in [first, last].
template <class T>
void update_weights(BasicNetwork<T>& net, double eta, std::size_t first, std::size_t last);

/// One step of error backpropagation for a single output: inject the error
/// at the output, propagate to the first layer, update every layer.
template <class T>
void backprop(BasicNetwork<T>& net, double output_error, double eta);

}  // namespace dnfkit::dnf
