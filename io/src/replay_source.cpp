#include "dnfkit/io/replay_source.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <stdexcept>
#include <string>
#include <thread>

#include "dnfkit/io/live_recorder.hpp"

namespace dnfkit::io {

ReplaySource::ReplaySource(const ReplayConfig& config)
    : config_(config), recording_(read_recording(config.file, {.stream = config.stream})) {
  // The header's rate, else the configuration's, else a text table's time
  // column's (as the analysis commands take --fs). The configuration's
  // mistakes are invalid_argument, the file's runtime_error.
  fs_ = recording_.fs > 0 ? recording_.fs : config_.fs.value_or(recording_.time_column_fs.value_or(0.0));
  if (!(fs_ > 0)) {
    throw std::invalid_argument(recording_.time_column_problem.empty()
                                    ? config_.file.string() + " does not give its sampling rate: set fs"
                                    : recording_.time_column_problem + ": set fs");
  }
  if (config_.fs && recording_.fs > 0 && std::abs(*config_.fs - recording_.fs) > 1e-9) {
    char text[160];
    std::snprintf(text, sizeof text, "fs = %g Hz contradicts the rate of the file, %g Hz (leave fs out, or set it to %g): ",
                  *config_.fs, recording_.fs, recording_.fs);
    throw std::invalid_argument(text + config_.file.string());
  }
  for (std::size_t c = 0; c < recording_.labels.size(); ++c) {
    double peak = 0;
    for (const double v : recording_.channels[c]) peak = std::isfinite(v) ? std::max(peak, std::abs(v)) : peak;
    // A count (no unit: a trigger, a digital input) is recorded exactly; a
    // text table's trigger column is one; the rest in the file's units.
    const auto unit = recording_.unit(c);
    const bool digital = unit.empty() || recording_.labels[c] == "trigger";
    channels_.push_back({recording_.labels[c], digital ? "" : std::string(unit), peak > 0 ? peak : 1.0});
  }
  if (recording_.samples() == 0) throw std::runtime_error(config_.file.string() + ": no samples");
  find_gaps();
}

void ReplaySource::find_gaps() {
  const std::size_t n = recording_.samples();
  std::vector<Gap> found;
  for (const auto& e : recording_.events) {
    if (const auto note = parse_gap_annotation(e.text); note && note->count > 0 && e.sample < n) {
      found.push_back({e.sample, std::min<std::size_t>(static_cast<std::size_t>(note->count), n - e.sample)});
    }
  }
  const auto lost = [&](std::size_t i) {
    bool any = false;
    for (std::size_t c = 0; c < channels_.size(); ++c) {
      if (channels_[c].unit.empty()) continue;  // a trigger
      if (std::isfinite(recording_.channels[c][i])) return false;
      any = true;
    }
    return any;
  };
  for (std::size_t i = 0; i < n;) {
    if (!lost(i)) {
      ++i;
      continue;
    }
    std::size_t end = i + 1;
    while (end < n && lost(end)) ++end;
    found.push_back({i, end - i});
    i = end;
  }
  // One gap where an annotated gap's rows are also non-finite.
  std::sort(found.begin(), found.end(), [](const Gap& a, const Gap& b) { return a.first < b.first; });
  for (const auto& g : found) {
    if (!gaps_.empty() && g.first <= gaps_.back().first + gaps_.back().count) {
      gaps_.back().count = std::max(gaps_.back().count, g.first + g.count - gaps_.back().first);
    } else {
      gaps_.push_back(g);
    }
  }
}

void ReplaySource::run(SourceListener& listener, std::stop_token stop) {
  using Clock = std::chrono::steady_clock;
  std::vector<double> values(channels_.size());
  const auto start = Clock::now();
  if (config_.real_time) {
    // Frame k is due at start + k / fs: with this origin (CLOCK_MONOTONIC on
    // Linux) a client can measure the latency the daemon adds to every frame.
    listener.on_status("replay: real-time schedule from steady clock " +
                       std::to_string(std::chrono::duration_cast<std::chrono::nanoseconds>(start.time_since_epoch()).count()) +
                       " ns");
  }
  const std::size_t n = recording_.samples();
  std::size_t next_gap = 0;
  for (std::uint64_t sample = 0; !stop.stop_requested(); ++sample) {
    const std::size_t i = static_cast<std::size_t>(sample % n);
    if (sample >= n && !config_.loop) break;
    if (i == 0) next_gap = 0;
    if (next_gap < gaps_.size() && gaps_[next_gap].first == i) {
      // Told when the first sample after it is due, as a live source tells it.
      const auto count = std::min<std::size_t>(gaps_[next_gap].count, n - i);
      ++next_gap;
      if (config_.real_time) {
        std::this_thread::sleep_until(start + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(
                                                  static_cast<double>(sample + count) / fs_)));
      }
      counters_.lost += count;
      listener.on_gap({sample, count, "replayed gap"});
      sample += count - 1;
      continue;
    }
    if (config_.real_time) {
      std::this_thread::sleep_until(start + std::chrono::duration_cast<Clock::duration>(
                                                std::chrono::duration<double>(static_cast<double>(sample) / fs_)));
    }
    for (std::size_t c = 0; c < values.size(); ++c) values[c] = recording_.channels[c][i];
    listener.on_frame({sample, Clock::now(), values});
    ++counters_.received;
  }
}

}  // namespace dnfkit::io
