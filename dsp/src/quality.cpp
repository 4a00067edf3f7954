#include "dnfkit/dsp/quality.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

#include "dnfkit/dsp/butterworth.hpp"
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

std::vector<std::pair<double, double>> octave_bands(double fs) {
  std::vector<std::pair<double, double>> bands;
  const double nyquist = fs / 2;
  for (double low = 1.0; low < nyquist; low *= 2.0) {
    // The last band runs to Nyquist; one shorter than half an octave joins the one before.
    const double high = 2.0 * low * 1.5 > nyquist ? nyquist : 2.0 * low;
    bands.emplace_back(low, high);
    if (high == nyquist) break;
  }
  return bands;
}

std::vector<BandChange> octave_band_changes(std::span<const double> input, std::span<const double> output, double fs) {
  const auto n = static_cast<std::size_t>(std::lround(4.0 * fs));
  if (input.size() < n || output.size() < n || !(fs > 2.0)) return {};
  Welch welch({.fs = fs, .nperseg = n, .scaling = SpectrumScaling::spectrum});
  const auto in = welch.estimate(input), out = welch.estimate(output);
  std::vector<BandChange> bands;
  for (const auto& [low, high] : octave_bands(fs)) {
    // Bins in [low, high): the next band starts at high.
    const double top = high == fs / 2 ? high : high - in.resolution / 2;
    bands.push_back({low, high, band_power(in, low, top), band_power(out, low, top)});
  }
  return bands;
}

namespace {

std::vector<SecondOrderSection> band_filter(double fs, double low, double high) {
  return high >= fs / 2 ? butterworth_highpass(2, fs, low) : butterworth_bandpass(2, fs, low, high);
}

}  // namespace

OctaveBandMonitor::OctaveBandMonitor(double fs, double time_constant) {
  for (const auto& [low, high] : octave_bands(fs)) {
    const auto sections = band_filter(fs, low, high);
    bands_.push_back({low, high, BiquadCascade<double>(sections), BiquadCascade<double>(sections),
                      RunningMean(time_constant), RunningMean(time_constant)});
  }
}

void OctaveBandMonitor::push(double input, double output, bool counted) noexcept {
  if (!std::isfinite(input) || !std::isfinite(output)) return;
  counted_ += counted;
  for (auto& b : bands_) {
    const double i = b.input_filter.filter(input), o = b.output_filter.filter(output);
    b.input_power.push(i * i);
    b.output_power.push(o * o);
    if (counted) {
      b.input_sum += i * i;
      b.output_sum += o * o;
    }
  }
}

std::vector<BandChange> OctaveBandMonitor::recent() const {
  std::vector<BandChange> out;
  for (const auto& b : bands_) out.push_back({b.low, b.high, b.input_power.value(), b.output_power.value()});
  return out;
}

std::vector<BandChange> OctaveBandMonitor::overall() const {
  std::vector<BandChange> out;
  if (counted_ == 0) return out;
  for (const auto& b : bands_) out.push_back({b.low, b.high, b.input_sum, b.output_sum});
  return out;
}

void OctaveBandMonitor::reset() noexcept {
  for (auto& b : bands_) {
    b.input_filter.reset();
    b.output_filter.reset();
    b.input_power.reset();
    b.output_power.reset();
  }
}

void OctaveBandMonitor::archive(StateArchive& a) {
  for (auto& b : bands_) {
    b.input_filter.archive(a);
    b.output_filter.archive(a);
    b.input_power.archive(a);
    b.output_power.archive(a);
    a.value(b.input_sum);
    a.value(b.output_sum);
  }
  a.value(counted_);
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
