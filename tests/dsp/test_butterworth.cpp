#include <gtest/gtest.h>

#include <cmath>
#include <complex>
#include <string>

#include "dnfkit/dsp/biquad.hpp"
#include "dnfkit/dsp/butterworth.hpp"
#include "support/reference.hpp"

using namespace dnfkit::dsp;
using dnfkit::test::load_reference;
using dnfkit::test::near_relative;

namespace {

double power_db(std::complex<double> h) { return 10.0 * std::log10(std::norm(h)); }

}  // namespace

// Every section equals scipy.signal.butter(..., output='sos') row for row.
// Tolerance 1e-9 relative to the largest coefficient of the same polynomial
// (b or a): coefficients that are 0 in exact arithmetic come out as rounding
// noise of that size in both implementations.
TEST(Butterworth, SectionsEqualScipy) {
  const auto ref = load_reference("butterworth.json");
  ASSERT_GT(ref["cases"].size(), 200u);
  for (const auto& c : ref["cases"]) {
    SCOPED_TRACE(c["btype"].get<std::string>() + " order " + std::to_string(c["order"].get<int>()) +
                 " fs " + std::to_string(c["fs"].get<double>()) + " wn " + c["wn"].dump());
    const auto sos = dnfkit::test::butterworth_case(c);
    ASSERT_EQ(sos.size(), c["sos"].size());
    for (std::size_t s = 0; s < sos.size(); ++s) {
      const auto& row = c["sos"][s];
      const double got[6] = {sos[s].b0, sos[s].b1, sos[s].b2, sos[s].a0, sos[s].a1, sos[s].a2};
      double scale_b = 0.0, scale_a = 0.0;
      for (std::size_t i = 0; i < 3; ++i) {
        scale_b = std::max(scale_b, std::abs(row[i].get<double>()));
        scale_a = std::max(scale_a, std::abs(row[3 + i].get<double>()));
      }
      for (std::size_t i = 0; i < 6; ++i) {
        const double expected = row[i];
        EXPECT_TRUE(near_relative(got[i], expected, 1e-9, i < 3 ? scale_b : scale_a))
            << "section " << s << " coefficient " << i << ": " << got[i] << " vs scipy " << expected;
      }
    }
  }
}

// Filtering 1e5 samples of white noise with our design equals sosfilt with
// scipy's. 1e-9 relative to the output's RMS: rounding differences of the
// designs (~1e-16) are amplified by the filters' pole sensitivity, which
// for these designs stays far below this.
TEST(Butterworth, FilteringEqualsSosfilt) {
  const auto ref = load_reference("sosfilt.json");
  for (const auto& c : ref["cases"]) {
    SCOPED_TRACE(c["btype"].get<std::string>() + " order " + std::to_string(c["order"].get<int>()));
    const auto x = dnfkit::test::splitmix64_uniform(c["seed"], c["length"]);
    BiquadCascade<double> f(dnfkit::test::butterworth_case(c));
    std::vector<double> y(x.size());
    f.filter(std::span<const double>(x), std::span<double>(y));
    double rms = 0.0;
    for (const auto& v : c["output"]) rms += v.get<double>() * v.get<double>();
    rms = std::sqrt(rms / static_cast<double>(c["output"].size()));
    for (std::size_t i = 0; i < c["index"].size(); ++i) {
      const std::size_t n = c["index"][i];
      const double expected = c["output"][i];
      ASSERT_TRUE(near_relative(y[n], expected, 1e-9, rms)) << "sample " << n << ": " << y[n] << " vs " << expected;
    }
  }
}

TEST(Butterworth, MinusThreeDecibelsAtCutoff) {
  for (double fs : {250.0, 500.0, 1000.0}) {
    for (int order = 1; order <= 16; ++order) {
      for (double fc : {0.5, 5.0, 0.2 * fs}) {
        SCOPED_TRACE("fs " + std::to_string(fs) + " order " + std::to_string(order) + " fc " + std::to_string(fc));
        // Pre-warping makes the digital cut-off exact: |H|^2 = 1/2 to rounding.
        EXPECT_NEAR(power_db(frequency_response(butterworth_lowpass(order, fs, fc), fc, fs)), -3.0103, 1e-4);
        EXPECT_NEAR(power_db(frequency_response(butterworth_highpass(order, fs, fc), fc, fs)), -3.0103, 1e-4);
      }
      const auto bp = butterworth_bandpass(order, fs, 8.0, 12.0);
      EXPECT_NEAR(power_db(frequency_response(bp, 8.0, fs)), -3.0103, 1e-4);
      EXPECT_NEAR(power_db(frequency_response(bp, 12.0, fs)), -3.0103, 1e-4);
    }
  }
}

TEST(Butterworth, UnitGainInThePassBand) {
  for (int order = 1; order <= 16; ++order) {
    EXPECT_NEAR(std::abs(frequency_response(butterworth_lowpass(order, 250.0, 30.0), 0.0, 250.0)), 1.0, 1e-12);
    EXPECT_NEAR(std::abs(frequency_response(butterworth_highpass(order, 250.0, 0.5), 125.0, 250.0)), 1.0, 1e-12);
    EXPECT_NEAR(std::abs(frequency_response(butterworth_bandstop(std::min(order, 8), 250.0, 48.75, 51.25), 0.0, 250.0)),
                1.0, 1e-12);
  }
}

// The paper's mains filter: 2nd-order band-stop 48.75-51.25 Hz. Its digital
// notch lies at the geometric mean of the pre-warped edges, a few mHz from
// 50 Hz, so 50 Hz itself is attenuated by far more than 40 dB, and 45 / 55 Hz
// (1.5 bandwidths away) are passed within 1 dB.
TEST(Butterworth, MainsNotchDepth) {
  for (double fs : {250.0, 500.0, 1000.0}) {
    const auto notch = butterworth_bandstop(2, fs, 48.75, 51.25);
    EXPECT_LT(power_db(frequency_response(notch, 50.0, fs)), -40.0) << "fs " << fs;
    EXPECT_GT(power_db(frequency_response(notch, 45.0, fs)), -1.0) << "fs " << fs;
    EXPECT_GT(power_db(frequency_response(notch, 55.0, fs)), -1.0) << "fs " << fs;
  }
}

TEST(Butterworth, PolesInsideTheUnitCircle) {
  for (int order = 1; order <= 16; ++order) {
    for (const auto& s : butterworth_highpass(order, 1000.0, 0.5)) {
      // Roots of 1 + a1 z^-1 + a2 z^-2: stable iff |a2| < 1 and |a1| < 1 + a2.
      EXPECT_LT(std::abs(s.a2), 1.0);
      EXPECT_LT(std::abs(s.a1), 1.0 + s.a2);
    }
  }
}

TEST(Butterworth, RejectsBadDesigns) {
  EXPECT_THROW(butterworth_lowpass(0, 250.0, 10.0), std::invalid_argument);
  EXPECT_THROW(butterworth_lowpass(17, 250.0, 10.0), std::invalid_argument);
  EXPECT_THROW(butterworth_lowpass(2, 250.0, 125.0), std::invalid_argument);
  EXPECT_THROW(butterworth_lowpass(2, 250.0, 0.0), std::invalid_argument);
  EXPECT_THROW(butterworth_lowpass(2, -1.0, 10.0), std::invalid_argument);
  EXPECT_THROW(butterworth_bandpass(2, 250.0, 12.0, 8.0), std::invalid_argument);
  EXPECT_THROW(butterworth_bandstop(2, 250.0, 48.0, std::nan("")), std::invalid_argument);
  try {
    butterworth_highpass(2, 250.0, 200.0);
    FAIL() << "no exception";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("200"), std::string::npos) << e.what();
  }
}
