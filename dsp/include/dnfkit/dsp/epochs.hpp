#pragma once
// Event-locked averaging with MNE-Python's Epochs conventions: the window is
// round(tmin*fs) .. round(tmax*fs) samples around each event, both ends
// included (Python's round: ties to even); optional baseline correction and
// peak-to-peak rejection; the average is the mean of the kept epochs.

#include <cstddef>
#include <cstdint>
#include <optional>
#include <span>
#include <vector>

namespace dnfkit::dsp {

struct Baseline {
  std::optional<double> start;  ///< seconds; nullopt = start of the epoch
  std::optional<double> end;    ///< seconds; nullopt = end of the epoch
};

struct EpochConfig {
  double fs = 1.0;
  double tmin = -0.2;
  double tmax = 0.5;
  std::optional<Baseline> baseline;  ///< nullopt = no baseline correction
  /// An epoch is rejected when any channel's peak-to-peak exceeds this.
  std::optional<double> reject_peak_to_peak;

  void validate() const;
};

struct EventAverage {
  std::vector<double> times;                 ///< seconds relative to the event
  std::vector<std::vector<double>> average;  ///< [channel][sample]
  std::size_t used = 0;
  std::size_t rejected = 0;      ///< peak-to-peak over the threshold
  std::size_t out_of_range = 0;  ///< window not inside the data
  std::size_t nonfinite = 0;     ///< window holds a NaN or infinity
};

/// channels: one span per channel, all of the same length. events: sample
/// indices into them. With no epoch kept, `average` holds NaN.
EventAverage average_epochs(std::span<const std::span<const double>> channels,
                            std::span<const std::int64_t> events, const EpochConfig& config);

}  // namespace dnfkit::dsp
