#pragma once
// Summary statistics and the paired tests the DNF paper reports, with the
// conventions of scipy.stats 1.10 (ttest_rel, wilcoxon with its defaults:
// zero_method "wilcox", no continuity correction, two-sided, the exact
// distribution for n <= 50 without zero differences, else the normal
// approximation with the tie correction).

#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

namespace dnfkit::dsp {

double mean(std::span<const double> x);
/// Sample standard deviation (ddof = 1). NaN for fewer than two values.
double sample_sd(std::span<const double> x);
/// Median (mean of the two middle values for an even count).
double median(std::span<const double> x);
/// The q-quantile (0 <= q <= 1) with linear interpolation between order
/// statistics (numpy's default).
double quantile(std::span<const double> x, double q);

/// Quantiles of a stream of values (latencies, say) without keeping them:
/// counts in `bins` bins `bin_width` wide from 0, the values past the last
/// bin counted in it, the maximum kept exactly. Adding never allocates.
class StreamingHistogram {
 public:
  /// bin_width > 0 and finite, bins >= 1; throws otherwise.
  StreamingHistogram(double bin_width, std::size_t bins);
  /// Negative values count in the first bin; NaN is not counted.
  void add(double value) noexcept;
  [[nodiscard]] std::uint64_t count() const noexcept { return count_; }
  [[nodiscard]] double max() const noexcept { return max_; }
  /// The upper edge of the bin holding the q-quantile (0 <= q <= 1), at most
  /// max(): at most one bin width above the exact quantile of the values
  /// added, and exactly max() once it lies past the last bin. NaN when
  /// empty or for q outside [0, 1].
  [[nodiscard]] double quantile(double q) const noexcept;

 private:
  double bin_width_;
  std::vector<std::uint64_t> counts_;
  std::uint64_t count_ = 0;
  double max_ = 0.0;
};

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
