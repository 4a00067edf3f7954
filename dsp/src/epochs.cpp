#include "dnfkit/dsp/epochs.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

#include "dnfkit/dsp/format.hpp"

namespace dnfkit::dsp {
namespace {

// Python's round(): halves go to the even neighbour (the default FE_TONEAREST).
std::int64_t round_half_even(double v) { return static_cast<std::int64_t>(std::nearbyint(v)); }

}  // namespace

void EpochConfig::validate() const {
  if (!std::isfinite(fs) || fs <= 0.0) {
    throw std::invalid_argument("epochs: fs " + format_number(fs) + " must be positive and finite");
  }
  if (!std::isfinite(tmin) || !std::isfinite(tmax) || tmin > tmax) {
    throw std::invalid_argument("epochs: tmin " + format_number(tmin) + " s and tmax " +
                                format_number(tmax) + " s must be finite with tmin <= tmax");
  }
  if (baseline) {
    const double start = baseline->start.value_or(tmin), end = baseline->end.value_or(tmax);
    if (!std::isfinite(start) || !std::isfinite(end) || start > end || start < tmin || end > tmax) {
      throw std::invalid_argument("epochs: baseline " + format_number(start) + " .. " +
                                  format_number(end) + " s must lie within tmin " +
                                  format_number(tmin) + " .. tmax " + format_number(tmax) + " s");
    }
  }
  if (reject_peak_to_peak && !(*reject_peak_to_peak > 0.0)) {
    throw std::invalid_argument("epochs: peak-to-peak rejection threshold " +
                                format_number(*reject_peak_to_peak) + " must be positive");
  }
}

EventAverage average_epochs(std::span<const std::span<const double>> channels,
                            std::span<const std::int64_t> events, const EpochConfig& config) {
  config.validate();
  if (channels.empty()) throw std::invalid_argument("epochs: no channels given");
  const std::size_t length = channels.front().size();
  for (std::size_t c = 1; c < channels.size(); ++c) {
    if (channels[c].size() != length) {
      throw std::invalid_argument("epochs: channel " + std::to_string(c) + " has " +
                                  std::to_string(channels[c].size()) + " samples, channel 0 has " +
                                  std::to_string(length));
    }
  }

  const std::int64_t first = round_half_even(config.tmin * config.fs);
  const std::int64_t last = round_half_even(config.tmax * config.fs);
  const auto width = static_cast<std::size_t>(last - first + 1);

  EventAverage out;
  out.times.resize(width);
  for (std::size_t i = 0; i < width; ++i) {
    out.times[i] = static_cast<double>(first + static_cast<std::int64_t>(i)) / config.fs;
  }
  // Baseline samples: times >= start and times <= end (MNE's rescale).
  std::size_t base_begin = 0, base_end = width;
  if (config.baseline) {
    if (config.baseline->start) {
      while (base_begin < width && out.times[base_begin] < *config.baseline->start) ++base_begin;
    }
    if (config.baseline->end) {
      while (base_end > 0 && out.times[base_end - 1] > *config.baseline->end) --base_end;
    }
    if (base_begin >= base_end) {
      throw std::invalid_argument("epochs: the baseline interval holds no sample");
    }
  }

  std::vector<std::vector<double>> sum(channels.size(), std::vector<double>(width, 0.0));
  std::vector<double> epoch(width);
  std::vector<std::vector<double>> kept(channels.size(), std::vector<double>(width));
  for (const std::int64_t event : events) {
    const std::int64_t begin = event + first;
    if (begin < 0 || event + last >= static_cast<std::int64_t>(length)) {
      ++out.out_of_range;
      continue;
    }
    bool finite = true, rejected = false;
    for (std::size_t c = 0; c < channels.size() && finite; ++c) {
      const double* x = channels[c].data() + begin;
      auto& e = kept[c];
      for (std::size_t i = 0; i < width; ++i) {
        e[i] = x[i];
        finite = finite && std::isfinite(x[i]);
      }
      if (!finite) break;
      if (config.baseline) {
        double mean = 0.0;
        for (std::size_t i = base_begin; i < base_end; ++i) mean += e[i];
        mean /= static_cast<double>(base_end - base_begin);
        for (auto& v : e) v -= mean;
      }
      if (config.reject_peak_to_peak) {
        const auto [lo, hi] = std::minmax_element(e.begin(), e.end());
        rejected = rejected || (*hi - *lo > *config.reject_peak_to_peak);
      }
    }
    if (!finite) {
      ++out.nonfinite;
      continue;
    }
    if (rejected) {
      ++out.rejected;
      continue;
    }
    ++out.used;
    for (std::size_t c = 0; c < channels.size(); ++c) {
      for (std::size_t i = 0; i < width; ++i) sum[c][i] += kept[c][i];
    }
  }

  const double n = out.used == 0 ? std::numeric_limits<double>::quiet_NaN()
                                 : static_cast<double>(out.used);
  for (auto& channel : sum) {
    for (auto& v : channel) v /= n;
  }
  out.average = std::move(sum);
  return out;
}

}  // namespace dnfkit::dsp
