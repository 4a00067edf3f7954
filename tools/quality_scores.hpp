#pragma once
// The quality benchmark's scores, shared by its tables (quality.cpp) and its
// families (quality_families.cpp): the chain run over a case, and the
// signal-aware scores (against the truth, in the EEG band).

#include <cstddef>
#include <span>
#include <string_view>
#include <string>
#include <vector>

#include "dnfkit/dnf/noise_canceller.hpp"
#include "dnfkit/pipeline/chain.hpp"

namespace dnfkit::tools {

/// One scored output and the name the tables print.
struct ScoredOutput {
  std::string_view column;
  std::string title;
  bool learns = false;  ///< a learning baseline: the DNF is judged against the best of them
};
/// The outputs scored: the input, the DNF, then every registered baseline's
/// columns (dnf::baseline_types()), the learning ones first, each group in
/// the registry's order.
const std::vector<ScoredOutput>& scored_outputs();
/// The index of the DNF among them (the input's is 0).
inline constexpr std::size_t kDnfOutput = 1;
struct Outputs {
  std::vector<std::vector<double>> column;  ///< as scored_outputs()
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

/// Runs the chain with every registered baseline on (the linear baselines
/// every score is compared with).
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
