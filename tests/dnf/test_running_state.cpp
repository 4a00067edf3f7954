// A chain's whole running state saved and restored into a fresh chain of
// the same configuration continues bit for bit as if it had not stopped
// (issue 24: dnfkitd's chains across a restart).
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <string>
#include <vector>

#include "dnfkit/datasets/simulator.hpp"
#include "dnfkit/dnf/noise_canceller.hpp"

namespace {

using namespace dnfkit;

struct Run {
  dnf::CancellerConfig config;
  bool single_precision;
};

// Sample i of the two-reference recording: the ring and a second reference
// (the ring delayed and scaled), with a NaN at 3000 and a gap run at 5000.
void feed(dnf::NoiseCanceller& chain, const datasets::SimRecording& sim, std::size_t i, std::vector<std::vector<double>>& rows) {
  const double second = i >= 3 ? 0.7 * sim.outer[i - 3] : 0.0;
  const double refs_one[] = {sim.outer[i]};
  const double refs_two[] = {sim.outer[i], second};
  const std::span<const double> refs = chain.config().dnf.references == 1 ? std::span<const double>(refs_one)
                                                                           : std::span<const double>(refs_two);
  const double signal = i == 3000 ? std::nan("") : sim.inner[i];
  const auto row = i >= 5000 && i < 5010 ? chain.bridge(sim.trigger[i]) : chain.process(signal, refs, sim.trigger[i]);
  rows.emplace_back(row.begin(), row.end());
}

bool same_bits(const std::vector<std::vector<double>>& a, const std::vector<std::vector<double>>& b) {
  if (a.size() != b.size()) return false;
  for (std::size_t i = 0; i < a.size(); ++i) {
    if (a[i].size() != b[i].size() || std::memcmp(a[i].data(), b[i].data(), a[i].size() * sizeof(double)) != 0) return false;
  }
  return true;
}

class RunningState : public testing::TestWithParam<int> {};

TEST_P(RunningState, ARestoredChainContinuesBitForBit) {
  const auto sim = datasets::simulate({.seconds = 40.0, .seed = 5});
  auto config = dnf::CancellerConfig::defaults_for(sim.fs);
  config.dnf.warmup = 500;
  for (const auto* t : dnf::baseline_types()) config.baselines[std::string(t->enabled_key)] = true;  // every registered one
  bool single = false;
  switch (GetParam()) {
    case 1: single = true; break;
    case 2: config.dnf.references = 2; break;
    case 3: config.prefilter.enabled = false; break;
    case 4:  // every optional part of the guard's state
      config.guard.gate_low = 2.0;
      config.guard.bands = true;
      config.guard.matched_removal = 0.5;
      config.guard.noisy_db = -200.0;  // below any reading (+-99 dB): the matched fraction decides
      config.guard.quiet_db = -150.0;
      break;
    default: break;
  }
  const std::size_t n = sim.inner.size();
  for (const std::size_t cut : {std::size_t{200}, std::size_t{3000}, std::size_t{5005}, n / 2}) {
    dnf::NoiseCanceller whole(config, single), first(config, single), second(config, single);
    std::vector<std::vector<double>> expected, got, ignored;
    for (std::size_t i = 0; i < n; ++i) feed(whole, sim, i, expected);
    for (std::size_t i = 0; i < cut; ++i) feed(first, sim, i, ignored);
    second.restore_running(first.running_state());
    for (std::size_t i = 0; i < cut; ++i) got.push_back(expected[i]);
    for (std::size_t i = cut; i < n; ++i) feed(second, sim, i, got);
    EXPECT_TRUE(same_bits(expected, got)) << "cut at " << cut;
    EXPECT_EQ(second.dnf().weight_distance(0), whole.dnf().weight_distance(0));
    EXPECT_EQ(second.guard().has_value(), whole.guard().has_value());
    if (whole.guard()) {
      EXPECT_EQ(second.guard()->overall().snr_db, whole.guard()->overall().snr_db);
    }
  }
  // A chain that had not stopped differs from one that starts afresh, so the
  // test can see a state that was not restored.
  dnf::NoiseCanceller fresh(config, single), trained(config, single);
  std::vector<std::vector<double>> a, b;
  for (std::size_t i = 0; i < n / 2; ++i) feed(trained, sim, i, a);
  a.clear();
  for (std::size_t i = n / 2; i < n; ++i) {
    feed(trained, sim, i, a);
    feed(fresh, sim, i, b);
  }
  EXPECT_FALSE(same_bits(a, b));
}

std::string chain_name(const testing::TestParamInfo<int>& info) {
  const char* names[] = {"Defaults", "Float", "TwoReferences", "NoPrefilter", "GuardOptions"};
  return names[info.param];
}
INSTANTIATE_TEST_SUITE_P(Chains, RunningState, testing::Values(0, 1, 2, 3, 4), chain_name);

TEST(RunningState, AStateOfOtherSettingsIsRefused) {
  auto config = dnf::CancellerConfig::defaults_for(250.0);
  dnf::NoiseCanceller a(config);
  config.dnf.taps = 60;
  dnf::NoiseCanceller b(config);
  EXPECT_THROW(b.restore_running(a.running_state()), std::invalid_argument);
  auto longer = a.running_state();
  longer.push_back(0.0);
  dnf::NoiseCanceller c(dnf::CancellerConfig::defaults_for(250.0));
  EXPECT_THROW(c.restore_running(longer), std::invalid_argument);
}

}  // namespace
