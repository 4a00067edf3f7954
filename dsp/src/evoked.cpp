#include "dnfkit/dsp/evoked.hpp"

#include <cmath>
#include <stdexcept>
#include <string>

#include "dnfkit/dsp/format.hpp"
#include "dnfkit/dsp/stats.hpp"
#include "dnfkit/dsp/welch.hpp"

namespace dnfkit::dsp {
namespace {

// int(t * fs) in Python: truncation toward zero.
std::size_t python_int(double seconds, double fs) { return static_cast<std::size_t>(seconds * fs); }

}  // namespace

IncompleteEpoch::IncompleteEpoch(std::size_t event_sample, std::size_t needed, std::size_t available)
    : std::invalid_argument("the epoch of the trigger at sample " + std::to_string(event_sample) +
                            " needs samples up to " + std::to_string(needed - 1) + " but the data end at " +
                            std::to_string(available - 1)),
      event(event_sample) {}

void PaperEvokedConfig::validate() const {
  if (!std::isfinite(fs) || fs <= 0.0) throw std::invalid_argument("evoked: fs " + format_number(fs) + " must be positive");
  if (!std::isfinite(start) || start < 0.0) {
    throw std::invalid_argument("evoked: start " + format_number(start) + " s must be >= 0");
  }
  if (!std::isfinite(window) || python_int(window, fs) < 1) {
    throw std::invalid_argument("evoked: window " + format_number(window) + " s holds no sample at " +
                                format_number(fs) + " Hz");
  }
  if (!std::isfinite(threshold)) throw std::invalid_argument("evoked: the trigger threshold must be finite");
}

std::vector<std::size_t> paper_trigger_samples(std::span<const double> trigger, const PaperEvokedConfig& config) {
  config.validate();
  std::vector<std::size_t> samples;
  for (std::size_t i = python_int(config.start, config.fs); i < trigger.size(); ++i) {
    if (trigger[i] > config.threshold) samples.push_back(i);
  }
  return samples;
}

PaperEvoked paper_evoked(std::span<const double> x, std::span<const double> trigger, const PaperEvokedConfig& config) {
  config.validate();
  if (x.size() != trigger.size()) {
    throw std::invalid_argument("evoked: signal of " + std::to_string(x.size()) + " samples but trigger of " +
                                std::to_string(trigger.size()));
  }
  const std::size_t width = python_int(config.window, config.fs);
  PaperEvoked out;
  out.times.resize(width);
  for (std::size_t i = 0; i < width; ++i) out.times[i] = static_cast<double>(i) / config.fs;
  out.average.assign(width, 0.0);
  for (const std::size_t event : paper_trigger_samples(trigger, config)) {
    if (event + width > x.size()) {
      if (!config.drop_incomplete) throw IncompleteEpoch(event, event + width, x.size());
      ++out.incomplete;
      continue;
    }
    for (std::size_t i = 0; i < width; ++i) {
      if (!std::isfinite(x[event + i])) {
        throw std::invalid_argument("evoked: sample " + std::to_string(event + i) + " is " +
                                    format_number(x[event + i]));
      }
      out.average[i] += x[event + i];
    }
    ++out.used;
  }
  for (double& v : out.average) v = out.used ? v / static_cast<double>(out.used) : std::nan("");
  return out;
}

double evoked_signal_power(std::span<const double> vep, double fs, double from, double to) {
  const std::size_t begin = python_int(from, fs), end = std::min(python_int(to, fs), vep.size());
  if (begin >= end) {
    throw std::invalid_argument("evoked: the signal window " + format_number(from) + " .. " + format_number(to) +
                                " s holds no sample of a " + std::to_string(vep.size()) + "-sample average");
  }
  std::vector<double> squared(vep.begin() + static_cast<std::ptrdiff_t>(begin),
                              vep.begin() + static_cast<std::ptrdiff_t>(end));
  for (double& v : squared) v *= v;
  return median(squared);
}

PaperSnr paper_snr(std::span<const double> x, std::span<const double> trigger, const PaperSnrConfig& config) {
  const double fs = config.evoked.fs;
  PaperSnr out;
  out.band_low = config.band_low;
  out.band_high = std::min(config.band_high, fs / 2);
  if (!(config.band_low >= 0.0) || !(out.band_low <= out.band_high)) {
    throw std::invalid_argument("the band " + format_number(config.band_low) + " .. " + format_number(config.band_high) +
                                " Hz is empty at fs " + format_number(fs) + " Hz (upper edge at most fs/2)");
  }
  out.evoked = paper_evoked(x, trigger, config.evoked);
  out.epochs = out.evoked.used;
  out.incomplete = out.evoked.incomplete;
  if (out.epochs == 0) {
    throw std::invalid_argument("no trigger sample above " + format_number(config.evoked.threshold) + " after " +
                                format_number(config.evoked.start) + " s" +
                                (out.incomplete ? " whose epoch fits in the data" : ""));
  }
  out.signal_power = evoked_signal_power(out.evoked.average, fs, config.signal_from, config.signal_to);

  const auto skip = std::min(x.size(), python_int(config.evoked.start, fs));
  const auto tail = x.subspan(skip);
  const auto nperseg = python_int(1.0, fs);
  if (tail.size() < nperseg) {
    throw std::invalid_argument("the data after " + format_number(config.evoked.start) +
                                " s are shorter than the one-second Welch segment");
  }
  Welch welch({.fs = fs, .nperseg = nperseg, .scaling = SpectrumScaling::spectrum});
  out.noise_power = band_power(welch.estimate(tail), out.band_low, out.band_high);
  out.snr_db = 10.0 * std::log10(out.signal_power / out.noise_power);
  return out;
}

}  // namespace dnfkit::dsp
