#pragma once
// The cleaning chain as tools use it on whole recordings: built from a
// ChainConfig (either arithmetic of the net), run over a recording into the
// chain's columns (dnf::NoiseCanceller::columns), saved and loaded whole.
//
// A saved chain is a TOML file: [chain] (format, fs), the complete [dnf],
// [prefilter] and [baselines] sections, and [state] with the trained DNF (its
// own text format, dnf/README.md) and the LMS and NLMS weights. Loading it
// restores settings and weights together, so that nothing can be sized for
// other settings; the pre-filters and delay lines start from rest, since a
// loaded chain starts on a new recording.

#include <cstddef>
#include <filesystem>
#include <functional>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <variant>
#include <vector>

#include "dnfkit/dnf/noise_canceller.hpp"
#include "dnfkit/dsp/trigger_onsets.hpp"
#include "dnfkit/io/recording.hpp"
#include "dnfkit/pipeline/chain_settings.hpp"

namespace dnfkit::pipeline {

/// The label of the first column of a cleaned recording: seconds from its
/// first output sample (index / fs), from which readers infer the rate.
inline constexpr std::string_view time_label = "time";

/// A gap of a live link in a recording (rows first .. first + count - 1),
/// as dnfkitd annotated it: bridged, or followed by a restart of the chains.
struct LinkGap {
  std::size_t first = 0, count = 0;
  bool bridged = false;
};

struct CleanedRecording {
  /// Columns "time" and then the chain's computed columns (every one aligned
  /// with the DNF output); events at the trigger's rising edges.
  io::Recording output;
  std::vector<double> distance_times;          ///< s, 10 per second
  std::vector<std::vector<double>> distances;  ///< [layer][time]
  /// nonfinite: non-finite samples so far (over every call), the instants
  /// bridged (a non-finite signal or reference) and any the chain met.
  std::size_t delay = 0, divergences = 0, nonfinite = 0;
  /// The runs of this call's instants where the signal or a reference was
  /// non-finite (rows from this call's first), each bridged as dnfkitd
  /// bridges a short gap of its link: the last finite inputs held, learning
  /// frozen, so that the pre-filters and the net go on from their state.
  std::vector<LinkGap> nonfinite_gaps;
  /// The net's part of the DNF's remover (before the guard): RMS of the
  /// net's output over RMS of the whole remover (the rest is the linear
  /// stage's), over this run; 0 unless weight distances are sampled.
  double net_share = 0;
  /// The same for the Wiener stage's part (DnfConfig::wiener_rate).
  double wiener_share = 0;
  /// The do-no-harm guard after the run (none without a pre-filter).
  std::optional<dnf::SignalGuard> guard;
};

using ProgressCallback = std::function<void(std::size_t done, std::size_t total)>;

/// The gaps noted in a recording's annotations (io::parse_gap_annotation), in order.
std::vector<LinkGap> link_gaps(const io::Recording& recording);
/// Whether an annotation is the daemon's (io::is_recorder_note), not an event.
bool is_link_note(std::string_view annotation);

class Chain {
 public:
  explicit Chain(const ChainConfig& config);
  /// The chain saved in `file`, settings and weights (throws naming the file).
  static Chain load(const std::filesystem::path& file);

  /// Runs over inputs of equal length; the chain keeps its state, so a
  /// second call continues where the first ended: its time column and the
  /// weight-distance samples go on from the samples already run, so that a
  /// recording run in chunks gives the numbers of one call (rows, events
  /// and gaps count from this call's first sample; a trigger pulse across
  /// two calls is one event, in the call where it rises). Rows in `gaps` are
  /// bridged, or restart the chain and come out NaN, as dnfkitd did live.
  /// Any other instant where the signal or a reference is non-finite is
  /// bridged too (CleanedRecording::nonfinite_gaps); before the first finite
  /// instant the held inputs are the pre-filters' rest, zero.
  CleanedRecording run(std::span<const double> signal, std::span<const double> reference,
                       std::span<const double> trigger, const ProgressCallback& progress = {},
                       std::span<const LinkGap> gaps = {});
  /// The same with the chain's K references.
  CleanedRecording run(std::span<const double> signal, std::span<const std::span<const double>> references,
                       std::span<const double> trigger, const ProgressCallback& progress = {},
                       std::span<const LinkGap> gaps = {});
  /// Writes the whole chain atomically.
  void save(const std::filesystem::path& file) const;
  /// The tables save() writes for a running chain: the chain sections,
  /// [chain] (format, fs, references) and [state] (the trained DNF, each
  /// baseline's state); files of several chains hold one per channel.
  [[nodiscard]] static toml::table tables_of(const dnf::NoiseCanceller& chain);
  /// The chain saved in `root` (under `where`, "channel[3]." say, for a
  /// file of several): its [chain], chain sections and [state].
  static Chain from_tables(const toml::table& root, const TomlReader& reader, std::string_view where);
  /// Whether run() samples the per-layer weight distances (10 a second).
  void sample_weight_distances(bool on) noexcept { weight_distances_ = on; }

  [[nodiscard]] const ChainConfig& config() const noexcept { return config_; }
  [[nodiscard]] std::size_t delay() const noexcept { return config_.canceller.dnf.delay(); }
  /// Samples run so far (over every call).
  [[nodiscard]] std::size_t samples() const noexcept { return samples_; }
  [[nodiscard]] const dnf::NoiseCanceller& canceller() const noexcept { return chain_; }
  [[nodiscard]] dnf::NoiseCanceller& canceller() noexcept { return chain_; }

 private:
  ChainConfig config_;
  std::size_t samples_ = 0;
  std::size_t bridged_ = 0;    ///< non-finite instants bridged so far
  dsp::TriggerOnsets trigger_onsets_;  ///< the delayed trigger's events, across calls
  bool weight_distances_ = true;
  dnf::NoiseCanceller chain_;
};

/// A fresh chain with `config` over a whole recording.
CleanedRecording clean(const ChainConfig& config, std::span<const double> signal, std::span<const double> reference,
                       std::span<const double> trigger);

/// The column of a cleaned recording (throws if absent).
const std::vector<double>& column(const io::Recording& output, std::string_view label);
/// These labels as strings, in order.
std::vector<std::string> labels_of(std::span<const std::string_view> columns);

}  // namespace dnfkit::pipeline
