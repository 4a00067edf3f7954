#include "dnfkit/dsp/stats.hpp"

#include <algorithm>
#include <boost/math/distributions/normal.hpp>
#include <boost/math/distributions/students_t.hpp>
#include <cmath>
#include <numeric>
#include <stdexcept>
#include <string>
#include <vector>

namespace dnfkit::dsp {
namespace {

std::vector<double> differences(std::span<const double> a, std::span<const double> b, const char* test) {
  if (a.size() != b.size()) {
    throw std::invalid_argument(std::string(test) + ": " + std::to_string(a.size()) + " and " +
                                std::to_string(b.size()) + " values; the samples must be paired");
  }
  std::vector<double> d(a.size());
  for (std::size_t i = 0; i < a.size(); ++i) {
    if (!std::isfinite(a[i]) || !std::isfinite(b[i])) {
      throw std::invalid_argument(std::string(test) + ": pair " + std::to_string(i) + " is not finite");
    }
    d[i] = a[i] - b[i];
  }
  return d;
}

// Ranks 1..n of |d| with ties given their mean rank (scipy's rankdata
// "average"); also returns sum over tie groups of t (t^2 - 1).
std::vector<double> average_ranks(const std::vector<double>& magnitude, double& tie_term) {
  const std::size_t n = magnitude.size();
  std::vector<std::size_t> order(n);
  std::iota(order.begin(), order.end(), std::size_t{0});
  std::stable_sort(order.begin(), order.end(), [&](std::size_t i, std::size_t j) { return magnitude[i] < magnitude[j]; });
  std::vector<double> rank(n);
  tie_term = 0.0;
  for (std::size_t i = 0; i < n;) {
    std::size_t j = i;
    while (j + 1 < n && magnitude[order[j + 1]] == magnitude[order[i]]) ++j;
    const double r = 0.5 * static_cast<double>(i + j) + 1.0;
    for (std::size_t k = i; k <= j; ++k) rank[order[k]] = r;
    const auto t = static_cast<double>(j - i + 1);
    tie_term += t * (t * t - 1.0);
    i = j + 1;
  }
  return rank;
}

}  // namespace

double mean(std::span<const double> x) {
  if (x.empty()) return std::nan("");
  return std::accumulate(x.begin(), x.end(), 0.0) / static_cast<double>(x.size());
}

double sample_sd(std::span<const double> x) {
  if (x.size() < 2) return std::nan("");
  const double m = mean(x);
  double s = 0.0;
  for (const double v : x) s += (v - m) * (v - m);
  return std::sqrt(s / static_cast<double>(x.size() - 1));
}

double median(std::span<const double> x) {
  if (x.empty()) return std::nan("");
  std::vector<double> v(x.begin(), x.end());
  const std::size_t mid = v.size() / 2;
  std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(mid), v.end());
  const double upper = v[mid];
  if (v.size() % 2 == 1) return upper;
  return 0.5 * (*std::max_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(mid)) + upper);
}

double quantile(std::span<const double> x, double q) {
  if (x.empty() || !(q >= 0.0 && q <= 1.0)) return std::nan("");
  std::vector<double> v(x.begin(), x.end());
  std::sort(v.begin(), v.end());
  const double position = q * static_cast<double>(v.size() - 1);
  const auto below = static_cast<std::size_t>(position);
  const std::size_t above = std::min(below + 1, v.size() - 1);
  const double t = position - static_cast<double>(below);
  return v[below] + t * (v[above] - v[below]);
}

StreamingHistogram::StreamingHistogram(double bin_width, std::size_t bins) : bin_width_(bin_width) {
  if (!(bin_width > 0.0) || !std::isfinite(bin_width) || bins == 0) {
    throw std::invalid_argument("histogram: bin width " + std::to_string(bin_width) + " and " + std::to_string(bins) +
                                " bins: expected a positive finite width and at least one bin");
  }
  counts_.assign(bins, 0);
}

void StreamingHistogram::add(double value) noexcept {
  if (std::isnan(value)) return;
  const double position = std::max(0.0, value) / bin_width_;
  const std::size_t last = counts_.size() - 1;
  ++counts_[position >= static_cast<double>(last) ? last : static_cast<std::size_t>(position)];
  max_ = count_ == 0 ? value : std::max(max_, value);
  ++count_;
}

double StreamingHistogram::quantile(double q) const noexcept {
  if (count_ == 0 || !(q >= 0.0 && q <= 1.0)) return std::nan("");
  // The rank of the q-quantile among the values, 1-based.
  const auto rank = std::max<std::uint64_t>(1, static_cast<std::uint64_t>(std::ceil(q * static_cast<double>(count_))));
  std::uint64_t seen = 0;
  for (std::size_t k = 0; k + 1 < counts_.size(); ++k) {
    seen += counts_[k];
    if (seen >= rank) return std::min(max_, static_cast<double>(k + 1) * bin_width_);
  }
  return max_;
}

PairedTest paired_t_test(std::span<const double> a, std::span<const double> b) {
  const auto d = differences(a, b, "paired t test");
  if (d.size() < 2) throw std::invalid_argument("paired t test: needs at least two pairs, got " + std::to_string(d.size()));
  const double n = static_cast<double>(d.size());
  const double sd = sample_sd(d);
  PairedTest out;
  out.n = d.size();
  out.statistic = mean(d) / (sd / std::sqrt(n));
  if (std::isnan(out.statistic)) {
    // Every difference equal: scipy gives NaN too, but a report must not.
    throw std::invalid_argument("paired t test: every difference is the same, the test is undefined");
  }
  if (std::isinf(out.statistic)) {
    out.p_value = 0.0;
  } else {
    const boost::math::students_t dist(n - 1.0);
    out.p_value = 2.0 * boost::math::cdf(boost::math::complement(dist, std::abs(out.statistic)));
  }
  return out;
}

PairedTest wilcoxon_signed_rank(std::span<const double> a, std::span<const double> b) {
  auto d = differences(a, b, "Wilcoxon signed-rank test");
  const std::size_t zeros = static_cast<std::size_t>(std::count(d.begin(), d.end(), 0.0));
  if (d.empty() || zeros == d.size()) {
    throw std::invalid_argument("Wilcoxon signed-rank test: every difference is zero (or there are none)");
  }
  const bool exact = d.size() <= 50 && zeros == 0;
  std::erase(d, 0.0);
  const std::size_t n = d.size();
  std::vector<double> magnitude(n);
  for (std::size_t i = 0; i < n; ++i) magnitude[i] = std::abs(d[i]);
  double tie_term = 0.0;
  const auto rank = average_ranks(magnitude, tie_term);
  double r_plus = 0.0, r_minus = 0.0;
  for (std::size_t i = 0; i < n; ++i) (d[i] > 0 ? r_plus : r_minus) += rank[i];

  PairedTest out;
  out.n = n;
  out.exact = exact;
  out.statistic = std::min(r_plus, r_minus);
  if (exact) {
    // Number of sign assignments giving each rank sum 0..n(n+1)/2.
    const std::size_t top = n * (n + 1) / 2;
    std::vector<double> count(top + 1, 0.0);
    count[0] = 1.0;
    for (std::size_t k = 1; k <= n; ++k) {
      for (std::size_t s = top; s >= k; --s) count[s] += count[s - k];
    }
    // As scipy: the rank sum is truncated to an integer (ties are not exact).
    const auto observed = static_cast<std::size_t>(r_plus);
    if (observed == top / 2) {  // the centre of the distribution
      out.p_value = 1.0;
    } else {
      const double total = std::ldexp(1.0, static_cast<int>(n));
      double less = 0.0, greater = 0.0;
      for (std::size_t s = 0; s <= top; ++s) {
        if (s <= observed) less += count[s];
        if (s >= observed) greater += count[s];
      }
      out.p_value = std::min(1.0, 2.0 * std::min(less, greater) / total);
    }
  } else {
    const double m = static_cast<double>(n);
    const double expected = m * (m + 1.0) * 0.25;
    const double variance = (m * (m + 1.0) * (2.0 * m + 1.0) - 0.5 * tie_term) / 24.0;
    const double z = (out.statistic - expected) / std::sqrt(variance);
    const boost::math::normal standard;
    out.p_value = 2.0 * boost::math::cdf(boost::math::complement(standard, std::abs(z)));
  }
  return out;
}

}  // namespace dnfkit::dsp
