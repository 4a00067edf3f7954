// The registry of baseline cancellers (dnf/canceller.hpp) and the
// multi-reference regression against its equations: an exponentially
// weighted least-squares fit solved directly here.
#include <gtest/gtest.h>

#include <Eigen/Dense>

#include <cmath>
#include <random>
#include <set>
#include <string>
#include <vector>

#include "dnfkit/dnf/canceller.hpp"
#include "dnfkit/dnf/noise_canceller.hpp"

namespace {

using namespace dnfkit::dnf;

TEST(CancellerRegistry, NamesColumnsAndSwitchesAreConsistent) {
  std::set<std::string> names, columns{"signal", "dnf", "remover", "trigger", "reference"};
  for (const auto* t : baseline_types()) {
    EXPECT_TRUE(names.insert(std::string(t->name)).second) << t->name;
    EXPECT_EQ(find_baseline(t->name), t);
    for (const auto c : t->columns) EXPECT_TRUE(columns.insert(std::string(c)).second) << c << " of " << t->name;
    bool has_switch = false;
    for (const auto& s : t->settings) {
      EXPECT_EQ(s.section, "baselines") << s.key;
      if (s.dotted() == t->enabled_key) {
        has_switch = true;
        EXPECT_EQ(s.type, SettingType::boolean);
      }
    }
    EXPECT_TRUE(has_switch) << t->name << ": its enabled_key is not one of its settings";
    // Every type makes a canceller of K references with its defaults.
    for (const std::size_t k : {1u, 3u}) {
      const ChainShape shape{.fs = 250.0, .taps = 8, .references = k, .warmup = 0, .power_time_constant = 100.0};
      t->validate({}, shape);
      EXPECT_NE(t->make({}, shape), nullptr);
      EXPECT_GT(t->cost(shape), 0.0);
    }
  }
  EXPECT_EQ(find_baseline("rls"), nullptr);
  // A chain computes the columns of the types that are on, in registry order.
  auto config = CancellerConfig::defaults_for(250.0);
  config.baselines = {};
  for (const auto* t : baseline_types()) config.baselines[std::string(t->enabled_key)] = true;
  std::vector<std::string> expected{"signal", "dnf", "remover"};
  for (const auto* t : baseline_types()) expected.insert(expected.end(), t->columns.begin(), t->columns.end());
  expected.insert(expected.end(), {"trigger", "reference"});
  EXPECT_EQ(NoiseCanceller(config).columns(), expected);
}

// What the analyses compare and how they name it come from the registry,
// so a new baseline is reported and titled without another file touched.
TEST(CancellerRegistry, TheAnalysesCompareAndNameTheReportedBaselines) {
  std::vector<std::string_view> expected{signal_column, dnf_column};
  bool some_learn = false;
  for (const auto* t : baseline_types()) {
    if (t->reported) expected.insert(expected.end(), t->columns.begin(), t->columns.end());
    EXPECT_FALSE(t->title.empty()) << t->name;
    some_learn = some_learn || t->learns;
    for (const auto c : t->columns) {
      EXPECT_EQ(baseline_of_column(c), t);
      if (t->columns.size() == 1) {
        EXPECT_EQ(column_title(c), t->title);
      }
    }
  }
  EXPECT_TRUE(some_learn) << "no learning baseline to judge the DNF against";
  EXPECT_EQ(compared_columns(), expected);
  EXPECT_EQ(column_title(signal_column), "inner");
  EXPECT_EQ(column_title(dnf_column), "DNF");
  EXPECT_EQ(column_title("remover"), "remover");  // not a baseline's: as it is
  EXPECT_EQ(baseline_of_column("remover"), nullptr);
  // The report's comparison as published: the input, the DNF, LMS and the Laplace difference.
  EXPECT_EQ(compared_columns(), (std::vector<std::string_view>{"signal", "dnf", "lms", "laplace"}));
}

// The regression's output at instant n is the signal minus beta_n . x_n,
// beta_n solving (C + r I) beta = c for the exponentially weighted moments
// of the instants before n: C = sum_k a (1 - a)^(n-1-k) x_k x_k^T.
TEST(Regression, IsTheExponentiallyWeightedLeastSquaresFitOfThePastInstants) {
  const auto* type = find_baseline("regression");
  ASSERT_NE(type, nullptr);
  const double fs = 100.0, seconds = 3.0, alpha = 1.0 / (seconds * fs);
  const ChainShape shape{.fs = fs, .taps = 1, .references = 2, .warmup = 10, .power_time_constant = 100.0};
  auto canceller = type->make({{"baselines.regression_seconds", seconds}}, shape);
  std::mt19937_64 rng(3);
  std::normal_distribution<double> normal;
  const std::size_t n = 1200;
  std::vector<Eigen::Vector2d> x(n);
  std::vector<double> d(n), out(n);
  for (std::size_t i = 0; i < n; ++i) {
    const double common = normal(rng);
    x[i] = {common + 0.3 * normal(rng), 0.5 * common + normal(rng)};
    d[i] = 0.1 * normal(rng) + 0.8 * x[i][0] - 0.3 * x[i][1];
    double o = 0;
    canceller->process({.signal = d[i], .delayed = d[i], .references = {x[i].data(), 2},
                        .delayed_references = {x[i].data(), 2}, .learn = true},
                       {&o, 1});
    out[i] = o;
  }
  for (const std::size_t at : {std::size_t{50}, std::size_t{400}, n - 1}) {
    Eigen::Matrix2d c = Eigen::Matrix2d::Zero();
    Eigen::Vector2d cross = Eigen::Vector2d::Zero();
    for (std::size_t k = 0; k < at; ++k) {
      const double w = alpha * std::pow(1 - alpha, static_cast<double>(at - 1 - k));
      c += w * x[k] * x[k].transpose();
      cross += w * x[k] * d[k];
    }
    const double ridge = 1e-9 * c.trace() / 2;
    const Eigen::Vector2d beta = (c + ridge * Eigen::Matrix2d::Identity()).ldlt().solve(cross);
    // Recursion and direct sum round differently: 1e-9 of the signal is far
    // above that and far below any fitting error.
    EXPECT_NEAR(out[at], d[at] - beta.dot(x[at]), 1e-9) << "at " << at;
  }
  // Nothing is subtracted during the warm-up.
  EXPECT_EQ(out[5], d[5]);
  // With the fit settled, what is left is the part the references do not explain.
  double left = 0;
  for (std::size_t i = n - 300; i < n; ++i) left += out[i] * out[i];
  EXPECT_LT(std::sqrt(left / 300), 0.15);  // the 0.1 of independent noise, a fit error of a few percent

  // A non-finite input starts the fit again instead of poisoning it.
  double o = 0;
  const double nan = std::nan("");
  canceller->process({.signal = nan, .delayed = nan, .references = {x[0].data(), 2}, .delayed_references = {x[0].data(), 2}},
                     {&o, 1});
  canceller->process({.signal = d[1], .delayed = d[1], .references = {x[1].data(), 2},
                      .delayed_references = {x[1].data(), 2}},
                     {&o, 1});
  EXPECT_EQ(o, d[1]);  // back in its warm-up, finite
}

TEST(Regression, RefusesANonPositiveWindow) {
  const auto* type = find_baseline("regression");
  EXPECT_THROW(type->validate({{"baselines.regression_seconds", 0.0}}, {}), std::invalid_argument);
  EXPECT_THROW(type->validate({{"baselines.regression_seconds", std::nan("")}}, {}), std::invalid_argument);
}

}  // namespace
