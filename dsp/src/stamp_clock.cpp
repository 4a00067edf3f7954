#include "dnfkit/dsp/stamp_clock.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

namespace dnfkit::dsp {

StampClock::StampClock(Config config) : config_(config) {
  if (!(config.fs > 0 && std::isfinite(config.fs)) || !(config.tolerance_s > 0) ||
      !(config.time_constant_s > config.tolerance_s && std::isfinite(config.time_constant_s)) ||
      !(config.reanchor_s > 0 && std::isfinite(config.reanchor_s))) {
    throw std::invalid_argument("StampClock: needs fs > 0, 0 < tolerance_s < time_constant_s and reanchor_s > 0");
  }
}

double StampClock::fitted(std::uint64_t sample) const {
  if (!anchored_) return std::numeric_limits<double>::quiet_NaN();
  const double steps = sample >= anchor_sample_ ? static_cast<double>(sample - anchor_sample_)
                                                : -static_cast<double>(anchor_sample_ - sample);
  return base_ + steps / config_.fs;
}

StampClock::Stamp StampClock::stamp(std::uint64_t sample, double given) {
  Stamp s;
  const auto anchor = [&] {
    anchored_ = true;
    anchor_sample_ = sample;
    base_ = given;
    fit_weight_ = 1;
    in_run_ = false;
    s.fitted = s.checked = given;
  };
  if (!anchored_) {
    if (std::isfinite(given)) {
      anchor();
    } else {
      ++replaced_;
      s.replaced = true;
      s.fitted = s.checked = given;
    }
    return s;
  }
  s.fitted = fitted(sample);
  const double residual = given - s.fitted;
  if (std::isfinite(residual) && std::abs(residual) <= config_.tolerance_s) {
    in_run_ = false;
    // A plain mean over the first stamps, then an exponential one: a
    // stamp moves the line by at most tolerance / (fs x time constant), less
    // than a sample's step, so that the fitted stamps keep increasing.
    fit_weight_ = std::min(fit_weight_ + 1, config_.fs * config_.time_constant_s);
    base_ += residual / fit_weight_;
    s.checked = given;
    return s;
  }
  if (std::isfinite(residual)) {
    if (in_run_ && std::abs(residual - run_residual_) <= config_.tolerance_s) {
      if (static_cast<double>(sample - run_first_) >= config_.reanchor_s * config_.fs) {
        ++reanchored_;
        anchor();
        s.reanchored = true;
        return s;
      }
    } else {
      in_run_ = true;
      run_first_ = sample;
      run_residual_ = residual;
    }
  }
  ++replaced_;
  s.replaced = true;
  s.checked = s.fitted;
  return s;
}

}  // namespace dnfkit::dsp
