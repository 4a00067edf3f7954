#pragma once
// LMS and NLMS adaptive FIR filters. Filtering and adaptation are separate
// calls: `y = filter(x)` pushes x[n] and returns sum_k w[k] x[n-k];
// `update(e)` then moves every w[k] along e * x[n-k] -- the same x[n-k] that
// w[k] multiplied in the output. (Pairing w[k] with x[n-k-1] instead makes
// the gradient wrong by a one-sample delay, which flips its sign for input
// components above fs/4 and diverges.)

#include <cmath>
#include <concepts>
#include <cstddef>
#include <span>
#include <stdexcept>
#include <string>
#include <vector>

#include "dnfkit/dsp/delay_line.hpp"
#include "dnfkit/dsp/dot.hpp"
#include "dnfkit/dsp/nonfinite.hpp"

namespace dnfkit::dsp {

struct LmsConfig {
  std::size_t taps = 32;
  /// LMS: w += step * e * x. NLMS: w += step / (regulariser + x.x) * e * x,
  /// stable for 0 < step < 2.
  double step = 0.01;
  bool normalised = false;
  /// Added to the window energy x.x (in squared signal units) so that a silent
  /// input cannot divide by zero. The default suits signals in volts: the
  /// energy of 32 taps of 1 uV EEG is 3.2e-11.
  double regulariser = 1e-15;

  void validate() const;
};

template <std::floating_point T = double>
class LmsFilter : public NonFiniteCounter {
 public:
  explicit LmsFilter(const LmsConfig& config)
      : config_(validated(config)), weights_(config.taps, T{}), line_(config.taps) {}

  /// Pushes x[n] and returns the filter output y[n] = w . x.
  T filter(T x) noexcept {
    if (!std::isfinite(x)) {
      line_.reset();
      have_window_ = false;
      return record_nonfinite<T>();
    }
    line_.push(x);
    const T* window = line_.newest_first().data();
    if (config_.normalised) energy_ = dot(window, window, weights_.size());
    have_window_ = true;
    return dot(weights_.data(), window, weights_.size());
  }

  /// Adapts the weights to the error e[n] = d[n] - y[n] of the last filter().
  void update(T error) noexcept {
    if (!have_window_) return;  // nothing filtered since the last reset
    if (!std::isfinite(error)) {
      (void)record_nonfinite<T>();
      return;
    }
    T mu = static_cast<T>(config_.step);
    if (config_.normalised) mu /= static_cast<T>(config_.regulariser) + energy_;
    const T scaled = mu * error;
    const auto window = line_.newest_first();
    bool finite = true;
    for (std::size_t k = 0; k < weights_.size(); ++k) {
      weights_[k] += scaled * window[k];
      finite = finite && std::isfinite(weights_[k]);
    }
    if (!finite) {  // diverged: start learning again from zero weights
      reset_weights();
      reset();
      (void)record_nonfinite<T>();
    }
  }

  /// Clears the input history; the learned weights stay.
  void reset() noexcept {
    line_.reset();
    have_window_ = false;
    energy_ = T{};
  }
  void reset_weights() noexcept {
    for (auto& w : weights_) w = T{};
  }

  [[nodiscard]] std::span<const T> weights() const noexcept { return weights_; }
  /// Continues from learned weights (a saved filter); the input history stays.
  void set_weights(std::span<const T> w) {
    if (w.size() != weights_.size()) {
      throw std::invalid_argument("LMS: " + std::to_string(w.size()) + " weights for a filter of " +
                                  std::to_string(weights_.size()) + " taps");
    }
    weights_.assign(w.begin(), w.end());
  }
  [[nodiscard]] const LmsConfig& config() const noexcept { return config_; }

 private:
  static const LmsConfig& validated(const LmsConfig& c) {
    c.validate();
    return c;
  }
  LmsConfig config_;
  std::vector<T> weights_;
  DelayLine<T> line_;
  T energy_{};
  bool have_window_ = false;
};

}  // namespace dnfkit::dsp
