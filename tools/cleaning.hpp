#pragma once
// One run of the cleaning chain over a whole recording, as `dnfkit clean`
// writes it and the report and benchmarks use it: every output column of
// the chain, and the DNF's per-layer weight distances over time.

#include <cstddef>
#include <functional>
#include <span>
#include <string>
#include <vector>

#include "dnfkit/dnf/noise_canceller.hpp"
#include "dnfkit/io/recording.hpp"

namespace dnfkit::tools {

struct CleanedRecording {
  /// Columns time, signal, dnf, remover, lms, nlms, laplace, trigger,
  /// reference (every one aligned with the DNF output); events at the
  /// trigger's rising edges.
  io::Recording output;
  std::vector<double> distance_times;               ///< s, 10 per second
  std::vector<std::vector<double>> distances;       ///< [layer][time]
  std::size_t delay = 0, divergences = 0, nonfinite = 0;
};

using ProgressCallback = std::function<void(std::size_t done, std::size_t total)>;

/// Runs `chain` (fresh or loaded) over the inputs, which must be of equal
/// length.
template <class T>
CleanedRecording run_canceller(dnf::BasicNoiseCanceller<T>& chain, double fs, std::span<const double> signal,
                               std::span<const double> reference, std::span<const double> trigger,
                               const ProgressCallback& progress = {});

/// A fresh double-precision chain with `config`.
CleanedRecording clean(const dnf::CancellerConfig& config, std::span<const double> signal,
                       std::span<const double> reference, std::span<const double> trigger);

/// The column of `output` with this label (throws if absent).
const std::vector<double>& column(const io::Recording& output, const std::string& label);

}  // namespace dnfkit::tools
