#pragma once
// The simulators' random numbers (private to datasets).

#include <cmath>
#include <cstdint>
#include <numbers>
#include <random>

namespace dnfkit::datasets::detail {

// Gaussian samples from mt19937_64 by Box-Muller: reproducible across
// standard libraries (std::normal_distribution is not).
class Gaussian {
 public:
  explicit Gaussian(std::uint64_t seed) : rng_(seed) {}
  double operator()(double sd) {
    if (have_spare_) {
      have_spare_ = false;
      return sd * spare_;
    }
    const double u1 = (static_cast<double>(rng_() >> 11) + 1.0) * (1.0 / 9007199254740993.0);
    const double u2 = static_cast<double>(rng_() >> 11) * (1.0 / 9007199254740992.0);
    const double r = std::sqrt(-2.0 * std::log(u1));
    spare_ = r * std::sin(2 * std::numbers::pi * u2);
    have_spare_ = true;
    return sd * r * std::cos(2 * std::numbers::pi * u2);
  }
  double uniform(double lo, double hi) {
    return lo + (hi - lo) * static_cast<double>(rng_() >> 11) * (1.0 / 9007199254740992.0);
  }

 private:
  std::mt19937_64 rng_;
  double spare_ = 0.0;
  bool have_spare_ = false;
};

}  // namespace dnfkit::datasets::detail
