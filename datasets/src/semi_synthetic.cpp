#include "dnfkit/datasets/semi_synthetic.hpp"

#include <cmath>
#include <stdexcept>
#include <string>

#include "dnfkit/datasets/simulator.hpp"
#include "dnfkit/dsp/format.hpp"
#include "random.hpp"

namespace dnfkit::datasets {

void SemiSyntheticConfig::validate() const {
  using dsp::format_number;
  if (!(fs > 0) || !std::isfinite(fs)) throw std::invalid_argument("semi-synthetic: fs " + format_number(fs) + " must be positive");
  if (!std::isfinite(alpha)) throw std::invalid_argument("semi-synthetic: alpha must be finite");
  if (!std::isfinite(peak)) throw std::invalid_argument("semi-synthetic: the peak must be finite");
  if (!(min_interval >= 1.0) || !(max_interval >= min_interval) || !std::isfinite(max_interval)) {
    throw std::invalid_argument("semi-synthetic: intervals " + format_number(min_interval) + " .. " +
                                format_number(max_interval) + " s must satisfy 1 <= min <= max");
  }
  if (!(first_onset >= 0.0)) throw std::invalid_argument("semi-synthetic: first onset must be >= 0");
}

SemiSyntheticRecording add_evoked_potentials(std::span<const double> inner, std::span<const double> outer,
                                             const SemiSyntheticConfig& config) {
  config.validate();
  if (inner.size() != outer.size()) {
    throw std::invalid_argument("semi-synthetic: inner has " + std::to_string(inner.size()) + " samples, outer " +
                                std::to_string(outer.size()));
  }
  const std::size_t n = inner.size();
  SemiSyntheticRecording r;
  r.inner.assign(inner.begin(), inner.end());
  r.outer.assign(outer.begin(), outer.end());
  r.trigger.assign(n, 0.0);
  r.evoked.assign(n, 0.0);
  const auto waveform = p300_waveform(config.fs, config.peak);
  const double seconds = static_cast<double>(n) / config.fs;
  detail::Gaussian random(config.seed);
  for (double t = config.first_onset + random.uniform(config.min_interval, config.max_interval); t < seconds - 1.0;
       t += random.uniform(config.min_interval, config.max_interval)) {
    const auto at = static_cast<std::size_t>(t * config.fs);
    r.onsets.push_back(at);
    r.trigger[at] = 1.0;
    for (std::size_t i = 0; i < waveform.size() && at + i < n; ++i) r.evoked[at + i] += waveform[i];
  }
  for (std::size_t i = 0; i < n; ++i) {
    r.inner[i] += r.evoked[i];
    r.outer[i] += config.alpha * r.evoked[i];
  }
  return r;
}

}  // namespace dnfkit::datasets
