#include "dnfkit/dnf/network.hpp"

#include <cmath>
#include <istream>
#include <limits>
#include <ostream>
#include <random>
#include <stdexcept>
#include <string>

namespace dnfkit::dnf {
namespace {

constexpr const char* kMagic = "dnfkit-network";
constexpr int kFormatVersion = 1;

// Uniform in [-0.5, 0.5) from the top 53 bits: the same on every platform
// (std::uniform_real_distribution is not specified bit for bit).
double uniform_weight(std::mt19937_64& rng) {
  return static_cast<double>(rng() >> 11) * (1.0 / 9007199254740992.0) - 0.5;
}

void expect_word(std::istream& in, const std::string& word) {
  std::string got;
  if (!(in >> got) || got != word) {
    throw std::runtime_error("network file: expected '" + word + "', found '" + got + "'");
  }
}

template <class T>
T read_value(std::istream& in, const char* what) {
  T v{};
  if (!(in >> v)) throw std::runtime_error(std::string("network file: cannot read ") + what);
  return v;
}

void write_matrix(std::ostream& out, const char* name, const Matrix& m) {
  out << name << '\n';
  for (Eigen::Index r = 0; r < m.rows(); ++r) {
    for (Eigen::Index c = 0; c < m.cols(); ++c) out << (c ? " " : "") << m(r, c);
    out << '\n';
  }
}

void read_matrix(std::istream& in, const char* name, Matrix& m) {
  expect_word(in, name);
  for (Eigen::Index r = 0; r < m.rows(); ++r) {
    for (Eigen::Index c = 0; c < m.cols(); ++c) {
      m(r, c) = read_value<double>(in, name);
      if (!std::isfinite(m(r, c))) throw std::runtime_error(std::string("network file: non-finite ") + name);
    }
  }
}

}  // namespace

void NetworkConfig::validate() const {
  if (inputs == 0) throw std::invalid_argument("Network: needs at least one input, got 0");
  if (layers.empty()) throw std::invalid_argument("Network: needs at least one layer, got 0");
  for (std::size_t l = 0; l < layers.size(); ++l) {
    if (layers[l].neurons == 0) {
      throw std::invalid_argument("Network: layer " + std::to_string(l) + " has 0 neurons");
    }
  }
}

Network::Network(const NetworkConfig& config) : config_(config) {
  config_.validate();
  input_ = Vector::Zero(static_cast<Eigen::Index>(config_.inputs));
  std::mt19937_64 rng(config_.seed);
  std::size_t previous = config_.inputs;
  for (const auto& spec : config_.layers) {
    Layer layer{spec.activation, Matrix(spec.neurons, previous), Vector(), Matrix(), Vector(),
                Vector::Zero(static_cast<Eigen::Index>(spec.neurons)),
                Vector::Zero(static_cast<Eigen::Index>(spec.neurons)),
                Vector::Zero(static_cast<Eigen::Index>(spec.neurons))};
    for (Eigen::Index r = 0; r < layer.weights.rows(); ++r) {
      for (Eigen::Index c = 0; c < layer.weights.cols(); ++c) layer.weights(r, c) = uniform_weight(rng);
    }
    if (config_.bias) {
      layer.bias.resize(static_cast<Eigen::Index>(spec.neurons));
      for (auto& b : layer.bias) b = uniform_weight(rng);
    }
    layer.initial_weights = layer.weights;
    layer.initial_bias = layer.bias;
    layers_.push_back(std::move(layer));
    previous = spec.neurons;
  }
}

const Vector& Network::forward(std::span<const double> input) {
  if (input.size() != inputs()) {
    // A programming error of the caller, not a data condition.
    throw std::invalid_argument("Network::forward: " + std::to_string(input.size()) + " inputs for a net of " +
                                std::to_string(inputs()));
  }
  input_ = Eigen::Map<const Vector>(input.data(), static_cast<Eigen::Index>(input.size()));
  const Vector* x = &input_;
  for (auto& layer : layers_) {
    layer.sum.noalias() = layer.weights * *x;
    if (layer.bias.size() > 0) layer.sum += layer.bias;
    activate(layer.activation, layer.sum, layer.output);
    x = &layer.output;
  }
  return layers_.back().output;
}

double Network::weight_distance(std::size_t l) const {
  const auto& layer = layers_.at(l);
  double d2 = (layer.weights - layer.initial_weights).squaredNorm();
  if (layer.bias.size() > 0) d2 += (layer.bias - layer.initial_bias).squaredNorm();
  return std::sqrt(d2);
}

void Network::reset_weights() {
  input_.setZero();
  for (auto& layer : layers_) {
    layer.weights = layer.initial_weights;
    layer.bias = layer.initial_bias;
    layer.sum.setZero();
    layer.output.setZero();
    layer.delta.setZero();
  }
}

bool Network::finite() const {
  for (const auto& layer : layers_) {
    if (!layer.weights.allFinite() || !layer.bias.allFinite()) return false;
  }
  return true;
}

std::size_t Network::connections() const noexcept {
  std::size_t n = 0;
  for (const auto& layer : layers_) n += layer.neurons() * layer.inputs();
  return n;
}

void Network::save(std::ostream& out) const {
  const auto old_precision = out.precision(std::numeric_limits<double>::max_digits10);
  out << kMagic << ' ' << kFormatVersion << '\n'
      << "inputs " << config_.inputs << '\n'
      << "bias " << (config_.bias ? 1 : 0) << '\n'
      << "seed " << config_.seed << '\n'
      << "layers " << layers_.size() << '\n';
  for (const auto& layer : layers_) {
    out << "layer " << layer.neurons() << ' ' << to_string(layer.activation) << '\n';
    write_matrix(out, "weights", layer.weights);
    write_matrix(out, "initial", layer.initial_weights);
    if (config_.bias) {
      write_matrix(out, "bias", Matrix(layer.bias.transpose()));
      write_matrix(out, "initial_bias", Matrix(layer.initial_bias.transpose()));
    }
  }
  out.precision(old_precision);
}

Network Network::load(std::istream& in) {
  expect_word(in, kMagic);
  const int version = read_value<int>(in, "format version");
  if (version != kFormatVersion) {
    throw std::runtime_error("network file: format version " + std::to_string(version) + " is not supported");
  }
  NetworkConfig config;
  expect_word(in, "inputs");
  config.inputs = read_value<std::size_t>(in, "inputs");
  expect_word(in, "bias");
  config.bias = read_value<int>(in, "bias") != 0;
  expect_word(in, "seed");
  config.seed = read_value<std::uint64_t>(in, "seed");
  expect_word(in, "layers");
  const auto count = read_value<std::size_t>(in, "layer count");
  if (count == 0 || count > 10000) throw std::runtime_error("network file: implausible layer count");
  struct Stored {
    Matrix weights, initial, bias, initial_bias;
  };
  std::vector<Stored> stored;
  for (std::size_t l = 0; l < count; ++l) {
    expect_word(in, "layer");
    LayerSpec spec;
    spec.neurons = read_value<std::size_t>(in, "neurons");
    spec.activation = parse_activation(read_value<std::string>(in, "activation"));
    const auto rows = static_cast<Eigen::Index>(spec.neurons);
    const auto cols = static_cast<Eigen::Index>(l == 0 ? config.inputs : config.layers.back().neurons);
    config.layers.push_back(spec);
    Stored s{Matrix(rows, cols), Matrix(rows, cols), Matrix(1, rows), Matrix(1, rows)};
    read_matrix(in, "weights", s.weights);
    read_matrix(in, "initial", s.initial);
    if (config.bias) {
      read_matrix(in, "bias", s.bias);
      read_matrix(in, "initial_bias", s.initial_bias);
    }
    stored.push_back(std::move(s));
  }
  Network net(config);
  for (std::size_t l = 0; l < count; ++l) {
    auto& layer = net.layers_[l];
    layer.weights = stored[l].weights;
    layer.initial_weights = stored[l].initial;
    if (config.bias) {
      layer.bias = stored[l].bias.row(0).transpose();
      layer.initial_bias = stored[l].initial_bias.row(0).transpose();
    }
  }
  return net;
}

}  // namespace dnfkit::dnf
