#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <stdexcept>
#include <string>

#include "dnfkit/dsp/fir.hpp"
#include "support/reference.hpp"

using namespace dnfkit::dsp;

// Taps equal scipy.signal.firwin within 1e-12 (absolute; taps are O(0.1) and
// both sides compute the same sums, differing only in libm rounding and the
// order of a few additions).
TEST(Firwin, EqualsScipy) {
  const auto ref = dnfkit::test::load_reference("firwin.json");
  ASSERT_GT(ref["cases"].size(), 100u);
  for (const auto& c : ref["cases"]) {
    SCOPED_TRACE(c.dump().substr(0, 120));
    Window window{parse_window_type(c["window"]), c["beta"]};
    const auto& cut = c["cutoff"];
    const auto taps = firwin(c["numtaps"], dnfkit::test::band_type(c["btype"]), c["fs"], cut[0],
                             cut.size() > 1 ? cut[1].get<double>() : 0.0, window);
    ASSERT_EQ(taps.size(), c["taps"].size());
    for (std::size_t i = 0; i < taps.size(); ++i) {
      ASSERT_NEAR(taps[i], c["taps"][i].get<double>(), 1e-12) << "tap " << i;
    }
  }
}

TEST(Window, PeriodicHannIsTheTextbookFormula) {
  // conventions.md: w[n] = 0.5 - 0.5 cos(2 pi n / N), n = 0..N-1.
  const std::size_t n = 250;
  const auto w = make_window({WindowType::hann, 0.0}, n, WindowSymmetry::periodic);
  for (std::size_t i = 0; i < n; ++i) {
    EXPECT_NEAR(w[i], 0.5 - 0.5 * std::cos(2 * std::numbers::pi * static_cast<double>(i) / n), 1e-15);
  }
  const auto h = make_window({WindowType::hamming, 0.0}, n, WindowSymmetry::periodic);
  EXPECT_NEAR(h[0], 0.08, 1e-15);
  EXPECT_THROW(parse_window_type("triangle"), std::invalid_argument);
  EXPECT_THROW(make_window(Window::kaiser(-1.0), 10, WindowSymmetry::symmetric), std::invalid_argument);
}

TEST(FirFilter, ImpulseResponseIsTheTaps) {
  const std::vector<double> taps{0.5, -0.25, 0.125, 2.0};
  FirFilter<double> f(taps);
  EXPECT_EQ(f.filter(1.0), 0.5);
  EXPECT_EQ(f.filter(0.0), -0.25);
  EXPECT_EQ(f.filter(0.0), 0.125);
  EXPECT_EQ(f.filter(0.0), 2.0);
  EXPECT_EQ(f.filter(0.0), 0.0);
}

TEST(FirFilter, EqualsDirectConvolution) {
  const auto taps = firwin(31, BandType::lowpass, 250.0, 30.0);
  const auto x = dnfkit::test::splitmix64_uniform(5, 3000);
  FirFilter<double> f(taps);
  std::vector<double> y(x.size());
  f.filter(std::span<const double>(x), std::span<double>(y));
  for (std::size_t n = 0; n < x.size(); ++n) {
    double expected = 0.0;
    for (std::size_t k = 0; k < taps.size() && k <= n; ++k) expected += taps[k] * x[n - k];
    ASSERT_NEAR(y[n], expected, 1e-14) << n;
  }
}

TEST(FirFilter, LowpassPassesDcAndStopsNyquist) {
  FirFilter<double> f(firwin(101, BandType::lowpass, 250.0, 30.0, 0.0, {WindowType::blackman, 0.0}));
  double y = 0.0;
  for (int n = 0; n < 200; ++n) y = f.filter(1.0);
  EXPECT_NEAR(y, 1.0, 1e-12);  // scale=True: unit gain at DC
  f.reset();
  for (int n = 0; n < 200; ++n) y = f.filter(n % 2 ? 1.0 : -1.0);
  EXPECT_LT(std::abs(y), 1e-6);  // Blackman stop band is below -70 dB
}

TEST(FirFilter, NonFiniteSampleDoesNotPoisonTheFilter) {
  const auto x = dnfkit::test::splitmix64_uniform(6, 500);
  FirFilter<double> f(firwin(15, BandType::lowpass, 250.0, 30.0)), fresh(firwin(15, BandType::lowpass, 250.0, 30.0));
  for (std::size_t i = 0; i < 200; ++i) (void)f.filter(x[i]);
  EXPECT_TRUE(std::isnan(f.filter(std::numeric_limits<double>::infinity())));
  EXPECT_EQ(f.nonfinite_events(), 1u);
  for (std::size_t i = 200; i < 500; ++i) ASSERT_EQ(f.filter(x[i]), fresh.filter(x[i]));
}

TEST(FirFilter, RejectsBadDesigns) {
  EXPECT_THROW(FirFilter<double>(std::vector<double>{}), std::invalid_argument);
  EXPECT_THROW(FirFilter<double>(std::vector<double>{1.0, std::nan("")}), std::invalid_argument);
  EXPECT_THROW(firwin(30, BandType::highpass, 250.0, 30.0), std::invalid_argument);  // even taps pass Nyquist
  EXPECT_THROW(firwin(0, BandType::lowpass, 250.0, 30.0), std::invalid_argument);
  EXPECT_THROW(firwin(31, BandType::lowpass, 250.0, 125.0), std::invalid_argument);
  EXPECT_THROW(firwin(31, BandType::bandpass, 250.0, 40.0, 20.0), std::invalid_argument);
}

// The designs share one band check (dsp/band.hpp): the same bands refused,
// each message naming its design.
TEST(Band, FirwinAndButterworthRefuseTheSameBandsAlike) {
  const auto message = [](auto&& design) {
    try {
      design();
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string("accepted");
  };
  EXPECT_EQ(message([] { (void)firwin(31, BandType::lowpass, 250.0, 125.0); }),
            "firwin: cut-off frequency 125 Hz must lie strictly between 0 and fs/2 = 125 Hz");
  EXPECT_EQ(message([] { (void)butterworth(2, BandType::lowpass, 250.0, 125.0); }),
            "butterworth: cut-off frequency 125 Hz must lie strictly between 0 and fs/2 = 125 Hz");
  EXPECT_EQ(message([] { (void)butterworth(2, BandType::bandstop, 250.0, 48.0, 130.0); }),
            "butterworth: upper edge frequency 130 Hz must lie strictly between 0 and fs/2 = 125 Hz");
  EXPECT_EQ(message([] { (void)firwin(31, BandType::bandpass, 250.0, 40.0, 20.0); }),
            "firwin: lower edge 40 Hz must be below the upper edge 20 Hz");
  EXPECT_EQ(message([] { (void)firwin(31, BandType::lowpass, -1.0, 10.0); }),
            "firwin: sampling rate -1 Hz must be positive and finite");
  EXPECT_EQ(message([] { validate_band("design", BandType::highpass, 250.0, 10.0, 500.0); }), "accepted");  // one edge
}
