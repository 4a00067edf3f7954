// The offline multi-channel runner (pipeline::run_channels): 64 compound
// electrodes, 10 s each at 250 Hz with the 250 Hz defaults (50 taps, 3
// layers, the pre-filters and the guard, no baselines), run by 1 and 2
// threads. items_per_second counts channel samples; the speed-up is the
// ratio of the two rows of one run. `dnfkit clean --config` runs this code
// for every [[channel]] of a file (issue 24: at least 1.6x with 2 threads).

#include <benchmark/benchmark.h>

#include <vector>

#include "dnfkit/datasets/simulator.hpp"
#include "dnfkit/pipeline/chain.hpp"
#include "dnfkit/pipeline/channels.hpp"
#include "dnfkit/pipeline/chain_settings.hpp"

using namespace dnfkit;

namespace {

constexpr std::size_t kElectrodes = 64;

struct Cap {
  std::vector<datasets::SimRecording> electrodes;
  std::vector<pipeline::ChannelInputs> inputs;
};

const Cap& cap() {
  static const Cap c = [] {
    Cap cap;
    for (std::size_t k = 0; k < kElectrodes; ++k) {
      cap.electrodes.push_back(datasets::simulate({.seconds = 10.0, .seed = 1 + k}));
    }
    for (const auto& e : cap.electrodes) cap.inputs.push_back({e.inner, {std::span<const double>(e.outer)}});
    return cap;
  }();
  return c;
}

void BM_CleanChannels(benchmark::State& state) {
  const auto& c = cap();
  pipeline::ChainSettings settings;
  for (const auto* t : dnf::baseline_types()) settings.set(t->enabled_key, false, "benchmark");
  const auto config = settings.resolve(250.0);
  const auto threads = static_cast<std::size_t>(state.range(0));
  for (auto _ : state) {
    state.PauseTiming();
    std::vector<pipeline::Chain> chains;
    for (std::size_t k = 0; k < kElectrodes; ++k) chains.emplace_back(config).sample_weight_distances(false);
    state.ResumeTiming();
    auto out = pipeline::run_channels(chains, c.inputs, c.electrodes.front().trigger, {}, threads);
    benchmark::DoNotOptimize(out.data());
  }
  state.SetItemsProcessed(state.iterations() * static_cast<std::int64_t>(kElectrodes * c.electrodes[0].inner.size()));
}
BENCHMARK(BM_CleanChannels)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();

// `dnfkit clean --taps 100` on one channel (the defaults: pre-filters, guard,
// the LMS, NLMS and Laplace columns), without (0, the default) and with (1)
// the DNF's Wiener stage at its best setting: its cost is the ratio of the
// two rows of one run.
void BM_Clean100Taps(benchmark::State& state) {
  static const auto sim = datasets::simulate({.seconds = 60.0, .seed = 1});
  pipeline::ChainSettings settings;
  settings.set("dnf.taps", std::uint64_t{100}, "benchmark");
  if (state.range(0) == 1) {
    settings.set("dnf.wiener_rate", 0.03, "benchmark");
    settings.set("dnf.wiener_highpass", 40.0, "benchmark");
  }
  const auto config = settings.resolve(250.0);
  for (auto _ : state) {
    auto out = pipeline::clean(config, sim.inner, sim.outer, sim.trigger);
    benchmark::DoNotOptimize(out.output.channels.data());
  }
  state.SetItemsProcessed(state.iterations() * static_cast<std::int64_t>(sim.inner.size()));
}
BENCHMARK(BM_Clean100Taps)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond)->Repetitions(5)->ReportAggregatesOnly(true);

}  // namespace

BENCHMARK_MAIN();
