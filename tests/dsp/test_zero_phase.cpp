#include <gtest/gtest.h>

#include <cmath>

#include "dnfkit/dsp/beat_snr.hpp"
#include "dnfkit/dsp/butterworth.hpp"
#include "dnfkit/dsp/zero_phase.hpp"
#include "support/reference.hpp"

using namespace dnfkit::dsp;
using dnfkit::test::load_reference;
using dnfkit::test::near_relative;

namespace {

// The synthetic ECG of tests/reference/generate.py: Gaussian beats every
// 0.8 s under splitmix64 noise, and a "cleaned" column with less noise and
// 90 % of the beat.
void synthetic_ecg(std::size_t n, double fs, std::vector<double>& input, std::vector<double>& column) {
  const auto noise = dnfkit::test::splitmix64_uniform(99, n);
  input.assign(n, 0.0);
  column.assign(n, 0.0);
  std::vector<double> ecg(n, 0.0);
  for (std::size_t t = 37; t < n; t += static_cast<std::size_t>(0.8 * fs)) {
    for (std::size_t i = 0; i < n; ++i) {
      const double z = (static_cast<double>(i) - static_cast<double>(t)) / 3.0;
      ecg[i] += 1e-3 * std::exp(-z * z);
    }
  }
  for (std::size_t i = 0; i < n; ++i) {
    input[i] = ecg[i] + 4e-4 * noise[i];
    column[i] = 0.9 * ecg[i] + 0.5 * (4e-4 * noise[i]);
  }
}

}  // namespace

// sosfiltfilt equals scipy's with its defaults (odd padding, sosfilt_zi).
// 1e-9 of the output's RMS: as for sosfilt (test_butterworth.cpp), design
// rounding (~1e-16) amplified by the poles' sensitivity stays far below.
TEST(ZeroPhase, SosfiltfiltEqualsScipy) {
  const auto ref = load_reference("zero_phase.json");
  for (const auto& c : ref["sosfiltfilt"]) {
    SCOPED_TRACE(c["btype"].get<std::string>() + " order " + std::to_string(c["order"].get<int>()));
    auto x = dnfkit::test::splitmix64_uniform(c["seed"], c["length"]);
    for (auto& v : x) v += c["offset"].get<double>();
    const auto y = sosfiltfilt(dnfkit::test::butterworth_case(c), x);
    ASSERT_EQ(y.size(), x.size());
    double rms = 0.0;
    for (const auto& v : c["output"]) rms += v.get<double>() * v.get<double>();
    rms = std::sqrt(rms / static_cast<double>(c["output"].size()));
    for (std::size_t i = 0; i < c["index"].size(); ++i) {
      const std::size_t n = c["index"][i];
      ASSERT_TRUE(near_relative(y[n], c["output"][i], 1e-9, rms)) << "sample " << n;
    }
  }
  const std::vector<double> tiny(6, 1.0);
  EXPECT_THROW((void)sosfiltfilt(butterworth_bandpass(2, 250.0, 5.0, 20.0), tiny), std::invalid_argument);
}

TEST(ZeroPhase, FindPeaksEqualsScipy) {
  const auto ref = load_reference("zero_phase.json");
  for (const auto& c : ref["find_peaks"]) {
    const auto x = c.contains("values") ? c["values"].get<std::vector<double>>()
                                        : dnfkit::test::splitmix64_uniform(c["seed"], c["length"]);
    EXPECT_EQ(find_peaks(x, c["height"], c["distance"]), c["peaks"].get<std::vector<std::size_t>>());
  }
  EXPECT_THROW((void)find_peaks(std::vector<double>{0, 1, 0}, 0.0, 0.5), std::invalid_argument);
}

// The beat-locked SNR equals the numpy/scipy version of the benchmark notes
// (same beats, same SNR to 1e-9 dB, same beat kept).
TEST(BeatSnr, EqualsTheNumpyDefinition) {
  const auto ref = load_reference("zero_phase.json")["beat_snr"];
  const double fs = ref["fs"];
  std::vector<double> input, column;
  synthetic_ecg(static_cast<std::size_t>(ref["seconds"].get<double>() * fs), fs, input, column);
  const BeatSnrConfig config{.fs = fs};
  const auto peaks = find_r_peaks(input, config);
  EXPECT_EQ(peaks, ref["input"]["peaks"].get<std::vector<std::size_t>>());
  for (const char* which : {"input", "column"}) {
    SCOPED_TRACE(which);
    const auto score = beat_locked_snr(std::string(which) == "input" ? input : column, input, peaks, config);
    EXPECT_NEAR(score.snr_db, ref[which]["snr_db"].get<double>(), 1e-9);
    EXPECT_NEAR(score.beat_kept, ref[which]["beat_kept"].get<double>(), 1e-12);
    EXPECT_EQ(score.beats, ref[which]["beats"].get<std::size_t>());
  }
  // A column that lost its beats scores far lower and keeps nothing.
  std::vector<double> no_beat(input.size());
  for (std::size_t i = 0; i < input.size(); ++i) no_beat[i] = input[i] - column[i];  // 10 % of the beat left
  const auto lost = beat_locked_snr(no_beat, input, peaks, config);
  EXPECT_LT(lost.beat_kept, 0.2);
  EXPECT_THROW((void)beat_locked_snr(input, input, std::vector<std::size_t>{10}, config), std::invalid_argument);
}
