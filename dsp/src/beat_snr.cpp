#include "dnfkit/dsp/beat_snr.hpp"

#include <cmath>
#include <stdexcept>
#include <string>

#include "dnfkit/dsp/butterworth.hpp"
#include "dnfkit/dsp/format.hpp"
#include "dnfkit/dsp/stats.hpp"
#include "dnfkit/dsp/zero_phase.hpp"

namespace dnfkit::dsp {
namespace {

std::vector<double> band(std::span<const double> x, double fs, double low, double high) {
  return sosfiltfilt(butterworth_bandpass(2, fs, low, high), x);
}

// The mean epoch around the usable peaks, and how many there were.
std::vector<double> mean_epoch(const std::vector<double>& x, std::span<const std::size_t> peaks,
                               const BeatSnrConfig& c, std::vector<std::vector<double>>* epochs) {
  const auto before = static_cast<std::size_t>(std::floor(c.before * c.fs));
  const auto after = static_cast<std::size_t>(std::floor(c.after * c.fs));
  const auto first = static_cast<std::size_t>(std::ceil(c.skip * c.fs));
  std::vector<double> mean(before + after + 1, 0.0);
  std::size_t count = 0;
  for (const auto p : peaks) {
    if (p < before || p - before < first || p + after >= x.size()) continue;
    std::vector<double> e(x.begin() + static_cast<std::ptrdiff_t>(p - before),
                          x.begin() + static_cast<std::ptrdiff_t>(p + after + 1));
    for (std::size_t k = 0; k < e.size(); ++k) mean[k] += e[k];
    ++count;
    if (epochs) epochs->push_back(std::move(e));
  }
  if (count == 0) throw std::invalid_argument("beat-locked SNR: no beat epoch fits after the first " + format_number(c.skip) + " s");
  for (auto& v : mean) v /= static_cast<double>(count);
  return mean;
}

}  // namespace

void BeatSnrConfig::validate() const {
  if (!(fs > 0)) throw std::invalid_argument("beat-locked SNR: fs must be positive");
  if (!(detect_low > 0 && detect_low < detect_high && detect_high < fs / 2) ||
      !(band_low > 0 && band_low < band_high && band_high < fs / 2)) {
    throw std::invalid_argument("beat-locked SNR: bands must lie inside (0, fs/2)");
  }
  if (!(min_interval * fs >= 1.0) || !(before >= 0 && after > 0 && skip >= 0)) {
    throw std::invalid_argument("beat-locked SNR: interval and epoch must be positive");
  }
}

std::vector<std::size_t> find_r_peaks(std::span<const double> input, const BeatSnrConfig& c) {
  c.validate();
  auto x = band(input, c.fs, c.detect_low, c.detect_high);
  std::vector<double> negated(x.size());
  for (std::size_t i = 0; i < x.size(); ++i) negated[i] = -x[i];
  if (quantile(negated, 0.995) > quantile(x, 0.995)) x.swap(negated);
  return find_peaks(x, c.height_fraction * quantile(x, 0.99), c.min_interval * c.fs);
}

BeatScore beat_locked_snr(std::span<const double> column, std::span<const double> input,
                          std::span<const std::size_t> peaks, const BeatSnrConfig& c) {
  c.validate();
  if (column.size() != input.size()) throw std::invalid_argument("beat-locked SNR: columns differ in length");
  std::vector<std::vector<double>> epochs;
  const auto t = mean_epoch(band(column, c.fs, c.band_low, c.band_high), peaks, c, &epochs);
  const auto t_in = mean_epoch(band(input, c.fs, c.band_low, c.band_high), peaks, c, nullptr);
  double t_mean = 0;
  for (const double v : t) t_mean += v;
  t_mean /= static_cast<double>(t.size());
  double signal = 0, noise = 0, cross = 0, in_power = 0;
  for (std::size_t k = 0; k < t.size(); ++k) {
    signal += (t[k] - t_mean) * (t[k] - t_mean);
    cross += t[k] * t_in[k];
    in_power += t_in[k] * t_in[k];
  }
  signal /= static_cast<double>(t.size());
  for (const auto& e : epochs) {
    for (std::size_t k = 0; k < e.size(); ++k) noise += (e[k] - t[k]) * (e[k] - t[k]);
  }
  noise /= static_cast<double>(epochs.size() * t.size());
  return {10.0 * std::log10(signal / noise), in_power > 0 ? cross / in_power : 0.0, epochs.size()};
}

}  // namespace dnfkit::dsp
