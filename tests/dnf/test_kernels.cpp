// Every dense kernel set this CPU runs, against a plain reference written
// from the definitions, and the DNF under each set against the baseline set.

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include "dnfkit/dnf/deep_neuronal_filter.hpp"
#include "dnfkit/dnf/kernels.hpp"

using namespace dnfkit::dnf;
using kernels::Isa;

namespace {

// Restores the set that was active, whatever a test selects.
class EveryKernelSet : public ::testing::Test {
 protected:
  void TearDown() override { kernels::use_isa(saved_); }
  Isa saved_ = kernels::active_isa();
};

template <class T>
std::vector<T> uniform(std::size_t n, std::mt19937_64& rng) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::vector<T> v(n);
  for (auto& x : v) x = static_cast<T>(u(rng));
  return v;
}

// Sums in another order differ by at most about n eps sum |terms| (Higham's
// bound for recursive summation is n eps / (1 - n eps) times that sum; a
// fused multiply-add only removes roundings). 2 n eps covers the pairwise
// and blocked orders of every set.
template <class T>
double sum_tolerance(std::size_t n, double sum_of_magnitudes) {
  return 2.0 * static_cast<double>(n + 1) * static_cast<double>(std::numeric_limits<T>::epsilon()) * sum_of_magnitudes;
}

// out[j] = sum_i w(j, i) v[i] (or, transposed, out[i] = sum_j w(j, i) v[j])
// to within sum_tolerance, the products summed exactly enough in double.
template <class T>
void expect_products(const std::vector<T>& out, const std::vector<T>& w, const std::vector<T>& v, std::size_t rows,
                     std::size_t cols, bool transposed, const std::string& what) {
  const std::size_t n = transposed ? cols : rows, terms = transposed ? rows : cols;
  for (std::size_t a = 0; a < n; ++a) {
    double exact = 0, magnitude = 0;
    for (std::size_t b = 0; b < terms; ++b) {
      const double p = static_cast<double>(transposed ? w[b * cols + a] : w[a * cols + b]) * static_cast<double>(v[b]);
      exact += p;
      magnitude += std::abs(p);
    }
    ASSERT_NEAR(static_cast<double>(out[a]), exact, sum_tolerance<T>(terms, magnitude)) << what << " " << a;
  }
}

// Shapes around every vector width (2 to 16 lanes), the narrow layers of a
// funnel, and the DNF's own first layers.
const std::vector<std::pair<std::size_t, std::size_t>> kShapes = {
    {1, 1}, {1, 3}, {3, 7}, {5, 8}, {7, 15}, {9, 16}, {4, 17}, {13, 31}, {8, 32}, {11, 33}, {40, 100}, {100, 100}, {3, 500}};

template <class T>
void check_set(const kernels::Dense<T>& k, const std::string& what) {
  std::mt19937_64 rng(11);
  for (auto [rows, cols] : kShapes) {
    SCOPED_TRACE(what + " " + std::to_string(rows) + "x" + std::to_string(cols));
    const auto w0 = uniform<T>(rows * cols, rng), x = uniform<T>(cols, rng), x2 = uniform<T>(cols, rng),
               delta = uniform<T>(rows, rng);
    const T rate = T(0.37);

    std::vector<T> y(rows);
    k.forward(w0.data(), x.data(), y.data(), rows, cols);
    expect_products(y, w0, x, rows, cols, false, "forward row");

    // The update: each weight gets one product added, as the definition
    // w + (rate delta_j) x_i, to within one rounding (with or without FMA).
    const auto expect_updated = [&](const std::vector<T>& w, const std::vector<T>& before, const std::vector<T>& input) {
      for (std::size_t j = 0; j < rows; ++j) {
        for (std::size_t i = 0; i < cols; ++i) {
          const double want = static_cast<double>(before[j * cols + i] + (rate * delta[j]) * input[i]);
          ASSERT_NEAR(static_cast<double>(w[j * cols + i]), want,
                      2.0 * static_cast<double>(std::numeric_limits<T>::epsilon()) * (std::abs(want) + 1.0))
              << "weight " << j << "," << i;
        }
      }
    };
    auto w = w0;
    k.update(w.data(), x.data(), delta.data(), rate, rows, cols);
    expect_updated(w, w0, x);

    // backward_update: the sums use the weights before the update.
    w = w0;
    std::vector<T> back(cols);
    k.backward_update(w.data(), x.data(), delta.data(), rate, back.data(), rows, cols);
    expect_updated(w, w0, x);
    expect_products(back, w0, delta, rows, cols, true, "backward column");

    // update_forward: the update with x, then the forward pass with x2 on
    // the updated weights.
    w = w0;
    std::vector<T> step(rows);
    for (std::size_t j = 0; j < rows; ++j) step[j] = rate * delta[j];
    k.update_forward(w.data(), x.data(), step.data(), x2.data(), y.data(), rows, cols);
    expect_updated(w, w0, x);
    expect_products(y, w, x2, rows, cols, false, "update_forward row");
  }

  // tanh within 2 epsilon of the exact value, absolutely (the bound the
  // kernels state: 1 - 2 / (exp(2|x|) + 1) with a 1-ulp exp; the net sums
  // activations of size up to 1, so an absolute bound is the one that
  // matters), at every length around the vector widths, over 13 decades of
  // |x| both signs, at saturation and past it, with the signed zero and NaN.
  const T bound = 2 * std::numeric_limits<T>::epsilon();
  for (std::size_t n : {1u, 2u, 3u, 7u, 8u, 9u, 16u, 17u, 33u, 4001u}) {
    std::vector<T> v(n), y(n);
    for (std::size_t i = 0; i < n; ++i) {
      const double u = static_cast<double>(i) / static_cast<double>(n);
      v[i] = static_cast<T>((i % 2 ? -1.0 : 1.0) * std::pow(10.0, -10.0 + 13.0 * u));
    }
    v[0] = T(-0.0);
    k.tanh(v.data(), y.data(), n);
    for (std::size_t i = 0; i < n; ++i) {
      const auto exact = static_cast<T>(std::tanh(static_cast<long double>(v[i])));
      ASSERT_NEAR(y[i], exact, bound) << what << " tanh(" << v[i] << ")";
      ASSERT_LE(std::abs(y[i]), T(1)) << what << " tanh(" << v[i] << ")";
    }
    EXPECT_TRUE(std::signbit(y[0])) << what << ": tanh(-0) is -0";
  }
  const std::vector<T> special{std::numeric_limits<T>::quiet_NaN(), std::numeric_limits<T>::infinity(),
                               -std::numeric_limits<T>::infinity(), std::numeric_limits<T>::max(), T(-1e30), T(0)};
  std::vector<T> y(special.size());
  k.tanh(special.data(), y.data(), special.size());
  EXPECT_TRUE(std::isnan(y[0])) << what << ": tanh(NaN) is NaN";
  EXPECT_EQ(y[1], T(1)) << what;
  EXPECT_EQ(y[2], T(-1)) << what;
  EXPECT_EQ(y[3], T(1)) << what;
  EXPECT_EQ(y[4], T(-1)) << what;
  EXPECT_EQ(y[5], T(0)) << what;
  EXPECT_FALSE(std::signbit(y[5])) << what << ": tanh(+0) is +0";
}

}  // namespace

TEST_F(EveryKernelSet, AgreesWithThePlainDefinitions) {
  ASSERT_FALSE(kernels::supported_isas().empty());
  EXPECT_EQ(kernels::supported_isas().front(), Isa::baseline);
  for (Isa isa : kernels::supported_isas()) {
    const auto* set = kernels::built(isa);
    ASSERT_NE(set, nullptr);
    EXPECT_EQ(std::string(set->name), std::string(kernels::to_string(isa)));
    check_set(set->f64, set->name + std::string(" double"));
    check_set(set->f32, set->name + std::string(" float"));
  }
}

// The default is the widest set the CPU runs (unless DNFKIT_ISA says otherwise).
TEST_F(EveryKernelSet, TheWidestSupportedSetIsActiveByDefault) {
  if (std::getenv("DNFKIT_ISA")) GTEST_SKIP() << "DNFKIT_ISA chooses the set in this run";
  EXPECT_EQ(saved_, kernels::supported_isas().back());
  for (Isa isa : {Isa::baseline, Isa::avx2, Isa::avx512}) {
    if (kernels::supported(isa)) {
      kernels::use_isa(isa);
      EXPECT_EQ(kernels::active_isa(), isa);
    } else {
      EXPECT_THROW(kernels::use_isa(isa), std::invalid_argument);
    }
  }
  EXPECT_EQ(kernels::parse_isa("avx2"), Isa::avx2);
  try {
    (void)kernels::parse_isa("sse9");
    FAIL() << "parse_isa accepted sse9";
  } catch (const std::invalid_argument& e) {
    EXPECT_EQ(std::string(e.what()), "instruction set 'sse9': expected baseline, avx2 or avx512");
  }
}

// The whole filter (forward, fused backward pass, deferred first-layer
// update, tanh) under each set tracks the baseline set. Rounding
// differences grow while the net learns, so the bound is on the output
// relative to the signal's size: 1e-9 in double, 1e-3 in float, over 3 s
// at 1 kHz of learning with the published shape (6 layers).
template <class Filter>
void compare_with_baseline(double tolerance) {
  const auto run = [](Isa isa) {
    kernels::use_isa(isa);
    Filter f({.taps = 37, .layers = 6, .learning_rate = 0.05});
    std::vector<double> out;
    for (int i = 0; i < 3000; ++i) {
      const double noise = std::sin(0.05 * i) + 0.5 * std::sin(0.31 * i + 1.0);
      out.push_back(f.filter(0.2 * std::sin(0.011 * i) + std::tanh(2.0 * noise), noise));
    }
    return std::pair{out, f.network().weight_distance(0)};
  };
  const auto [reference, reference_distance] = run(Isa::baseline);
  for (Isa isa : kernels::supported_isas()) {
    const auto [out, distance] = run(isa);
    double worst = 0;
    for (std::size_t i = 0; i < out.size(); ++i) worst = std::max(worst, std::abs(out[i] - reference[i]));
    EXPECT_LT(worst, tolerance) << kernels::to_string(isa);
    EXPECT_NEAR(distance, reference_distance, tolerance * (1.0 + reference_distance)) << kernels::to_string(isa);
    EXPECT_GT(distance, 0.1) << "the net must have learned for the comparison to mean anything";
  }
}

TEST_F(EveryKernelSet, TheDnfAgreesWithTheBaselineSetDouble) { compare_with_baseline<DeepNeuronalFilter>(1e-9); }
TEST_F(EveryKernelSet, TheDnfAgreesWithTheBaselineSetFloat) { compare_with_baseline<DeepNeuronalFilterFloat>(1e-3); }

// A deferred first-layer update is invisible from outside: reading the
// weights (which applies it at once) changes nothing, bit for bit, in what
// the filter does next. dnfkit clean reads the distances 10 times a second
// and dnfkitd does not, and the two must agree.
TEST_F(EveryKernelSet, ADeferredUpdateGivesTheSameResultWheneverItIsApplied) {
  for (Isa isa : kernels::supported_isas()) {
    kernels::use_isa(isa);
    DeepNeuronalFilter a({.taps = 20, .layers = 3}), b({.taps = 20, .layers = 3});
    for (int i = 0; i < 2000; ++i) {
      const double r = std::sin(0.2 * i) + 0.3 * std::sin(0.77 * i);
      ASSERT_EQ(a.filter(0.5 * r + 0.1 * std::sin(0.01 * i), r), b.filter(0.5 * r + 0.1 * std::sin(0.01 * i), r))
          << kernels::to_string(isa) << " sample " << i;
      if (i % 7 == 0) (void)b.network().weight_distance(0);  // applies b's deferred update early
    }
    EXPECT_EQ(a.network().layer(0).weights, b.network().layer(0).weights) << kernels::to_string(isa);
    EXPECT_GT(a.network().weight_distance(0), 0.0);
  }
}
