#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "dnfkit/dsp/biquad.hpp"
#include "dnfkit/dsp/butterworth.hpp"
#include "support/reference.hpp"

using namespace dnfkit::dsp;

namespace {
std::vector<double> run(BiquadCascade<double>& f, const std::vector<double>& x) {
  std::vector<double> y;
  for (double v : x) y.push_back(f.filter(v));
  return y;
}
}  // namespace

TEST(BiquadCascade, BlockCallsEqualPerSampleCalls) {
  const auto x = dnfkit::test::splitmix64_uniform(1, 5000);
  BiquadCascade<double> a(butterworth_lowpass(6, 250.0, 40.0)), b(butterworth_lowpass(6, 250.0, 40.0));
  const auto expected = run(a, x);
  std::vector<double> y(x.size());
  b.filter(std::span<const double>(x), std::span<double>(y));
  EXPECT_EQ(y, expected);
  b.reset();
  auto inplace = x;
  b.filter(std::span<double>(inplace));
  EXPECT_EQ(inplace, expected);
  std::vector<double> short_out(10);
  EXPECT_THROW(b.filter(std::span<const double>(x), std::span<double>(short_out)), std::invalid_argument);
}

TEST(BiquadCascade, ResetClearsStateOnly) {
  const auto x = dnfkit::test::splitmix64_uniform(2, 1000);
  BiquadCascade<double> f(butterworth_highpass(2, 250.0, 0.5));
  const auto first = run(f, x);
  f.reset();
  EXPECT_EQ(run(f, x), first);  // same coefficients, fresh state
}

TEST(BiquadCascade, ImpulseResponseOfOneSection) {
  // y[n] = x[n] + 0.5 y[n-1]  =>  h[n] = 0.5^n
  BiquadCascade<double> f({{1.0, 0.0, 0.0, 1.0, -0.5, 0.0}});
  EXPECT_DOUBLE_EQ(f.filter(1.0), 1.0);
  for (int n = 1; n < 10; ++n) EXPECT_DOUBLE_EQ(f.filter(0.0), std::pow(0.5, n));
}

TEST(BiquadCascade, NormalisesA0) {
  BiquadCascade<double> f({{2.0, 0.0, 0.0, 2.0, -1.0, 0.0}});
  EXPECT_DOUBLE_EQ(f.sections()[0].a1, -0.5);
  EXPECT_DOUBLE_EQ(f.filter(1.0), 1.0);
}

TEST(BiquadCascade, NonFiniteSampleDoesNotPoisonTheFilter) {
  const auto x = dnfkit::test::splitmix64_uniform(3, 2000);
  for (double bad : {std::numeric_limits<double>::quiet_NaN(), std::numeric_limits<double>::infinity()}) {
    BiquadCascade<double> f(butterworth_bandstop(2, 250.0, 48.75, 51.25));
    BiquadCascade<double> fresh(butterworth_bandstop(2, 250.0, 48.75, 51.25));
    for (std::size_t i = 0; i < 1000; ++i) (void)f.filter(x[i]);
    EXPECT_TRUE(std::isnan(f.filter(bad)));
    EXPECT_EQ(f.nonfinite_events(), 1u);
    // Afterwards it behaves exactly like a filter that has just been reset.
    for (std::size_t i = 1000; i < 2000; ++i) ASSERT_EQ(f.filter(x[i]), fresh.filter(x[i]));
    EXPECT_EQ(f.nonfinite_events(), 1u);
  }
}

TEST(BiquadCascade, FloatSamplesTrackDouble) {
  const auto x = dnfkit::test::splitmix64_uniform(4, 5000);
  BiquadCascade<double> d(butterworth_lowpass(4, 250.0, 30.0));
  BiquadCascade<float> f(butterworth_lowpass(4, 250.0, 30.0));
  for (double v : x) {
    // float has 24-bit mantissas; a 4th-order low-pass keeps the error near 1e-6.
    ASSERT_NEAR(f.filter(static_cast<float>(v)), d.filter(v), 1e-5);
  }
}

TEST(BiquadCascade, RejectsBadSections) {
  EXPECT_THROW(BiquadCascade<double>(std::vector<SecondOrderSection>{}), std::invalid_argument);
  EXPECT_THROW(BiquadCascade<double>({{1, 0, 0, 0, 0, 0}}), std::invalid_argument);
  EXPECT_THROW(BiquadCascade<double>({{1, std::nan(""), 0, 1, 0, 0}}), std::invalid_argument);
}
