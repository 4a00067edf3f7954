#pragma once
// Fully connected feed-forward network. It holds weights and the per-sample
// state every learning rule needs (inputs, weighted sums, outputs, deltas);
// the rules themselves, and whatever else they compute, live apart
// (backprop.hpp, and closed_loop/learning_rules.hpp), so that every rule works on the same
// layers.

#include <Eigen/Core>

#include <cstdint>
#include <iosfwd>
#include <span>
#include <vector>

#include "dnfkit/dnf/activation.hpp"

namespace dnfkit::dsp {
class StateArchive;
}

namespace dnfkit::dnf {

template <class T>
using MatrixT = Eigen::Matrix<T, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
using Matrix = MatrixT<double>;
using Vector = VectorT<double>;

struct LayerSpec {
  std::size_t neurons = 1;
  Activation activation = Activation::tanh;
};

struct NetworkConfig {
  /// Bounds a configuration or a file is checked against before allocating:
  /// 2e7 weights are 320 MB in double with their initial copies.
  static constexpr std::size_t kMaxWeights = 20'000'000;
  static constexpr std::size_t kMaxLayers = 64;

  std::size_t inputs = 1;
  std::vector<LayerSpec> layers;  ///< first hidden layer .. output layer
  bool bias = false;              ///< signals are DC-free; off as in the thesis
  std::uint64_t seed = 1;         ///< weights uniform in [-0.5, 0.5) from this seed

  void validate() const;
};

/// T = double by default; float halves memory traffic and doubles the
/// vector width where the precision suffices.
template <class T>
struct BasicLayer {
  Activation activation;
  MatrixT<T> weights;          ///< neurons x inputs: w(j, i) from input i to neuron j
  VectorT<T> bias;             ///< empty without bias
  MatrixT<T> initial_weights;  ///< for the weight distance and reset
  VectorT<T> initial_bias;
  VectorT<T> sum;     ///< v, the weighted sums of the last forward pass
  VectorT<T> output;  ///< y = f(v)
  VectorT<T> delta;   ///< the error signal a rule placed here

  [[nodiscard]] std::size_t neurons() const noexcept { return static_cast<std::size_t>(weights.rows()); }
  [[nodiscard]] std::size_t inputs() const noexcept { return static_cast<std::size_t>(weights.cols()); }
};

template <class T>
class BasicNetwork {
 public:
  using Scalar = T;
  using Layer = BasicLayer<T>;

  explicit BasicNetwork(const NetworkConfig& config);

  /// Forward pass; returns the output layer's activations. Never allocates.
  const VectorT<T>& forward(std::span<const T> input);

  /// The input that layer l saw in the last forward pass.
  [[nodiscard]] const VectorT<T>& layer_input(std::size_t l) const noexcept {
    return l == 0 ? input_ : layers_[l - 1].output;
  }
  [[nodiscard]] std::size_t size() const noexcept { return layers_.size(); }
  [[nodiscard]] Layer& layer(std::size_t l) noexcept {
    apply_deferred_update();
    return layers_[l];
  }
  [[nodiscard]] const Layer& layer(std::size_t l) const noexcept {
    apply_deferred_update();
    return layers_[l];
  }
  [[nodiscard]] const Layer& output_layer() const noexcept { return layer(layers_.size() - 1); }

  /// Defers the first layer's update W_0 += rate delta_0 x_0^T (delta_0 as
  /// it is now, x_0 the last input) to the next forward pass, which applies
  /// it in the same pass over the weights that computes W_0 x: the largest
  /// matrix of a DNF is then read and written once per sample, not three
  /// times. Every accessor of the weights applies a deferred update first,
  /// so that nothing outside can see the difference.
  void defer_first_layer_update(T rate);
  [[nodiscard]] std::size_t inputs() const noexcept { return static_cast<std::size_t>(input_.size()); }
  [[nodiscard]] const NetworkConfig& config() const noexcept { return config_; }

  /// Euclidean distance of layer l's weights (and bias) from their initial values.
  [[nodiscard]] double weight_distance(std::size_t l) const;
  /// Restores the initial weights and clears the per-sample state.
  void reset_weights();
  /// Every weight, initial weight and per-sample value, a deferred update
  /// included (dsp/state_archive.hpp).
  void archive(dsp::StateArchive& a);
  /// True when every weight and bias is finite.
  [[nodiscard]] bool finite() const;
  /// Multiply-adds of one forward pass.
  [[nodiscard]] std::size_t connections() const noexcept;

  /// Text format, documented in dnf/README.md: settings, weights and the
  /// initial weights (so distances continue after a resume).
  void save(std::ostream& out) const;
  static BasicNetwork load(std::istream& in);

 private:
  /// Applies a deferred update now (const: it completes the last step).
  void apply_deferred_update() const noexcept {
    if (deferred_) apply_deferred_update_now();
  }
  void apply_deferred_update_now() const noexcept;

  NetworkConfig config_;
  VectorT<T> input_;
  // mutable: a deferred update is part of the last step, completed lazily.
  mutable std::vector<Layer> layers_;
  mutable VectorT<T> deferred_step_;  ///< rate * delta_0 of the deferred update
  mutable bool deferred_ = false;
};

using Layer = BasicLayer<double>;
using Network = BasicNetwork<double>;
extern template class BasicNetwork<double>;
extern template class BasicNetwork<float>;

}  // namespace dnfkit::dnf
