#include "dnfkit/dsp/quality.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

#include "dnfkit/dsp/dot.hpp"
#include "dnfkit/dsp/welch.hpp"

namespace dnfkit::dsp {
namespace {

void check(std::span<const double> a, std::span<const double> b) {
  if (a.size() != b.size() || a.empty()) {
    throw std::invalid_argument("quality: signals of " + std::to_string(a.size()) + " and " +
                                std::to_string(b.size()) + " samples; need equal, non-zero lengths");
  }
}

double dot(std::span<const double> a, std::span<const double> b) { return dsp::dot(a.data(), b.data(), a.size()); }

}  // namespace

double best_fit_gain(std::span<const double> output, std::span<const double> clean) {
  check(output, clean);
  return dot(output, clean) / dot(clean, clean);
}

double snr_db(std::span<const double> output, std::span<const double> clean) {
  check(output, clean);
  double err = 0.0;
  for (std::size_t i = 0; i < output.size(); ++i) err += (output[i] - clean[i]) * (output[i] - clean[i]);
  return 10.0 * std::log10(dot(clean, clean) / err);
}

double noise_band_power(std::span<const double> x, double fs, double f_low, double f_high) {
  const auto n = static_cast<std::size_t>(fs);
  if (x.size() < n) return std::nan("");
  Welch welch({.fs = fs, .nperseg = n, .scaling = SpectrumScaling::spectrum});
  return band_power(welch.estimate(x), f_low, std::min(f_high, fs / 2));
}

double scale_invariant_snr_db(std::span<const double> output, std::span<const double> clean) {
  const double g = best_fit_gain(output, clean);
  double target = 0.0, err = 0.0;
  for (std::size_t i = 0; i < output.size(); ++i) {
    target += g * clean[i] * g * clean[i];
    err += (output[i] - g * clean[i]) * (output[i] - g * clean[i]);
  }
  return 10.0 * std::log10(target / err);
}

}  // namespace dnfkit::dsp
