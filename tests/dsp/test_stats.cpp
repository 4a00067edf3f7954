#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <vector>

#include "dnfkit/dsp/evoked.hpp"
#include "dnfkit/dsp/stats.hpp"
#include "dnfkit/dsp/welch.hpp"
#include "support/reference.hpp"

using namespace dnfkit::dsp;

// scipy.stats 1.10 ttest_rel and wilcoxon on the same pairs. The statistics
// and p-values are sums of a few hundred terms and one special function
// (Student's t via Boost.Math, scipy via cephes): 1e-9 relative is far
// above their rounding and far below any convention difference (a wrong
// tie correction or an exact-vs-normal switch moves p in the 2nd digit).
TEST(Stats, PairedTestsEqualScipy) {
  const auto ref = dnfkit::test::load_reference("stats.json");
  for (const auto& c : ref["cases"]) {
    SCOPED_TRACE(c["name"].get<std::string>());
    const auto a = c["a"].get<std::vector<double>>(), b = c["b"].get<std::vector<double>>();
    const auto t = paired_t_test(a, b);
    EXPECT_NEAR(t.statistic, c["t"]["statistic"].get<double>(), 1e-9 * std::abs(c["t"]["statistic"].get<double>()));
    EXPECT_NEAR(t.p_value, c["t"]["p"].get<double>(), 1e-9 * c["t"]["p"].get<double>());
    const auto w = wilcoxon_signed_rank(a, b);
    EXPECT_DOUBLE_EQ(w.statistic, c["wilcoxon"]["statistic"].get<double>());
    EXPECT_NEAR(w.p_value, c["wilcoxon"]["p"].get<double>(), 1e-9 * c["wilcoxon"]["p"].get<double>());
    EXPECT_NEAR(mean(a), c["mean"].get<double>(), 1e-12 * std::abs(c["mean"].get<double>()));
    EXPECT_NEAR(sample_sd(a), c["sd"].get<double>(), 1e-12 * c["sd"].get<double>());
    EXPECT_DOUBLE_EQ(median(a), c["median"].get<double>());
    EXPECT_NEAR(quantile(a, 0.25), c["quartiles"][0].get<double>(), 1e-12 * std::abs(c["quartiles"][0].get<double>()));
    EXPECT_NEAR(quantile(a, 0.75), c["quartiles"][1].get<double>(), 1e-12 * std::abs(c["quartiles"][1].get<double>()));
    EXPECT_DOUBLE_EQ(quantile(a, 0.5), median(a));
  }
}

TEST(Stats, RejectsUndefinedTests) {
  const std::vector<double> a{1, 2, 3}, b{1, 2, 3}, shifted{2, 3, 4}, one{1};
  EXPECT_THROW((void)wilcoxon_signed_rank(a, b), std::invalid_argument);   // every difference zero
  EXPECT_THROW((void)paired_t_test(a, b), std::invalid_argument);          // 0 / 0
  // A constant non-zero difference: t is infinite and p zero, as scipy says.
  EXPECT_EQ(paired_t_test(a, shifted).p_value, 0.0);
  EXPECT_THROW((void)paired_t_test(one, one), std::invalid_argument);      // one pair
  EXPECT_THROW((void)paired_t_test(a, one), std::invalid_argument);        // unpaired
  const std::vector<double> nan{1, std::nan(""), 3};
  EXPECT_THROW((void)wilcoxon_signed_rank(a, nan), std::invalid_argument);
  EXPECT_TRUE(std::isnan(sample_sd(one)));
}

namespace {

// A recording with a known evoked response: a 1 s sine burst after each
// trigger, nothing else, so the paper's average is exactly the burst.
struct Known {
  double fs = 250;
  std::vector<double> x, trigger, burst;
};

Known known_response() {
  Known k;
  const std::size_t n = 250 * 40;
  k.x.assign(n, 0.0);
  k.trigger.assign(n, 0.0);
  for (std::size_t i = 0; i < 250; ++i) k.burst.push_back(1e-5 * std::sin(2 * 3.14159265358979 * 3 * static_cast<double>(i) / 250));
  for (const std::size_t at : {1000u, 3000u, 5200u, 8000u}) {
    k.trigger[at] = 1.0;
    for (std::size_t i = 0; i < 250; ++i) k.x[at + i] += k.burst[i];
  }
  return k;
}

}  // namespace

TEST(Evoked, PaperAverageRecoversAPhaseLockedResponse) {
  const auto k = known_response();
  const auto e = paper_evoked(k.x, k.trigger, {.fs = k.fs});
  ASSERT_EQ(e.used, 4u);
  ASSERT_EQ(e.average.size(), 250u);
  for (std::size_t i = 0; i < 250; ++i) EXPECT_NEAR(e.average[i], k.burst[i], 1e-20);
  // Skipping the first 5 s leaves the last three triggers.
  EXPECT_EQ(paper_evoked(k.x, k.trigger, {.fs = k.fs, .start = 5.0}).used, 3u);
  // Every sample above the threshold starts a window (the published form):
  // a two-sample pulse counts twice.
  auto wide = k.trigger;
  wide[1001] = 1.0;
  EXPECT_EQ(paper_evoked(k.x, wide, {.fs = k.fs}).used, 5u);
}

TEST(Evoked, EpochPastTheEndIsAnErrorUnlessDropped) {
  auto k = known_response();
  k.trigger[k.x.size() - 10] = 1.0;
  EXPECT_THROW((void)paper_evoked(k.x, k.trigger, {.fs = k.fs}), IncompleteEpoch);
  const auto e = paper_evoked(k.x, k.trigger, {.fs = k.fs, .drop_incomplete = true});
  EXPECT_EQ(e.used, 4u);
  EXPECT_EQ(e.incomplete, 1u);
}

TEST(Evoked, SnrFollowsEquation719) {
  auto k = known_response();
  // White-ish noise of known spectrum would need Welch's own code to
  // predict; instead check the parts: signal power is the median of the
  // squared burst over 0.3..0.5 s, noise the Welch band sum.
  for (std::size_t i = 0; i < k.x.size(); ++i) k.x[i] += 1e-6 * std::sin(2 * 3.14159265358979 * 40 * static_cast<double>(i) / 250);
  const auto s = paper_snr(k.x, k.trigger, {.evoked = {.fs = k.fs}});
  std::vector<double> squared;
  for (std::size_t i = 75; i < 125; ++i) squared.push_back(s.evoked.average[i] * s.evoked.average[i]);
  EXPECT_DOUBLE_EQ(s.signal_power, median(squared));
  // A 40 Hz sine of amplitude 1 uV: spectrum-scaled band power = a^2/2 (its
  // bin, the Hann leakage into neighbours adds up to the same total).
  EXPECT_NEAR(s.noise_power, 0.5e-12 * 1.5, 0.5e-12 * 0.6);
  EXPECT_NEAR(s.snr_db, 10 * std::log10(s.signal_power / s.noise_power), 1e-12);
  EXPECT_EQ(s.band_high, 125.0);
  // The band edge is clipped at fs/2, and an empty band is refused.
  EXPECT_THROW((void)paper_snr(k.x, k.trigger, {.evoked = {.fs = k.fs}, .band_low = 130, .band_high = 140}),
               std::invalid_argument);
  std::vector<double> none(k.x.size(), 0.0);
  EXPECT_THROW((void)paper_snr(k.x, none, {.evoked = {.fs = k.fs}}), std::invalid_argument);
}

// The histogram's quantiles against the exact ones (numpy's inverted-CDF
// rank: the smallest value with at least q n values at or below it) of the
// same values: never below, at most one bin above; past the last bin the
// maximum itself.
TEST(StreamingHistogram, QuantilesWithinOneBinOfTheExactOnes) {
  StreamingHistogram h(0.05, 400);  // 0-20 ms in 50 us bins, as dnfkitd uses it
  std::vector<double> values;
  std::uint64_t state = 7;
  for (int i = 0; i < 20000; ++i) {
    state = state * 6364136223846793005ULL + 1442695040888963407ULL;
    const double u = static_cast<double>(state >> 11) * 0x1.0p-53;
    // Mostly 0.3-0.8 ms, a tail to 30 ms: a latency's shape.
    const double v = i % 97 == 0 ? 30.0 * u : 0.3 + 0.5 * u;
    values.push_back(v);
    h.add(v);
  }
  std::sort(values.begin(), values.end());
  for (double q : {0.0, 0.5, 0.9, 0.99, 0.999}) {
    const auto rank = std::max<std::size_t>(1, static_cast<std::size_t>(std::ceil(q * static_cast<double>(values.size()))));
    const double exact = values[rank - 1];
    if (exact >= 399 * 0.05) {
      EXPECT_EQ(h.quantile(q), values.back()) << q << ": past the last bin's start, the maximum";
    } else {
      EXPECT_GE(h.quantile(q), exact) << q;
      EXPECT_LE(h.quantile(q), exact + 0.05) << q;
    }
  }
  EXPECT_GE(values[static_cast<std::size_t>(std::ceil(0.999 * static_cast<double>(values.size()))) - 1], 399 * 0.05)
      << "the tail reaches past the bins, so that branch is tested";
  EXPECT_EQ(h.count(), values.size());
  EXPECT_EQ(h.max(), values.back());
  EXPECT_EQ(h.quantile(1.0), values.back()) << "past the last bin: the maximum";
  h.add(std::nan(""));
  EXPECT_EQ(h.count(), values.size()) << "NaN is not counted";
  EXPECT_TRUE(std::isnan(h.quantile(1.5)));
  EXPECT_TRUE(std::isnan(StreamingHistogram(1.0, 1).quantile(0.5))) << "empty";
  EXPECT_THROW(StreamingHistogram(0.0, 10), std::invalid_argument);
  EXPECT_THROW(StreamingHistogram(1.0, 0), std::invalid_argument);
}
