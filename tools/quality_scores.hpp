#pragma once
// The quality benchmark's scores, shared by its tables (quality.cpp) and its
// families (quality_families.cpp): the chain run over a case, and the
// signal-aware scores (against the truth, in the EEG band).

#include <cstddef>
#include <span>
#include <string>
#include <vector>

#include "dnfkit/dnf/noise_canceller.hpp"
#include "dnfkit/pipeline/chain.hpp"

namespace dnfkit::tools {

// The outputs scored, with the names the tables print.
inline constexpr std::pair<std::string_view, const char*> kScored[] = {
    {dnf::signal_column, "inner"}, {dnf::dnf_column, "DNF"}, {std::string_view("lms"), "LMS"},
    {std::string_view("nlms"), "NLMS"}, {std::string_view("regression"), "regression"},
    {std::string_view("laplace"), "Laplace"}};
inline constexpr std::size_t kOutputs = std::size(kScored);

struct Outputs {
  std::vector<double> column[kOutputs];
  std::size_t divergences = 0;
  /// The chain's do-no-harm verdict over the run (false without a monitor).
  bool warned = false;
  /// Learning diagnostics: each layer's weight distance from its initial
  /// weights at the end, and the net's share of the DNF's remover (RMS of
  /// the net's part over the whole remover's, after the warm-up).
  std::vector<double> layer_distance;
  double net_share = 0, wiener_share = 0;  ///< the Wiener stage's share, likewise
  /// The chain's `reference` column (the first reference through its
  /// pre-filter, delayed by D), for the truth-aware ceiling.
  std::vector<double> reference;
};

/// Runs the chain with the regression baseline on (it is one of the linear
/// baselines every score is compared with).
Outputs run_chain(const pipeline::ChainConfig& config, const std::vector<double>& signal,
                  const std::vector<double>& reference);

/// The signal-aware score: output and truth (already through the
/// pre-filter and delay) band-passed 1-40 Hz (2nd-order Butterworth, zero
/// phase) over the whole recording, then from `from` on: SI-SNR in dB and
/// the least-squares gain of the output on the truth (1 = all the signal
/// kept). NaN where the output is not finite.
struct InBand {
  double si_snr_db = 0, gain = 0;
};
InBand in_band(std::span<const double> output, std::span<const double> truth, double fs, std::size_t from);

/// The truth-aware linear ceiling (the benchmark notes: "the best causal
/// filter fitted with the truth"): an FIR of the DNF's own window of the
/// reference (`taps` samples ending `delay` samples after the output instant,
/// as the DNF sees them) that best predicts the part of the inner channel that
/// is not the truth, fitted in 1-40 Hz by least squares on each 10 s block and
/// applied to the next one, as an adaptive filter with that memory would be
/// (the first block is left as it is). Its output is scored as in_band(). No
/// canceller without the truth can know this filter; a linear canceller that
/// reaches it has nothing left to gain on a linear noise path.
InBand linear_ceiling(std::span<const double> signal, std::span<const double> reference, std::span<const double> truth,
                      std::size_t taps, std::size_t delay, double fs, std::size_t from);

/// Scored on the last 60 s (or the second half if shorter): after learning.
std::size_t scored_from(std::size_t n, double fs);

}  // namespace dnfkit::tools
