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

double BandChange::change_db() const {
  if (output == 0.0 && input == 0.0) return 0.0;
  return 10.0 * std::log10(output / input);
}

std::vector<BandChange> octave_band_changes(std::span<const double> input, std::span<const double> output, double fs) {
  const auto n = static_cast<std::size_t>(std::lround(4.0 * fs));
  if (input.size() < n || output.size() < n || !(fs > 2.0)) return {};
  Welch welch({.fs = fs, .nperseg = n, .scaling = SpectrumScaling::spectrum});
  const auto in = welch.estimate(input), out = welch.estimate(output);
  std::vector<BandChange> bands;
  const double nyquist = fs / 2;
  for (double low = 1.0; low < nyquist; low *= 2.0) {
    // The last band runs to Nyquist; one shorter than half an octave joins the one before.
    double high = 2.0 * low;
    if (high * 1.5 > nyquist) high = nyquist;
    // Bins in [low, high): the next band starts at high.
    const double top = high == nyquist ? high : high - in.resolution / 2;
    bands.push_back({low, high, band_power(in, low, top), band_power(out, low, top)});
    if (high == nyquist) break;
  }
  return bands;
}

const BandChange* worst_band(const std::vector<BandChange>& bands) {
  double total = 0.0;
  for (const auto& b : bands) total += b.input;
  const BandChange* worst = nullptr;
  for (const auto& b : bands) {
    if (!(b.input > 1e-6 * total)) continue;
    if (!worst || b.change_db() > worst->change_db()) worst = &b;
  }
  return worst;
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
