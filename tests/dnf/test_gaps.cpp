// Issue 12: a chain bridges short gaps of a live link and restarts after
// long ones without a DC step.
#include <gtest/gtest.h>

#include <cmath>
#include <variant>
#include <vector>

#include "dnfkit/datasets/simulator.hpp"
#include "dnfkit/dnf/noise_canceller.hpp"

namespace {

using namespace dnfkit;

// The ring simulation with a large electrode offset, as real Attys data has.
constexpr double offset = 0.063;  // V

TEST(Gaps, BridgingOneSampleInFiftyKeepsTheOutputAndDoesNotLearn) {
  const auto sim = datasets::simulate({.seconds = 60.0, .seed = 2});
  const auto config = dnf::CancellerConfig::defaults_for(sim.fs);
  dnf::NoiseCanceller whole(config), bridged(config);
  double error = 0, power = 0, bridged_power = 0;
  for (std::size_t i = 0; i < sim.inner.size(); ++i) {
    const double a = whole.process(sim.inner[i] + offset, sim.outer[i] - offset)[dnf::NoiseCanceller::kDnf];
    double b = 0;
    const auto& net = std::get<0>(bridged.dnf().typed()).network();
    if (i % 50 == 25) {
      const auto before = net.output_layer().weights;
      b = bridged.bridge()[dnf::NoiseCanceller::kDnf];
      // No learning on a bridged instant.
      ASSERT_EQ(before, net.output_layer().weights);
    } else {
      b = bridged.process(sim.inner[i] + offset, sim.outer[i] - offset)[dnf::NoiseCanceller::kDnf];
    }
    ASSERT_TRUE(std::isfinite(b));
    if (i > config.dnf.warmup) {
      error += (a - b) * (a - b);
      power += a * a;
      bridged_power += b * b;
    }
  }
  // A held sample is off by the signal's change over one sample, and the
  // learning takes another path from there: the bridged run differs by
  // about half the RMS (0.49 measured since the linear stage, NLMS at 0.05,
  // learns beside the net; 0.20 with the net alone), keeps its size, and
  // never restarts (a restart per gap gave 35 mV RMS on a real link).
  EXPECT_LT(std::sqrt(error / power), 0.6);
  EXPECT_NEAR(std::sqrt(bridged_power / power), 1.0, 0.2);
}

TEST(Gaps, RestartStartsThePrefiltersAtTheNewSampleWithoutAStep) {
  const auto sim = datasets::simulate({.seconds = 30.0, .seed = 4});
  const auto config = dnf::CancellerConfig::defaults_for(sim.fs);
  dnf::NoiseCanceller chain(config), by_nan(config);
  const std::size_t half = sim.inner.size() / 2;
  double peak = 0;
  for (std::size_t i = 0; i < half; ++i) {
    const double y = chain.process(sim.inner[i] + offset, sim.outer[i])[dnf::NoiseCanceller::kSignal];
    by_nan.process(sim.inner[i] + offset, sim.outer[i]);
    if (i > config.dnf.warmup) peak = std::max(peak, std::abs(y));
  }
  chain.restart();
  by_nan.process(std::nan(""), 0.0);  // the old way: a NaN restarts from zero state
  double worst = 0, worst_by_nan = 0;
  for (std::size_t i = half; i < half + 500; ++i) {
    worst = std::max(worst, std::abs(chain.process(sim.inner[i] + offset, sim.outer[i])[dnf::NoiseCanceller::kSignal]));
    worst_by_nan = std::max(worst_by_nan, std::abs(by_nan.process(sim.inner[i] + offset, sim.outer[i])[dnf::NoiseCanceller::kSignal]));
  }
  // Restarted at rest at the new value, the high-pass output starts within
  // a few signal amplitudes (the sample it starts from is one value of the
  // signal, frozen into the baseline for the high-pass's time constant:
  // 0.22 mV measured, against a 0.09 mV peak before); from zero state it
  // starts with the 63 mV offset.
  EXPECT_LT(worst, 5 * peak);
  EXPECT_LT(worst, 0.01 * offset);
  EXPECT_GT(worst_by_nan, 0.5 * offset);
}

TEST(Gaps, BankBridgesAndRestartsEveryChain) {
  // Built one by one: GCC 12 warns wrongly about nested initialiser lists of vectors.
  std::vector<dnf::BankChannel> channels(2);
  channels[0].route.signal = 0;
  channels[0].route.references = {1};
  channels[1].route.signal = 1;
  channels[1].route.references = {0};
  for (auto& c : channels) c.config = dnf::CancellerConfig::defaults_for(250.0);
  dnf::CancellerBank bank(channels, 3, 2);
  for (int i = 0; i < 400; ++i) bank.process(std::vector<double>{std::sin(0.1 * i), std::cos(0.3 * i), i > 200 ? 1.0 : 0.0});
  const auto held = bank.bridge();
  ASSERT_EQ(held.size(), 2u);
  EXPECT_TRUE(std::isfinite(held[0][dnf::NoiseCanceller::kDnf]) && std::isfinite(held[1][dnf::NoiseCanceller::kDnf]));
  bank.restart();
  const auto after = bank.process(std::vector<double>{5.0, -5.0, 1.0});
  // At rest at the new values: the high-passed signal starts at 0.
  EXPECT_NEAR(after[0][bank.chain(0).reference_index()], 0.0, 1e-12);
}

}  // namespace
