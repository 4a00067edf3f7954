#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "dnfkit/dsp/delay_line.hpp"
#include "dnfkit/dsp/lms.hpp"
#include "support/reference.hpp"

using namespace dnfkit::dsp;

namespace {

// An unknown FIR system with energy up to Nyquist (alternating signs).
const std::vector<double> kTarget{0.6, -0.4, 0.3, -0.2, 0.15, 0.05, -0.3, 0.1};

// Runs system identification: d = target * x, e = d - y, update(e).
template <class T>
double identify(LmsFilter<T>& lms, const std::vector<double>& x, double gain = 1.0) {
  DelayLine<double> plant(kTarget.size());
  double last_error = 0.0;
  for (double v : x) {
    plant.push(gain * v);
    double d = 0.0;
    for (std::size_t k = 0; k < kTarget.size(); ++k) d += kTarget[k] * plant[k];
    const double e = d - static_cast<double>(lms.filter(static_cast<T>(gain * v)));
    lms.update(static_cast<T>(e));
    last_error = e;
  }
  return last_error;
}

}  // namespace

// Broadband input at fs = 250: a correctly aligned LMS converges to the
// target exactly (noise-free, so the residual decays geometrically).
TEST(Lms, IdentifiesAnFirSystemFromBroadbandInput) {
  const auto x = dnfkit::test::splitmix64_uniform(11, 20000);  // uniform, variance 1/3
  LmsFilter<double> lms({.taps = 12, .step = 0.05});
  identify(lms, x);
  for (std::size_t k = 0; k < 12; ++k) {
    EXPECT_NEAR(lms.weights()[k], k < kTarget.size() ? kTarget[k] : 0.0, 1e-9) << "tap " << k;
  }
}

TEST(Nlms, IdentifiesAnFirSystemFromBroadbandInput) {
  const auto x = dnfkit::test::splitmix64_uniform(12, 5000);
  LmsFilter<double> nlms({.taps = 12, .step = 0.5, .normalised = true});
  identify(nlms, x);
  for (std::size_t k = 0; k < 12; ++k) {
    EXPECT_NEAR(nlms.weights()[k], k < kTarget.size() ? kTarget[k] : 0.0, 1e-9) << "tap " << k;
  }
}

// Coefficient k must multiply x[n-k] in both the output and the update: a
// pure delay of 3 samples is learned as weight 1 at k = 3 and 0 elsewhere,
// also for an input at 100 Hz (above fs/4 = 62.5 Hz) where a one-sample
// misalignment turns the gradient around and diverges.
TEST(Lms, AlignsWeightKWithSampleNMinusK) {
  const double fs = 250.0;
  LmsFilter<double> lms({.taps = 6, .step = 0.02});
  DelayLine<double> delay(4);
  double e = 0.0;
  for (int n = 0; n < 40000; ++n) {
    const double t = n / fs;
    const double x = std::sin(2 * std::numbers::pi * 100.0 * t) + 0.5 * std::sin(2 * std::numbers::pi * 7.0 * t) +
                     std::sin(2 * std::numbers::pi * 40.0 * t + 1.0);
    delay.push(x);
    e = delay[3] - lms.filter(x);
    lms.update(e);
  }
  EXPECT_LT(std::abs(e), 1e-6);
  for (const double w : lms.weights()) EXPECT_TRUE(std::isfinite(w));
}

// NLMS normalises by the window energy, so learning does not depend on the
// input's units: volts and microvolts give the same weights.
TEST(Nlms, IndependentOfInputAmplitude) {
  const auto x = dnfkit::test::splitmix64_uniform(13, 300);
  LmsFilter<double> volts({.taps = 12, .step = 0.5, .normalised = true, .regulariser = 1e-30});
  LmsFilter<double> microvolts({.taps = 12, .step = 0.5, .normalised = true, .regulariser = 1e-30});
  identify(volts, x, 1.0);
  identify(microvolts, x, 1e-6);
  for (std::size_t k = 0; k < 12; ++k) {
    // The regulariser is 1e-18 of the smaller window energy: relative 1e-9 is ample.
    EXPECT_NEAR(microvolts.weights()[k], volts.weights()[k], 1e-9 * std::max(1.0, std::abs(volts.weights()[k])));
  }
}

TEST(Lms, NonFiniteInputOrErrorIsCountedAndSkipped) {
  const auto x = dnfkit::test::splitmix64_uniform(14, 20000);
  LmsFilter<double> lms({.taps = 12, .step = 0.05});
  identify(lms, std::vector<double>(x.begin(), x.begin() + 10000));
  const std::vector<double> before(lms.weights().begin(), lms.weights().end());
  EXPECT_TRUE(std::isnan(lms.filter(std::nan(""))));
  lms.update(1.0);  // no window since the reset: must not move the weights
  EXPECT_EQ(std::vector<double>(lms.weights().begin(), lms.weights().end()), before);
  (void)lms.filter(0.5);
  lms.update(std::numeric_limits<double>::infinity());
  EXPECT_EQ(std::vector<double>(lms.weights().begin(), lms.weights().end()), before);
  EXPECT_EQ(lms.nonfinite_events(), 2u);
  identify(lms, std::vector<double>(x.begin() + 10000, x.end()));
  for (std::size_t k = 0; k < kTarget.size(); ++k) EXPECT_NEAR(lms.weights()[k], kTarget[k], 1e-9);
}

TEST(Lms, DivergenceResetsTheWeightsInsteadOfStayingInfinite) {
  const auto x = dnfkit::test::splitmix64_uniform(15, 3000);
  LmsFilter<double> lms({.taps = 12, .step = 50.0});  // far beyond 2 / (taps * variance)
  identify(lms, x, 1e3);
  EXPECT_GT(lms.nonfinite_events(), 0u);
  for (const double w : lms.weights()) EXPECT_TRUE(std::isfinite(w));
}

TEST(Lms, RejectsBadConfig) {
  EXPECT_THROW(LmsFilter<double>({.taps = 0}), std::invalid_argument);
  EXPECT_THROW(LmsFilter<double>({.taps = 4, .step = -0.1}), std::invalid_argument);
  EXPECT_THROW(LmsFilter<double>({.taps = 4, .step = 2.0, .normalised = true}), std::invalid_argument);
  EXPECT_THROW(LmsFilter<double>({.taps = 4, .step = 0.1, .normalised = true, .regulariser = 0.0}),
               std::invalid_argument);
}
