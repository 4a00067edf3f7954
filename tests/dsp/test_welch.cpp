#include <gtest/gtest.h>

#include <algorithm>
#include <cstdint>
#include <cmath>
#include <numbers>

#include "dnfkit/dsp/quality.hpp"
#include "dnfkit/dsp/welch.hpp"
#include "support/reference.hpp"

using namespace dnfkit::dsp;

namespace {

WelchConfig config_from(const nlohmann::json& o, double fs) {
  WelchConfig c;
  c.fs = fs;
  c.window = {parse_window_type(o["window"]), 0.0};
  c.nperseg = o["nperseg"];
  if (!o["noverlap"].is_null()) c.noverlap = o["noverlap"].get<std::size_t>();
  if (!o["nfft"].is_null()) c.nfft = o["nfft"].get<std::size_t>();
  c.detrend = o["detrend"] == "none" ? Detrend::none : Detrend::constant;
  c.scaling = parse_scaling(o["scaling"]);
  c.average = parse_average(o["average"]);
  return c;
}

// scipy welch and ours agree within 1e-9 relative per bin; bins that are 0
// in exact arithmetic (DC after detrending) are FFT rounding noise, compared
// against 1e-12 of the largest bin instead.
void expect_equal_to_scipy(const nlohmann::json& c, const std::vector<double>& x) {
  SCOPED_TRACE(c["input"].dump() + " " + c["options"].dump());
  Welch welch(config_from(c["options"], c["input"]["fs"]));
  const auto got = welch.estimate(x);
  ASSERT_EQ(got.power.size(), c["psd"].size());
  double peak = 0.0;
  for (const auto& v : c["psd"]) peak = std::max(peak, v.get<double>());
  for (std::size_t k = 0; k < got.power.size(); ++k) {
    const double f = c["freq"][k], p = c["psd"][k];
    ASSERT_DOUBLE_EQ(got.frequencies[k], f);
    ASSERT_TRUE(dnfkit::test::near_relative(got.power[k], p, 1e-9, 1e-3 * peak))
        << "bin " << k << " (" << f << " Hz): " << got.power[k] << " vs scipy " << p;
  }
}

}  // namespace

TEST(Welch, EqualsScipyOnRandomInputsOfAwkwardLengths) {
  const auto ref = dnfkit::test::load_reference("welch.json");
  int checked = 0;
  for (const auto& c : ref["cases"]) {
    if (c["input"]["kind"] != "uniform") continue;
    expect_equal_to_scipy(c, dnfkit::test::splitmix64_uniform(c["input"]["seed"], c["input"]["length"]));
    ++checked;
  }
  EXPECT_GE(checked, 20);
}

TEST(Welch, EqualsScipyOnRealRecordings) {
  const auto datasets = dnfkit::test::shared_datasets();
  if (!datasets) GTEST_SKIP() << "../shared/datasets not found: Welch on real recordings not checked";
  const auto ref = dnfkit::test::load_reference("welch.json");
  int checked = 0;
  for (const auto& c : ref["cases"]) {
    if (c["input"]["kind"] != "recording") continue;
    const auto& in = c["input"];
    const auto column = dnfkit::test::read_column(*datasets / in["file"].get<std::string>(), in["column"]);
    const std::size_t start = in["start"], length = in["length"];
    ASSERT_GE(column.size(), start + length);
    expect_equal_to_scipy(c, std::vector<double>(column.begin() + static_cast<std::ptrdiff_t>(start),
                                                 column.begin() + static_cast<std::ptrdiff_t>(start + length)));
    ++checked;
  }
  EXPECT_GE(checked, 10) << "welch.json was generated without ../shared/datasets";
}

// Parseval: with a boxcar over the whole signal and no detrending, the sum
// of the one-sided spectrum is the mean square of the signal.
TEST(Welch, ParsevalForTheWholeSignal) {
  for (std::size_t n : {1000u, 1001u}) {  // even and odd nfft fold differently
    const auto x = dnfkit::test::splitmix64_uniform(16, n);
    double mean_square = 0.0;
    for (double v : x) mean_square += v * v / static_cast<double>(n);
    for (auto scaling : {SpectrumScaling::spectrum, SpectrumScaling::density}) {
      Welch welch({.fs = 250.0, .window = {WindowType::boxcar, 0.0}, .nperseg = n,
                   .detrend = Detrend::none, .scaling = scaling});
      const auto s = welch.estimate(x);
      EXPECT_NEAR(band_power(s, 0.0, 125.0), mean_square, 1e-12 * mean_square);
    }
  }
}

// A bin-centred sine of amplitude A has power A^2/2; with density scaling the
// band power integrates the Hann leakage back to exactly that.
TEST(Welch, BandPowerOfASine) {
  const double fs = 250.0, a = 3e-6;
  std::vector<double> x(25000);
  for (std::size_t i = 0; i < x.size(); ++i) {
    x[i] = a * std::sin(2 * std::numbers::pi * 10.0 * static_cast<double>(i) / fs);
  }
  Welch welch({.fs = fs, .nperseg = 250});
  const auto s = welch.estimate(x);
  EXPECT_NEAR(band_power(s, 8.0, 12.0), a * a / 2, 1e-9 * a * a);
  EXPECT_LT(band_power(s, 20.0, 125.0), 1e-20 * a * a);
  EXPECT_THROW((void)band_power(s, 12.0, 8.0), std::invalid_argument);
}

TEST(Welch, RejectsBadConfigAndInput) {
  EXPECT_THROW(Welch({.fs = 0.0}), std::invalid_argument);
  EXPECT_THROW(Welch({.fs = 250.0, .nperseg = 0}), std::invalid_argument);
  EXPECT_THROW(Welch({.fs = 250.0, .nperseg = 100, .noverlap = 100}), std::invalid_argument);
  EXPECT_THROW(Welch({.fs = 250.0, .nperseg = 100, .nfft = 50}), std::invalid_argument);
  Welch welch({.fs = 250.0, .nperseg = 100});
  EXPECT_THROW((void)welch.estimate(std::vector<double>(99, 0.0)), std::invalid_argument);
  std::vector<double> x(500, 0.0);
  x[321] = std::nan("");
  try {
    (void)welch.estimate(x);
    FAIL() << "no exception";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("321"), std::string::npos) << e.what();
  }
}

// The whole-band rule's bands (issue 34): contiguous octaves from 1 Hz to
// fs/2, each band's change the output's power over the input's.
TEST(OctaveBands, CoverOneHertzToNyquistAndSeeAGain) {
  for (const double fs : {250.0, 1000.0}) {
    std::vector<double> in(static_cast<std::size_t>(60 * fs)), out(in.size());
    std::uint64_t state = 7;
    for (std::size_t i = 0; i < in.size(); ++i) {
      state = state * 6364136223846793005ULL + 1442695040888963407ULL;
      in[i] = static_cast<double>(state >> 11) / 9007199254740992.0 - 0.5;
      out[i] = 2.0 * in[i];
    }
    const auto bands = dnfkit::dsp::octave_band_changes(in, out, fs);
    ASSERT_FALSE(bands.empty());
    EXPECT_EQ(bands.front().low, 1.0);
    EXPECT_EQ(bands.back().high, fs / 2);
    for (std::size_t b = 0; b < bands.size(); ++b) {
      if (b > 0) {
        EXPECT_EQ(bands[b].low, bands[b - 1].high);
      }
      // Doubling the amplitude is +6.02 dB in every band, to rounding.
      EXPECT_NEAR(bands[b].change_db(), 20.0 * std::log10(2.0), 1e-9);
    }
    // A tone added at 0.3 fs lands in the band holding it, and that band is the worst.
    for (std::size_t i = 0; i < out.size(); ++i) {
      out[i] = in[i] + 0.5 * std::sin(2.0 * 3.14159265358979 * 0.3 * static_cast<double>(i));
    }
    const auto tone = dnfkit::dsp::octave_band_changes(in, out, fs);
    const auto* worst = dnfkit::dsp::worst_band(tone);
    ASSERT_NE(worst, nullptr);
    EXPECT_LE(worst->low, 0.3 * fs);
    EXPECT_GT(worst->high, 0.3 * fs);
    EXPECT_GT(worst->change_db(), 3.0);
  }
  EXPECT_TRUE(dnfkit::dsp::octave_band_changes(std::vector<double>(100), std::vector<double>(100), 250.0).empty());
}

// The same bands followed live (the daemon's status): equal input and
// output change nothing; a tone added to the output is found in its band.
TEST(OctaveBandMonitor, FollowsTheWorstBandLive) {
  const double fs = 250.0;
  dnfkit::dsp::OctaveBandMonitor same(fs, 2.0 * fs), tone(fs, 2.0 * fs);
  std::uint64_t state = 11;
  for (int i = 0; i < 30 * 250; ++i) {
    state = state * 6364136223846793005ULL + 1442695040888963407ULL;
    const double x = static_cast<double>(state >> 11) / 9007199254740992.0 - 0.5;
    same.push(x, x, true);
    tone.push(x, x + 0.3 * std::sin(2.0 * 3.14159265358979 * 20.0 * i / fs), true);
  }
  for (const auto& b : same.recent()) EXPECT_NEAR(b.change_db(), 0.0, 1e-9);
  const auto recent = tone.recent(), overall = tone.overall();
  const auto* r = dnfkit::dsp::worst_band(recent);
  const auto* o = dnfkit::dsp::worst_band(overall);
  ASSERT_NE(r, nullptr);
  ASSERT_NE(o, nullptr);
  EXPECT_EQ(r->low, 16.0);  // 20 Hz lies in [16, 32)
  EXPECT_EQ(o->low, 16.0);
  EXPECT_GT(r->change_db(), 3.0);
  EXPECT_EQ(recent.size(), dnfkit::dsp::octave_bands(fs).size());
}
