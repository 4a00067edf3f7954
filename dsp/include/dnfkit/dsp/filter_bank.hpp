#pragma once
// A bank of filters that turns one predictor signal into several delayed,
// smeared copies, so that a learner can pick the timing that anticipates a
// disturbance (ICO learning and the closed-loop controllers).
//
// Resonators: second-order low-pass with poles r e^{+-j w}, r = exp(-pi f / q),
// w = 2 pi f sqrt(1 - 1 / (4 q^2)) (f = 1 / period in cycles per step; a
// damped oscillator whose impulse response peaks about period/4..period/2
// steps after its input), numerator scaled for unity gain at DC. Delays: the
// input `period` steps ago (an FIR delay line).

#include <cstddef>
#include <span>
#include <vector>

#include "dnfkit/dsp/biquad.hpp"
#include "dnfkit/dsp/delay_line.hpp"

namespace dnfkit::dsp {

enum class FilterBankType { resonator, delay };

struct FilterBankConfig {
  FilterBankType type = FilterBankType::resonator;
  std::size_t filters = 5;
  double longest_period = 10.0;  ///< steps (published: 10 down to 3)
  double shortest_period = 3.0;
  double q = 0.51;  ///< resonator quality factor (> 0.5: underdamped); published ICO value
  void validate() const;
  /// The periods, evenly spaced from the longest to the shortest.
  [[nodiscard]] std::vector<double> periods() const;
};

/// The resonator of one period, with H(1) = 1.
SecondOrderSection resonator_section(double period, double q);

class FilterBank {
 public:
  explicit FilterBank(const FilterBankConfig& config);
  /// Filters one sample into out (size() values). Never allocates.
  void filter(double x, std::span<double> out);
  void reset();
  /// The filters' memory, for saving and resuming exactly.
  [[nodiscard]] std::vector<double> memory() const;
  void set_memory(std::span<const double> memory);
  [[nodiscard]] std::size_t size() const noexcept { return size_; }
  [[nodiscard]] const FilterBankConfig& config() const noexcept { return config_; }

 private:
  FilterBankConfig config_;
  std::size_t size_;
  std::vector<BiquadCascade<double>> resonators_;
  DelayLine<double> history_;
  std::vector<std::size_t> delays_;
};

}  // namespace dnfkit::dsp
