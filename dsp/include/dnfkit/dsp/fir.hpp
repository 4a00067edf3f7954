#pragma once
// FIR filter with arbitrary taps, and windowed-sinc design equal to
// scipy.signal.firwin.

#include <cmath>
#include <concepts>
#include <cstddef>
#include <span>
#include <vector>

#include "dnfkit/dsp/block.hpp"
#include "dnfkit/dsp/butterworth.hpp"
#include "dnfkit/dsp/delay_line.hpp"
#include "dnfkit/dsp/dot.hpp"
#include "dnfkit/dsp/nonfinite.hpp"
#include "dnfkit/dsp/window.hpp"

namespace dnfkit::dsp {

/// Checks that taps are non-empty and finite; throws std::invalid_argument.
void validate_taps(std::span<const double> taps);

template <std::floating_point T = double>
class FirFilter : public NonFiniteCounter {
 public:
  /// y[n] = sum_k taps[k] x[n - k].
  explicit FirFilter(std::vector<double> taps) : line_(checked_size(taps)) {
    taps_.reserve(taps.size());
    for (double t : taps) taps_.push_back(static_cast<T>(t));
  }

  T filter(T x) noexcept {
    if (!std::isfinite(x)) {
      line_.reset();
      return record_nonfinite<T>();
    }
    line_.push(x);
    return dot(taps_.data(), line_.newest_first().data(), taps_.size());
  }

  void filter(std::span<const T> in, std::span<T> out) { filter_block(*this, in, out); }
  void filter(std::span<T> inout) noexcept { filter_block_in_place(*this, inout); }

  void reset() noexcept { line_.reset(); }
  [[nodiscard]] std::span<const T> taps() const noexcept { return taps_; }

 private:
  static std::size_t checked_size(const std::vector<double>& taps) {
    validate_taps(taps);
    return taps.size();
  }
  std::vector<T> taps_;
  DelayLine<T> line_;
};

/// Windowed-sinc design as scipy.signal.firwin(numtaps, cutoff, window=...,
/// pass_zero=..., scale=True, fs=fs). `high` is used by band-pass and
/// band-stop only. High-pass and band-stop need an odd number of taps.
std::vector<double> firwin(std::size_t numtaps, BandType type, double fs, double low,
                           double high = 0.0, const Window& window = {WindowType::hamming, 0.0},
                           bool scale = true);

}  // namespace dnfkit::dsp
