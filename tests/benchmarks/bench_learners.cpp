// One control step of each closed-loop learner (filter banks, forward pass,
// learning rule) for the thesis' shapes: 48 or 144 predictors through 5
// resonators (240 or 720 inputs), 11 hidden layers of 11, 3 outputs.
// Baseline in the same run: the step without learning (learner none). The
// robot runs at 33 Hz: controllers per core = steps per second / 33.

#include <benchmark/benchmark.h>

#include <cmath>
#include <vector>

#include "dnfkit/closed_loop/controller.hpp"

using namespace dnfkit;

namespace {

void BM_ControllerStep(benchmark::State& state) {
  const auto learner = static_cast<closed_loop::Learner>(state.range(0));
  const auto predictors = static_cast<std::size_t>(state.range(1));
  closed_loop::ControllerConfig c{.predictors = predictors, .hidden = std::vector<std::size_t>(11, 11), .outputs = 3,
                          .learner = learner, .rule = {.eta = std::exp(-5.0)}};
  closed_loop::ClosedLoopController controller(c);
  std::vector<double> p(predictors);
  std::size_t k = 0;
  for (auto _ : state) {
    for (std::size_t i = 0; i < p.size(); ++i) p[i] = 0.1 * std::sin(0.01 * static_cast<double>(k + i));
    benchmark::DoNotOptimize(controller.step(p, std::sin(0.02 * static_cast<double>(k)), 1.0));
    ++k;
  }
  state.SetItemsProcessed(state.iterations());
  state.SetLabel(closed_loop::to_string(learner) + ", " + std::to_string(c.inputs()) + " inputs");
  state.counters["controllers_at_33Hz"] =
      benchmark::Counter(1.0 / 33.0, benchmark::Counter::kIsIterationInvariantRate);
}

}  // namespace

BENCHMARK(BM_ControllerStep)
    ->ArgsProduct({{static_cast<long>(closed_loop::Learner::none), static_cast<long>(closed_loop::Learner::cldl),
                    static_cast<long>(closed_loop::Learner::sar), static_cast<long>(closed_loop::Learner::pam),
                    static_cast<long>(closed_loop::Learner::fcl), static_cast<long>(closed_loop::Learner::echo),
                    static_cast<long>(closed_loop::Learner::ico)},
                   {48, 144}});

BENCHMARK_MAIN();
