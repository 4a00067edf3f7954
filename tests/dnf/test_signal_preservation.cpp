// Issue 10: adaptation mode control, the linear path and the do-no-harm
// indicator, on simulations whose truth is known.
#include <gtest/gtest.h>

#include <cmath>
#include <sstream>
#include <vector>

#include "dnfkit/datasets/simulator.hpp"
#include "dnfkit/dnf/noise_canceller.hpp"
#include "dnfkit/dsp/quality.hpp"

namespace {

using namespace dnfkit;

struct Run {
  double change_db = 0;   // the indicator's overall figure
  bool warned = false;
  double kept = 0;        // truth: least-squares gain of the output on the clean signal
};

// The ring simulation through one chain; "kept" is scored on the last 60 s.
Run clean_simulation(double crosstalk, const dnf::CancellerConfig& config) {
  const auto sim = datasets::simulate({.seconds = 120.0, .seed = 3, .crosstalk = crosstalk});
  dnf::NoiseCanceller chain(config);
  std::vector<double> out;
  for (std::size_t i = 0; i < sim.inner.size(); ++i) out.push_back(chain.process(sim.inner[i], sim.outer[i]).dnf);
  const auto truth = dnf::clean_as_output(sim.clean, config);
  const std::size_t from = out.size() - static_cast<std::size_t>(60 * sim.fs);
  double cross = 0, power = 0;
  for (std::size_t i = from; i < out.size(); ++i) {
    cross += out[i] * truth[i];
    power += truth[i] * truth[i];
  }
  const auto& m = chain.signal_loss();
  EXPECT_TRUE(m.has_value());
  return {m->overall_change_db(), m->overall_loss(), cross / power};
}

// A chain that cancels the signal through its trace in the ring: a fast
// linear path on a reference high-passed at 20 Hz, no mode control.
dnf::CancellerConfig harmful_chain() {
  auto c = dnf::CancellerConfig::defaults_for(250.0);
  c.prefilter.reference_highpass = 20.0;
  c.dnf.burst_exponent = 0.0;
  c.dnf.linear_rate = 0.1;
  c.baselines = dnf::BaselineSet::none();
  return c;
}

TEST(SignalLossMonitor, WarnsOnACrosstalkSimulationAndStaysQuietOnACleanOne) {
  const auto leaky = clean_simulation(0.5, harmful_chain());
  const auto clean = clean_simulation(0.0, harmful_chain());
  std::printf("crosstalk 0.5: %+.2f dB, kept %.3f; crosstalk 0: %+.2f dB, kept %.3f\n", leaky.change_db, leaky.kept,
              clean.change_db, clean.kept);
  // The truth first: this chain does remove signal with crosstalk, not without.
  EXPECT_LT(leaky.kept, 0.9);
  EXPECT_GT(clean.kept, 0.95);
  EXPECT_TRUE(leaky.warned);
  EXPECT_FALSE(clean.warned);
}

TEST(SignalLossMonitor, BandLiesBelowHalfTheReferenceHighPass) {
  dnf::PrefilterConfig p;
  p.reference_highpass = 40.0;
  p.signal_highpass = 0.5;
  const auto band = dnf::SignalLossMonitor::band_for(p, 250.0);
  ASSERT_TRUE(band.has_value());
  EXPECT_DOUBLE_EQ((*band)[0], 1.0);
  EXPECT_DOUBLE_EQ((*band)[1], 20.0);
  p.reference_highpass = 3.0;  // 1-1.5 Hz: narrower than an octave
  EXPECT_FALSE(dnf::SignalLossMonitor::band_for(p, 250.0).has_value());
  p.enabled = false;
  EXPECT_FALSE(dnf::SignalLossMonitor::band_for(p, 250.0).has_value());
}

TEST(SignalLossMonitor, IdenticalInputAndOutputIsZeroDecibels) {
  dnf::SignalLossMonitor m(250.0, 1.0, 20.0, 2500.0);
  for (int i = 0; i < 5000; ++i) {
    const double x = std::sin(0.3 * i) + 0.5 * std::sin(0.05 * i);
    m.push(x, x);
  }
  EXPECT_NEAR(m.overall_change_db(), 0.0, 1e-12);
  dnf::SignalLossMonitor halved(250.0, 1.0, 20.0, 2500.0);
  for (int i = 0; i < 5000; ++i) halved.push(std::sin(0.3 * i), 0.5 * std::sin(0.3 * i));
  // Half the amplitude is a quarter of the power: -6.02 dB, through linear filters exactly.
  EXPECT_NEAR(halved.overall_change_db(), 20 * std::log10(0.5), 1e-9);
  EXPECT_TRUE(halved.overall_loss());
}

// Adaptation mode control: with a steady reference every weight is 1 (q
// equals its mean); a burst raises the weight, a quiet stretch lowers it.
TEST(AdaptationModeControl, WeighsLoudStretchesOverQuietOnes) {
  dnf::DnfConfig c;
  c.taps = 10;
  c.burst_exponent = 3.0;
  c.burst_time_constant = 50.0;
  c.power_time_constant = 2000.0;
  dnf::DeepNeuronalFilter f(c);
  double steady = 0;
  for (int i = 0; i < 4000; ++i) {
    f.filter(0.0, std::sin(0.7 * i));
    steady = f.adaptation_weight();
  }
  EXPECT_NEAR(steady, 1.0, 0.15);
  double loud = 0;
  for (int i = 0; i < 100; ++i) {
    f.filter(0.0, 4.0 * std::sin(0.7 * i));
    loud = f.adaptation_weight();
  }
  EXPECT_GT(loud, 2.0);
  EXPECT_LE(loud, c.burst_weight_max);
  double quiet = 0;
  for (int i = 0; i < 300; ++i) {
    f.filter(0.0, 0.2 * std::sin(0.7 * i));
    quiet = f.adaptation_weight();
  }
  EXPECT_LT(quiet, 0.5);
  c.burst_exponent = -1.0;
  EXPECT_THROW(dnf::DeepNeuronalFilter{c}, std::invalid_argument);
}

// With the net's rate near zero (0 would turn learning off altogether), the
// linear path alone must cancel a scaled copy of the reference, as NLMS does.
TEST(LinearPath, CancelsAScaledReferenceAsNlmsDoes) {
  dnf::DnfConfig c;
  c.taps = 8;
  c.signal_delay = 0;
  c.learning_rate = 1e-9;
  c.linear_rate = 0.2;
  c.normalise = true;
  c.power_time_constant = 500.0;
  dnf::DeepNeuronalFilter f(c);
  double residual = 0, input = 0;
  for (int i = 0; i < 20000; ++i) {
    const double r = std::sin(0.31 * i) + 0.3 * std::sin(1.7 * i);
    const double e = f.filter(-2.5 * r, r);
    if (i >= 15000) {
      residual += e * e;
      input += 6.25 * r * r;
    }
  }
  EXPECT_LT(residual / input, 1e-4);
  ASSERT_EQ(f.linear_weights().size(), 8u);
}

TEST(LinearPath, SaveAndLoadContinueBitForBit) {
  dnf::DnfConfig c;
  c.taps = 12;
  c.linear_rate = 0.05;
  c.burst_exponent = 2.0;
  c.burst_time_constant = 40.0;
  c.power_time_constant = 400.0;
  dnf::DeepNeuronalFilter a(c);
  for (int i = 0; i < 3000; ++i) a.filter(std::sin(0.2 * i) + std::cos(0.9 * i), std::cos(0.9 * i));
  std::stringstream file;
  a.save(file);
  auto b = dnf::DeepNeuronalFilter::load(file);
  EXPECT_EQ(b.config(), a.config());
  EXPECT_EQ(b.linear_weights(), a.linear_weights());
  EXPECT_NE(a.linear_weights()[0], 0.0);
}

}  // namespace

namespace {

// The burst weight (up to 20) times the linear path's step must not make
// NLMS unstable: the path's step is capped at half the error.
TEST(LinearPath, BurstWeightNeverMakesItUnstable) {
  dnf::DnfConfig c;
  c.taps = 16;
  c.linear_rate = 0.9;  // any weight above 2.2 would take NLMS past its limit of 2
  c.burst_exponent = 3.0;
  c.burst_time_constant = 50.0;
  c.power_time_constant = 1000.0;
  dnf::DeepNeuronalFilter f(c);
  std::uint64_t state = 12345;
  const auto noise = [&] {  // a small LCG: deterministic, no <random> distribution differences
    state = state * 6364136223846793005ULL + 1442695040888963407ULL;
    return static_cast<double>(state >> 11) / 9007199254740992.0 - 0.5;
  };
  double worst = 0;
  for (int i = 0; i < 20000; ++i) {
    // Moderate, rare bursts: q / mean(q) is large while the power ratio
    // that divides it is not, so the weight comes near its limit of 20.
    const double gain = (i / 500) % 10 == 9 ? 1.6 : 1.0;
    const double r = gain * noise();
    const double e = f.filter(2.0 * r + 0.01 * noise(), r);
    if (i > 10000) worst = std::max(worst, std::abs(e));
  }
  EXPECT_EQ(f.divergence_events(), 0u);
  EXPECT_LT(worst, 0.5);  // the signal reaches +-1.6; cancelled, far less
}

}  // namespace
