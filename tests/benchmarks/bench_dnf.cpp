// DNF throughput (samples per second, filter + backprop every sample) for
// 6 layers at 50..500 taps, LMS at the same taps, and the machine's limit
// for the same work: the DNF's multiply-adds per sample (forward pass,
// backward pass, weight update) done as plain Eigen products on matrices
// of the same shapes. The ratio DNF / Eigen shows the distance to the limit.

#include <benchmark/benchmark.h>

#include <random>
#include <vector>

#include "dnfkit/dnf/deep_neuronal_filter.hpp"
#include "dnfkit/dsp/lms.hpp"

using namespace dnfkit;

namespace {

std::vector<double> noise(std::size_t n) {
  std::mt19937_64 rng(7);
  std::vector<double> x(n);
  for (auto& v : x) v = static_cast<double>(rng() >> 11) * (1.0 / 9007199254740992.0) - 0.5;
  return x;
}

dnf::DnfConfig six_layers(std::size_t taps) { return {.taps = taps, .layers = 6}; }

template <class Filter>
void BM_Dnf6Layers(benchmark::State& state) {
  const auto taps = static_cast<std::size_t>(state.range(0));
  Filter f(six_layers(taps));
  const auto x = noise(4096);
  std::size_t i = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(f.filter(x[i & 4095] + 0.5 * x[(i + 7) & 4095], x[(i + 7) & 4095]));
    ++i;
  }
  state.SetItemsProcessed(state.iterations());
  state.counters["MACs"] = static_cast<double>(f.network().connections());
}
BENCHMARK_TEMPLATE(BM_Dnf6Layers, dnf::DeepNeuronalFilter)->Arg(50)->Arg(100)->Arg(200)->Arg(500);
BENCHMARK_TEMPLATE(BM_Dnf6Layers, dnf::DeepNeuronalFilterFloat)->Arg(50)->Arg(100)->Arg(200)->Arg(500);

void BM_Lms(benchmark::State& state) {
  dsp::LmsFilter<double> f({.taps = static_cast<std::size_t>(state.range(0)), .step = 1e-3});
  const auto x = noise(4096);
  std::size_t i = 0;
  for (auto _ : state) {
    const double r = x[(i + 7) & 4095];
    f.update(x[i & 4095] + 0.5 * r - f.filter(r));
    ++i;
  }
  benchmark::DoNotOptimize(f.weights().data());
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_Lms)->Arg(50)->Arg(100)->Arg(200)->Arg(500);

// The same arithmetic with nothing but Eigen: per layer W x (forward),
// W^T d (backward) and W += d x^T (update).
void BM_EigenLimitSameShapes(benchmark::State& state) {
  const auto sizes = six_layers(static_cast<std::size_t>(state.range(0))).layer_sizes();
  std::vector<dnf::Matrix> w;
  std::vector<dnf::Vector> x, y, d;
  std::size_t in = static_cast<std::size_t>(state.range(0));
  for (std::size_t n : sizes) {
    w.push_back(dnf::Matrix::Random(static_cast<Eigen::Index>(n), static_cast<Eigen::Index>(in)) * 0.01);
    x.push_back(dnf::Vector::Random(static_cast<Eigen::Index>(in)));
    y.push_back(dnf::Vector::Zero(static_cast<Eigen::Index>(n)));
    d.push_back(dnf::Vector::Random(static_cast<Eigen::Index>(n)));
    in = n;
  }
  for (auto _ : state) {
    for (std::size_t l = 0; l < w.size(); ++l) y[l].noalias() = w[l] * x[l];
    for (std::size_t l = w.size(); l-- > 1;) x[l].noalias() = w[l].transpose() * d[l];
    for (std::size_t l = 0; l < w.size(); ++l) w[l].noalias() += 1e-9 * d[l] * x[l].transpose();
    benchmark::DoNotOptimize(y.back().data());
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_EigenLimitSameShapes)->Arg(50)->Arg(100)->Arg(200)->Arg(500);

}  // namespace

BENCHMARK_MAIN();
