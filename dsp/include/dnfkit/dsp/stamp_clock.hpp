#pragma once
// The timestamps of a regular stream checked against its sample clock.
// A regular stream's stamps follow its rate: stamp(n) = t0 +
// n / fs plus jitter (frames stamped on arrival share their chunk's time)
// and a slow drift between the amplifier's clock and the host's. The clock
// is that line, its offset tracked from the stamps that fit it (an
// exponentially weighted mean of their residuals over `time_constant_s`,
// a plain mean over the first ones), so that:
//
//  - a stamp further than `tolerance_s` from the line, or non-finite, is an
//    outlier: it is replaced by the line's value and counted, and moves
//    nothing (one stamp of +1e6 s, +inf or 10 s back affects that sample
//    only);
//  - outliers that agree among themselves (within the tolerance) for
//    `reanchor_s` are the source's clock stepping (an amplifier restarted,
//    or a first stamp that was itself off): the line re-anchors to them,
//    counted, and jumps once by the step;
//  - dejittered stamps (`fitted`) lie on the line, within the tracking lag
//    of the drift (drift x time constant: 1 ms at 100 ppm and 10 s), the
//    online form of the robust line fit LSL users run offline.
//
// No allocation, O(1) a sample.

#include <cstdint>

namespace dnfkit::dsp {

class StampClock {
 public:
  struct Config {
    double fs = 0;               ///< the stream's nominal rate, Hz
    double tolerance_s = 0.25;   ///< farther from the line: an outlier
    double time_constant_s = 10;  ///< the offset fit's memory
    double reanchor_s = 2;       ///< agreeing outliers this long: the source's clock stepped
  };
  struct Stamp {
    double fitted = 0;   ///< the line at the sample (dejittered)
    double checked = 0;  ///< the given stamp, or `fitted` where it was replaced
    bool replaced = false;
    bool reanchored = false;  ///< this stamp re-anchored the line (fitted jumped to it)
  };

  /// Throws std::invalid_argument unless fs > 0 and the times are > 0
  /// with tolerance_s < time_constant_s (which keeps `fitted` monotonic).
  explicit StampClock(Config config);

  /// Stamp of sample `sample` (the stream's counter, increasing; gaps
  /// allowed) given `given` (any value). The first finite stamp anchors.
  Stamp stamp(std::uint64_t sample, double given);
  /// The line at `sample`; NaN before anything anchored it.
  [[nodiscard]] double fitted(std::uint64_t sample) const;
  [[nodiscard]] bool anchored() const noexcept { return anchored_; }
  [[nodiscard]] std::uint64_t replaced() const noexcept { return replaced_; }
  [[nodiscard]] std::uint64_t reanchored() const noexcept { return reanchored_; }

 private:
  Config config_;
  bool anchored_ = false;
  std::uint64_t anchor_sample_ = 0;
  double base_ = 0;  // the line at anchor_sample_
  double fit_weight_ = 0;  // stamps fitted so far, saturating at fs x time constant
  std::uint64_t replaced_ = 0, reanchored_ = 0;
  // The run of outliers that agree: its first sample and residual.
  bool in_run_ = false;
  std::uint64_t run_first_ = 0;
  double run_residual_ = 0;
};

}  // namespace dnfkit::dsp
