#pragma once
// Welch power spectral density, the same numbers as scipy.signal.welch
// (one-sided, real input).

#include <cstddef>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "dnfkit/dsp/window.hpp"

namespace dnfkit::dsp {

enum class Detrend { none, constant };
enum class SpectrumScaling { density, spectrum };
enum class SpectrumAverage { mean, median };

struct WelchConfig {
  double fs = 1.0;
  Window window{WindowType::hann, 0.0};  ///< always periodic, as scipy's default
  std::size_t nperseg = 256;
  std::optional<std::size_t> noverlap;  ///< default nperseg / 2
  std::optional<std::size_t> nfft;      ///< default nperseg; >= nperseg zero-pads
  Detrend detrend = Detrend::constant;
  SpectrumScaling scaling = SpectrumScaling::density;
  SpectrumAverage average = SpectrumAverage::mean;
};

struct PowerSpectrum {
  std::vector<double> frequencies;  ///< rfftfreq(nfft, 1/fs)
  std::vector<double> power;        ///< V^2/Hz (density) or V^2 (spectrum)
  SpectrumScaling scaling = SpectrumScaling::density;
  double resolution = 0.0;  ///< bin spacing fs / nfft
  std::size_t segments = 0;
};

/// A configured estimator: validates the configuration and plans the FFT
/// once, then estimates any number of signals.
class Welch {
 public:
  explicit Welch(const WelchConfig& config);
  ~Welch();
  Welch(Welch&&) noexcept;
  Welch& operator=(Welch&&) noexcept;
  Welch(const Welch&) = delete;
  Welch& operator=(const Welch&) = delete;

  /// Throws std::invalid_argument if x is shorter than nperseg or holds a
  /// non-finite sample (naming its index).
  [[nodiscard]] PowerSpectrum estimate(std::span<const double> x);

  [[nodiscard]] const WelchConfig& config() const noexcept;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// Power in [f_low, f_high] (both inclusive): the sum of the bins for
/// `spectrum` scaling, the sum times the bin width for `density` scaling.
double band_power(const PowerSpectrum& spectrum, double f_low, double f_high);

SpectrumScaling parse_scaling(const std::string& name);
SpectrumAverage parse_average(const std::string& name);

}  // namespace dnfkit::dsp
