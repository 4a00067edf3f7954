#include "dnfkit/dsp/quality.hpp"

#include <cmath>
#include <stdexcept>
#include <string>

namespace dnfkit::dsp {
namespace {

void check(std::span<const double> a, std::span<const double> b) {
  if (a.size() != b.size() || a.empty()) {
    throw std::invalid_argument("quality: signals of " + std::to_string(a.size()) + " and " +
                                std::to_string(b.size()) + " samples; need equal, non-zero lengths");
  }
}

double dot(std::span<const double> a, std::span<const double> b) {
  double s = 0.0;
  for (std::size_t i = 0; i < a.size(); ++i) s += a[i] * b[i];
  return s;
}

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
