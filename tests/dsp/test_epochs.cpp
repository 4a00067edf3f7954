#include <gtest/gtest.h>

#include <cmath>

#include "dnfkit/dsp/epochs.hpp"
#include "support/reference.hpp"

using namespace dnfkit::dsp;

// The average equals MNE's Epochs(...).average() within 1e-12 relative to
// the data scale (20 uV): both add the same epochs in the same order.
TEST(Epochs, AverageEqualsMne) {
  const auto ref = dnfkit::test::load_reference("epochs.json");
  const std::size_t n = ref["length"];
  std::vector<std::vector<double>> data;
  for (std::size_t c = 0; c < 2; ++c) {
    auto x = dnfkit::test::splitmix64_uniform(ref["seeds"][c], n);
    for (auto& v : x) v = ref["scales"][c].get<double>() * v + ref["offsets"][c].get<double>();
    data.push_back(std::move(x));
  }
  for (const auto& a : ref["artefacts"]) {
    for (std::size_t i = a[1]; i < a[2].get<std::size_t>(); ++i) data[a[0].get<std::size_t>()][i] += a[3].get<double>();
  }
  const std::vector<std::span<const double>> channels{data[0], data[1]};
  const auto events = ref["events"].get<std::vector<std::int64_t>>();

  for (const auto& c : ref["cases"]) {
    SCOPED_TRACE(c["tmin"].dump() + ".." + c["tmax"].dump() + " baseline " + c["baseline"].dump());
    EpochConfig config{.fs = ref["fs"], .tmin = c["tmin"], .tmax = c["tmax"]};
    if (!c["baseline"].is_null()) {
      Baseline b;
      if (!c["baseline"][0].is_null()) b.start = c["baseline"][0].get<double>();
      if (!c["baseline"][1].is_null()) b.end = c["baseline"][1].get<double>();
      config.baseline = b;
    }
    if (!c["reject"].is_null()) config.reject_peak_to_peak = c["reject"].get<double>();
    const auto got = average_epochs(channels, events, config);
    EXPECT_EQ(got.used, c["used"].get<std::size_t>());
    EXPECT_EQ(got.rejected, c["rejected"].get<std::size_t>());
    EXPECT_EQ(got.out_of_range, c["out_of_range"].get<std::size_t>());
    ASSERT_EQ(got.times.size(), c["times"].size());
    for (std::size_t i = 0; i < got.times.size(); ++i) ASSERT_NEAR(got.times[i], c["times"][i].get<double>(), 1e-15);
    for (std::size_t ch = 0; ch < 2; ++ch) {
      for (std::size_t i = 0; i < got.times.size(); ++i) {
        ASSERT_NEAR(got.average[ch][i], c["average"][ch][i].get<double>(), 1e-12 * 20e-6) << "channel " << ch << " sample " << i;
      }
    }
  }
}

TEST(Epochs, RoundsLikePythonAndIncludesBothEnds) {
  // tmin * fs = -62.5 rounds to the even -62 (Python's round), tmax to 12.
  const EpochConfig config{.fs = 250.0, .tmin = -0.25, .tmax = 0.05};
  std::vector<double> x(1000, 1.0);
  const std::vector<std::span<const double>> channels{x};
  const std::vector<std::int64_t> events{500};
  const auto got = average_epochs(channels, events, config);
  ASSERT_EQ(got.times.size(), 75u);
  EXPECT_DOUBLE_EQ(got.times.front(), -62.0 / 250.0);
  EXPECT_DOUBLE_EQ(got.times.back(), 12.0 / 250.0);
}

TEST(Epochs, BaselineRemovesOffsetsAndBadEpochsAreCounted) {
  std::vector<double> x(3000);
  for (std::size_t i = 0; i < x.size(); ++i) x[i] = 1e-3 + (i % 500 >= 101 && i % 500 < 150 ? 5e-6 : 0.0);
  x[1720] = std::nan("");  // inside the epoch of event 1600
  const std::vector<std::span<const double>> channels{x};
  const std::vector<std::int64_t> events{100, 600, 1100, 1600, 2990};
  const EpochConfig config{.fs = 250.0, .tmin = -0.2, .tmax = 0.5, .baseline = Baseline{std::nullopt, 0.0}};
  const auto got = average_epochs(channels, events, config);
  EXPECT_EQ(got.used, 3u);
  EXPECT_EQ(got.nonfinite, 1u);
  EXPECT_EQ(got.out_of_range, 1u);
  // Before the event the baseline-corrected average is exactly 0 (constant
  // 1 mV removed); from the event on it is the 5 uV step.
  EXPECT_NEAR(got.average[0][0], 0.0, 1e-18);
  EXPECT_NEAR(got.average[0][50 + 10], 5e-6, 1e-18);
}

TEST(Epochs, RejectsBadConfig) {
  std::vector<double> x(100, 0.0), y(99, 0.0);
  const std::vector<std::int64_t> events{50};
  const std::vector<std::span<const double>> one{x}, mismatched{x, y};
  EXPECT_THROW(average_epochs(one, events, {.fs = 0.0}), std::invalid_argument);
  EXPECT_THROW(average_epochs(one, events, {.fs = 250.0, .tmin = 0.5, .tmax = 0.1}), std::invalid_argument);
  EXPECT_THROW(average_epochs(one, events, {.fs = 250.0, .baseline = Baseline{-1.0, 0.0}}), std::invalid_argument);
  EXPECT_THROW(average_epochs(one, events, {.fs = 250.0, .reject_peak_to_peak = 0.0}), std::invalid_argument);
  EXPECT_THROW(average_epochs(mismatched, events, {.fs = 250.0}), std::invalid_argument);
}
