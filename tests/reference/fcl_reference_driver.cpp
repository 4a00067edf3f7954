// Drives the authors' FCL implementation (glasgowneuro/feedforward_closedloop_learning)
// through its public API with chosen weights, inputs, errors and rate, and
// prints every per-step value as JSON: weighted sums, outputs, derivatives,
// the forward-travelling errors and the weights after the step; and the
// outputs of its filter-bank resonators. Built against one checkout of the
// reference (see generate_fcl.sh); never part of dnfkit's build.
//
// -DFCL_API_2022: the API after 2f1fd61 (FCLNeuron, std::vector arguments);
// without it, the API of early 2022 (Neuron, raw arrays).

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <string>
#include <vector>

#include "fcl.h"
#include "fcl/bandpass.h"

#ifdef FCL_API_2022
using RefNeuron = FCLNeuron;
using RefBandpass = FCLBandpass;
#else
using RefNeuron = Neuron;
using RefBandpass = Bandpass;
#endif

namespace {

// splitmix64, uniform in [-1, 1): the same generator as tests/reference/generate.py.
struct SplitMix {
  std::uint64_t state;
  double next() {
    state += 0x9E3779B97F4A7C15ULL;
    std::uint64_t z = state;
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
    z ^= z >> 31;
    return static_cast<double>(z >> 11) * (1.0 / 9007199254740992.0) * 2.0 - 1.0;
  }
};

std::string num(double v) {
  char b[40];
  std::snprintf(b, sizeof b, "%.17g", v);
  return b;
}

std::string list(const std::vector<double>& v) {
  std::string s = "[";
  for (std::size_t i = 0; i < v.size(); ++i) s += (i ? "," : "") + num(v[i]);
  return s + "]";
}

struct Case {
  std::string name, activation;
  int inputs;
  std::vector<int> layers;
  double eta, weight_scale, input_scale;
  std::vector<double> errors;  // one per step
  std::uint64_t seed;
};

RefNeuron::ActivationFunction activation_of(const std::string& a) {
  if (a == "linear") return RefNeuron::LINEAR;
  if (a == "relu") return RefNeuron::RELU;
  return RefNeuron::TANH;
}

std::string run_case(const Case& c) {
  SplitMix rng{c.seed};
#ifdef FCL_API_2022
  FeedforwardClosedloopLearning fcl(c.inputs, c.layers);
#else
  std::vector<int> layer_sizes = c.layers;
  FeedforwardClosedloopLearning fcl(c.inputs, layer_sizes.data(), static_cast<int>(layer_sizes.size()));
#endif
  fcl.setActivationFunction(activation_of(c.activation));
  fcl.setLearningRate(c.eta);
  fcl.setMomentum(0);
  fcl.setDecay(0);
  fcl.setBias(0);  // dnfkit's closed-loop nets have no bias
  fcl.setLearningRateDiscountFactor(1);
  // The weights: uniform in +-weight_scale, layer by layer, row by row.
  std::string init = "[";
  for (int l = 0; l < fcl.getNumLayers(); ++l) {
    auto* layer = fcl.getLayer(static_cast<unsigned>(l));
    init += (l ? "," : "") + std::string("[");
    for (int j = 0; j < layer->getNneurons(); ++j) {
      std::vector<double> row;
      auto* n = layer->getNeuron(j);
      for (int i = 0; i < n->getNinputs(); ++i) {
        const double w = c.weight_scale * rng.next();
        n->setWeight(i, w);
        row.push_back(w);
      }
      n->setBiasWeight(0);
      init += (j ? "," : "") + list(row);
    }
    init += "]";
  }
  init += "]";
  // The error vector is as long as the inputs (2022 API) and the first layer.
  const std::size_t error_size = static_cast<std::size_t>(std::max(c.inputs, c.layers[0]));
  std::string steps = "[";
  for (std::size_t t = 0; t < c.errors.size(); ++t) {
    std::vector<double> input(static_cast<std::size_t>(c.inputs));
    for (auto& x : input) x = c.input_scale * rng.next();
    std::vector<double> error(error_size, c.errors[t]);
#ifdef FCL_API_2022
    fcl.doStep(input, error);
#else
    fcl.doStep(input.data(), error.data());
#endif
    std::string layers = "[";
    for (int l = 0; l < fcl.getNumLayers(); ++l) {
      auto* layer = fcl.getLayer(static_cast<unsigned>(l));
      std::vector<double> sum, out, deriv, err;
      std::string weights = "[";
      for (int j = 0; j < layer->getNneurons(); ++j) {
        auto* n = layer->getNeuron(j);
        sum.push_back(n->getSum());
        out.push_back(n->getOutput());
        deriv.push_back(n->dActivation());
        err.push_back(n->getError());
        std::vector<double> row;
        for (int i = 0; i < n->getNinputs(); ++i) row.push_back(n->getWeight(i));
        weights += (j ? "," : "") + list(row);
      }
      weights += "]";
      layers += std::string(l ? "," : "") + "{\"sum\":" + list(sum) + ",\"output\":" + list(out) +
                ",\"derivative\":" + list(deriv) + ",\"error\":" + list(err) + ",\"weights_after\":" + weights + "}";
    }
    layers += "]";
    steps += std::string(t ? "," : "") + "{\"input\":" + list(input) + ",\"error\":" + num(c.errors[t]) +
             ",\"layers\":" + layers + "}";
  }
  steps += "]";
  std::string sizes = "[";
  for (std::size_t l = 0; l < c.layers.size(); ++l) sizes += (l ? "," : "") + std::to_string(c.layers[l]);
  sizes += "]";
  return "{\"name\":\"" + c.name + "\",\"activation\":\"" + c.activation + "\",\"inputs\":" +
         std::to_string(c.inputs) + ",\"layers\":" + sizes + ",\"eta\":" + num(c.eta) +
         ",\"initial_weights\":" + init + ",\"steps\":" + steps + "}";
}

// One resonator of the reference's filter bank (period T: f = 1/T,
// damping 0.51 as its filter bank uses), fed an impulse, then a step,
// then splitmix noise.
std::string run_resonator(double period) {
  RefBandpass bp;
  bp.setParameters(1.0 / period, 0.51);
  bp.reset();  // setParameters leaves the state of its normalisation run
  SplitMix rng{7};
  std::vector<double> in, out;
  for (int n = 0; n < 120; ++n) {
    const double x = n == 1 ? 1.0 : n >= 40 && n < 80 ? 1.0 : n >= 80 ? rng.next() : 0.0;
    in.push_back(x);
    out.push_back(bp.filter(x));
  }
  return "{\"period\":" + num(period) + ",\"q\":0.51,\"input\":" + list(in) + ",\"output\":" + list(out) + "}";
}

}  // namespace

int main(int argc, char** argv) {
  const std::string commit = argc > 1 ? argv[1] : "unknown";
  const std::vector<double> errs6{0.5, -0.3, 0.8, 0.1, -0.6, 0.4};
  const std::vector<Case> cases{
      {"tanh 5-4-3-2", "tanh", 5, {4, 3, 2}, 0.05, 0.6, 1.0, errs6, 11},
      {"tanh 6-3-3-3-3-1 (deep)", "tanh", 6, {3, 3, 3, 3, 1}, 0.02, 0.8, 1.0, errs6, 12},
      {"linear 4-3-2", "linear", 4, {3, 2}, 0.1, 0.5, 1.0, errs6, 13},
      {"relu 5-4-2", "relu", 5, {4, 2}, 0.1, 0.5, 1.0, errs6, 14},
      {"tanh 8-3 (one layer above the first)", "tanh", 8, {3, 2}, 0.1, 0.3, 2.0, errs6, 15},
      {"tanh 6-4 (first layer only)", "tanh", 6, {4}, 0.1, 0.5, 1.0, errs6, 16},
      {"tanh 12-5-5-3 large rate", "tanh", 12, {5, 5, 3}, 0.5, 0.4, 1.0, errs6, 17},
  };
  std::printf("{\"commit\":\"%s\",\"cases\":[", commit.c_str());
  for (std::size_t k = 0; k < cases.size(); ++k) std::printf("%s%s", k ? "," : "", run_case(cases[k]).c_str());
  std::printf("],\"resonators\":[");
  const double periods[] = {30.0, 10.0, 5.0, 3.0, 2.0};
  for (std::size_t k = 0; k < 5; ++k) std::printf("%s%s", k ? "," : "", run_resonator(periods[k]).c_str());
  std::printf("]}\n");
  return 0;
}
