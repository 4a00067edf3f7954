#pragma once
// Summary statistics and the paired tests the DNF paper reports, with the
// conventions of scipy.stats 1.10 (ttest_rel, wilcoxon with its defaults:
// zero_method "wilcox", no continuity correction, two-sided, the exact
// distribution for n <= 50 without zero differences, else the normal
// approximation with the tie correction).

#include <cstddef>
#include <span>

namespace dnfkit::dsp {

double mean(std::span<const double> x);
/// Sample standard deviation (ddof = 1). NaN for fewer than two values.
double sample_sd(std::span<const double> x);
/// Median (mean of the two middle values for an even count).
double median(std::span<const double> x);
/// The q-quantile (0 <= q <= 1) with linear interpolation between order
/// statistics (numpy's default).
double quantile(std::span<const double> x, double q);

struct PairedTest {
  double statistic = 0.0;  ///< t, or the Wilcoxon T = min(R+, R-)
  double p_value = 1.0;    ///< two-sided
  std::size_t n = 0;       ///< pairs used (Wilcoxon: without zero differences)
  bool exact = false;      ///< Wilcoxon: exact distribution rather than normal approximation
};

/// Paired t test of a - b (scipy.stats.ttest_rel). Throws for fewer than two
/// pairs, unequal lengths or non-finite values.
PairedTest paired_t_test(std::span<const double> a, std::span<const double> b);

/// Wilcoxon signed-rank test of a - b (scipy.stats.wilcoxon). Throws when
/// every difference is zero, for unequal lengths or non-finite values.
PairedTest wilcoxon_signed_rank(std::span<const double> a, std::span<const double> b);

}  // namespace dnfkit::dsp
