#pragma once
// The paper's processing chain for one signal channel: pre-filters, the DNF
// with its do-no-harm guard, and the baselines (canceller.hpp: LMS, NLMS,
// Laplace, regression) on the same delay, so that every output column lines
// up with the DNF output. With K references:
//
//   signal      -> 0.5 Hz high-pass -> mains band-stop -> s
//   reference k -> 40 Hz high-pass  -> mains band-stop -> r_k
//   dnf     = s[n-D] - a * DNF remover(r_1 .. r_K [n .. n-N+1])   (a: the guard)
//   lms, nlms, laplace, regression: each baseline's own output of s and r
//   trigger = trigger[n-D], reference = r_1[n-D]
// with D the DNF's signal delay. Columns, in order: signal, dnf, remover,
// the baselines computed (in the registry's order), trigger, reference.

#include <array>
#include <cstddef>
#include <memory>
#include <optional>
#include <span>
#include <string_view>
#include <istream>
#include <ostream>
#include <string>
#include <variant>
#include <vector>

#include "dnfkit/dnf/canceller.hpp"
#include "dnfkit/dnf/deep_neuronal_filter.hpp"
#include "dnfkit/dnf/signal_guard.hpp"
#include "dnfkit/dnf/worker_pool.hpp"
#include "dnfkit/dsp/biquad.hpp"
#include "dnfkit/dsp/delay_line.hpp"
#include "dnfkit/dsp/lms.hpp"
#include "dnfkit/dsp/running_power.hpp"

namespace dnfkit::dnf {

struct PrefilterConfig {
  bool enabled = true;
  int order = 2;                     ///< Butterworth order of each filter
  double signal_highpass = 0.5;      ///< Hz
  /// Hz. The paper uses 5. Wherever the reference carries a trace of the
  /// signal (ECG in an EMG lead, EEG in the ring), the canceller's minimum
  /// output power is reached by cancelling the signal through that trace;
  /// EEG and the ECG's QRS lie mostly below 40 Hz and muscle noise mostly
  /// above, so 40 keeps the trace out (ECG recording 3: -8.3 dB at 20 Hz,
  /// +0.3 dB at 40 Hz; docs/design/signal-preservation.md).
  double reference_highpass = 40.0;
  double mains = 50.0;               ///< Hz; 0 = no band-stop
  double mains_width = 2.5;          ///< Hz, the width of the band-stop

  bool operator==(const PrefilterConfig&) const = default;
  /// Samples until the pre-filters' start-up transient has died out: three
  /// time constants of the slowest high-pass (3 fs / f), 0 when off.
  [[nodiscard]] std::size_t settling_samples(double fs) const;
  /// Whether the mains band-stop (mains +- mains_width / 2) lies within (0, fs/2).
  [[nodiscard]] bool mains_band_fits(double fs) const noexcept {
    return mains - mains_width / 2 > 0.0 && mains + mains_width / 2 < fs / 2;
  }
};

/// Baseline settings that turn every registered baseline off, or on only
/// for the names given (`--baselines lms,laplace`); throws
/// std::invalid_argument for an unknown name.
CancellerSettings no_baselines();
CancellerSettings only_baselines(std::span<const std::string_view> names);

struct CancellerConfig {
  double fs = 250.0;
  PrefilterConfig prefilter;
  DnfConfig dnf;  ///< dnf.references is the chain's K
  /// The do-no-harm guard and monitor on the DNF output (signal_guard.hpp);
  /// it needs the pre-filter's reference high-pass.
  GuardConfig guard;
  /// The baselines' settings by dotted key (canceller.hpp); each registered
  /// baseline whose enabled key is true (by default: LMS, NLMS, Laplace) runs.
  CancellerSettings baselines;

  /// Equal when they make the same chain: a baseline setting not given
  /// equals its default.
  bool operator==(const CancellerConfig& other) const;
  void validate() const;
  /// Defaults from the sampling rate: taps = fs / 5 (the paper), delay
  /// taps / 2, the default warm-up, running RMS over 10 s, adaptation mode
  /// control with exponent 3 over 1 s windows.
  static CancellerConfig defaults_for(double fs);
  /// Learning starts once the pre-filters have settled and the delay line
  /// holds filtered samples only: settling_samples(fs) + taps.
  [[nodiscard]] std::size_t default_warmup() const;
  /// What the baselines are sized and timed by.
  [[nodiscard]] ChainShape shape() const;
  /// The baselines this chain computes, in column order.
  [[nodiscard]] std::vector<const CancellerType*> active_baselines() const;
  /// Every column the chain gives, in order.
  [[nodiscard]] std::vector<std::string> columns() const;
};

/// The sections of one pre-filter: high-pass at `highpass` Hz, then the
/// mains band-stop. Empty when pre-filtering is off.
std::vector<dsp::SecondOrderSection> prefilter_sections(const PrefilterConfig& p, double fs, double highpass);

/// A known clean signal as the chain's outputs carry it: through the signal
/// pre-filter and delayed by D, for scoring outputs against ground truth.
std::vector<double> clean_as_output(std::span<const double> clean, const CancellerConfig& config);

/// The columns every chain gives, whatever its baselines.
inline constexpr std::string_view signal_column = "signal", dnf_column = "dnf", remover_column = "remover",
                                  trigger_column = "trigger", reference_column = "reference";
/// What `dnfkit report`, `snr` and the P300 benchmark compare, in this
/// order: the input, the DNF and the columns of every reported baseline
/// (CancellerType::reported), in the registry's order.
const std::vector<std::string_view>& compared_columns();
/// How the analyses name a column: "inner", "DNF", a baseline's title;
/// another column as it is.
std::string_view column_title(std::string_view column);

/// A DNF in double or in float (its net's arithmetic), behind one type: the
/// chain's, and Python's DeepNeuronalFilter.
class PrecisionAwareDnf {
  template <class F>
  auto visit(F&& f) const noexcept {
    return std::visit(std::forward<F>(f), f_);
  }

 public:
  PrecisionAwareDnf(const DnfConfig& config, bool single_precision);
  /// A filter as saved by save(), in the arithmetic given.
  static PrecisionAwareDnf load(std::istream& in, bool single_precision);

  double filter(double signal, std::span<const double> references, bool learn) {
    return std::visit([&](auto& f) { return f.filter(signal, references, learn); }, f_);
  }
  [[nodiscard]] bool single_precision() const noexcept { return f_.index() == 1; }
  void archive(dsp::StateArchive& a) {
    std::visit([&](auto& f) { f.archive(a); }, f_);
  }
  [[nodiscard]] double remover() const noexcept { return visit([](const auto& f) { return f.remover(); }); }
  [[nodiscard]] double net_remover() const noexcept { return visit([](const auto& f) { return f.net_remover(); }); }
  [[nodiscard]] double wiener_remover() const noexcept { return visit([](const auto& f) { return f.wiener_remover(); }); }
  [[nodiscard]] double delayed_signal() const noexcept { return visit([](const auto& f) { return f.delayed_signal(); }); }
  [[nodiscard]] double error() const noexcept { return visit([](const auto& f) { return f.error(); }); }
  [[nodiscard]] std::size_t delay() const noexcept { return visit([](const auto& f) { return f.delay(); }); }
  [[nodiscard]] std::size_t samples() const noexcept { return visit([](const auto& f) { return f.samples(); }); }
  [[nodiscard]] std::size_t divergence_events() const noexcept {
    return visit([](const auto& f) { return f.divergence_events(); });
  }
  [[nodiscard]] std::size_t nonfinite_events() const noexcept {
    return visit([](const auto& f) { return f.nonfinite_events(); });
  }
  [[nodiscard]] const DnfConfig& config() const noexcept {
    return std::visit([](const auto& f) -> const DnfConfig& { return f.config(); }, f_);
  }
  [[nodiscard]] std::size_t layers() const noexcept { return visit([](const auto& f) { return f.network().size(); }); }
  [[nodiscard]] double weight_distance(std::size_t layer) const {
    return std::visit([&](const auto& f) { return static_cast<double>(f.network().weight_distance(layer)); }, f_);
  }
  /// The net's weights (its multiply-adds a sample, about).
  [[nodiscard]] std::size_t connections() const noexcept {
    return visit([](const auto& f) { return f.network().connections(); });
  }
  [[nodiscard]] double adaptation_weight() const noexcept { return visit([](const auto& f) { return f.adaptation_weight(); }); }
  void restart() {
    std::visit([](auto& f) { f.restart(); }, f_);
  }
  void save(std::ostream& out) const {
    std::visit([&](const auto& f) { f.save(out); }, f_);
  }
  /// The typed filter, for what needs its arithmetic (kernel tests, the net's layers).
  [[nodiscard]] const std::variant<DeepNeuronalFilter, DeepNeuronalFilterFloat>& typed() const noexcept { return f_; }
  [[nodiscard]] std::variant<DeepNeuronalFilter, DeepNeuronalFilterFloat>& typed() noexcept { return f_; }

 private:
  explicit PrecisionAwareDnf(std::variant<DeepNeuronalFilter, DeepNeuronalFilterFloat> f) : f_(std::move(f)) {}
  std::variant<DeepNeuronalFilter, DeepNeuronalFilterFloat> f_;
};

/// One channel's chain: the pre-filters, the DNF (in double or float), the
/// guard and the baselines. process() gives one row of columns().
class NoiseCanceller {
 public:
  explicit NoiseCanceller(const CancellerConfig& config, bool single_precision = false);

  /// One instant: the signal, its K references and the trigger. The row is
  /// valid until the next call.
  std::span<const double> process(double signal, std::span<const double> references, double trigger = 0.0);
  std::span<const double> process(double signal, double reference, double trigger = 0.0) {
    return process(signal, std::span<const double>(&reference, 1), trigger);
  }

  /// Gaps of a live link (the policy lives here so that the daemon and
  /// `dnfkit clean` on its recording do the same):
  /// - bridge(): one lost instant of a short gap. The last valid inputs are
  ///   held and run through the chain with learning frozen (DNF and
  ///   baselines), so filter state and learning survive the gap. The
  ///   recording holds the same held values.
  /// - restart(): a long gap. The pre-filters start again at rest at the
  ///   next sample's value (no DC step), the delay lines are cleared, and
  ///   the DNF keeps its weights and learns again once its lines hold new
  ///   samples only.
  std::span<const double> bridge(double trigger = 0.0);
  void restart();

  /// The columns of a row, and where the fixed ones are in it.
  [[nodiscard]] const std::vector<std::string>& columns() const noexcept { return columns_; }
  static constexpr std::size_t kSignal = 0, kDnf = 1, kRemover = 2;
  [[nodiscard]] std::size_t trigger_index() const noexcept { return columns_.size() - 2; }
  [[nodiscard]] std::size_t reference_index() const noexcept { return columns_.size() - 1; }
  /// The index of a column, or nothing.
  [[nodiscard]] std::optional<std::size_t> index_of(std::string_view column) const noexcept;

  [[nodiscard]] const PrecisionAwareDnf& dnf() const noexcept { return dnf_; }
  [[nodiscard]] std::size_t delay() const noexcept { return dnf_.delay(); }
  [[nodiscard]] const CancellerConfig& config() const noexcept { return config_; }
  [[nodiscard]] bool single_precision() const noexcept { return dnf_.single_precision(); }
  /// Non-finite samples seen by the pre-filters.
  [[nodiscard]] std::size_t nonfinite_events() const noexcept;
  /// The do-no-harm guard and monitor on the DNF output (signal_guard.hpp);
  /// none without pre-filter (it needs the reference high-pass).
  [[nodiscard]] const std::optional<SignalGuard>& guard() const noexcept { return guard_; }
  /// The guard follows the octave bands live (SignalGuard::watch_bands).
  void watch_bands() {
    if (guard_) guard_->watch_bands();
  }
  /// The baselines computed, in column order, and each one's trained state.
  [[nodiscard]] const std::vector<const CancellerType*>& baselines() const noexcept { return baseline_types_; }
  [[nodiscard]] CancellerState baseline_state(std::size_t b) const { return baselines_.at(b)->state(); }
  /// The whole running state (pre-filters, DNF, baselines, guard, delay
  /// lines, gap handling) as numbers; restore_running() of that into a chain
  /// of the same configuration continues bit for bit as if it had not
  /// stopped (dnfkitd's saved chains).
  [[nodiscard]] std::vector<double> running_state() const;
  /// Throws std::invalid_argument when the state does not fit this chain.
  void restore_running(std::span<const double> state);
  /// The multiply-adds of a sample, for the bank's thread split: the net's
  /// weights (halved in float: half the bytes per weight) and the baselines'.
  [[nodiscard]] double cost() const;

  /// Continues from a trained DNF and baseline states (a saved chain).
  /// Throws std::invalid_argument, saying what differs, when they were made
  /// with other settings than this chain's.
  void restore(PrecisionAwareDnf dnf, std::span<const CancellerState> baseline_states);

 private:
  std::span<const double> step(double signal, std::span<const double> references, double trigger, bool learn);
  void archive(dsp::StateArchive& a);

  CancellerConfig config_;
  std::optional<dsp::BiquadCascade<double>> signal_prefilter_;
  std::vector<dsp::BiquadCascade<double>> reference_prefilters_;  // one per reference (none without pre-filter)
  PrecisionAwareDnf dnf_;
  std::vector<const CancellerType*> baseline_types_;
  std::vector<std::unique_ptr<Canceller>> baselines_;
  std::vector<std::size_t> baseline_first_;  // each baseline's first column in a row
  std::vector<std::string> columns_;
  std::vector<dsp::DelayLine<double>> reference_delays_;  // each pre-filtered reference, to D samples
  dsp::DelayLine<double> trigger_delay_;
  std::optional<SignalGuard> guard_;
  std::vector<SignalGuard> baseline_guards_;  // one per baseline column, with guard.baselines
  std::vector<double> row_, filtered_, delayed_references_;
  // Gap handling: the last valid raw inputs (held by bridge()), the
  // pre-filters' rest state for a unit input (scipy's sosfilt_zi), and
  // whether the next sample starts them again.
  double last_signal_ = 0.0;
  std::vector<double> last_references_;
  std::vector<double> signal_rest_, reference_rest_, memory_;
  bool restart_pending_ = false;
};

/// Where one chain of a bank takes its inputs in an interleaved frame
/// (0-based). Several chains may share a reference.
struct ChannelRoute {
  std::size_t signal = 0;
  std::vector<std::size_t> references{1};  ///< K of them
};

struct BankChannel {
  ChannelRoute route;
  CancellerConfig config;
  bool single_precision = false;  ///< the net in float
};

/// One chain per cleaned channel of an interleaved frame, each with its own
/// settings, and an optional trigger channel that every chain delays.
///
/// With threads > 1 the chains are split into that many contiguous groups
/// of about equal cost (the nets' multiply-adds), one per thread (the
/// caller's is one of them); a frame returns when every group is done, so
/// frames stay in order and each chain sees its samples in order, and the
/// results are those of one thread, bit for bit. threads = 0 picks the
/// count from the work (automatic_threads).
class CancellerBank {
 public:
  CancellerBank(std::vector<BankChannel> channels, std::size_t frame_width,
                std::optional<std::size_t> trigger = std::nullopt, std::size_t threads = 1);

  /// A chain's cost per frame: its net's weights (halved in float: half the
  /// bytes per weight) plus its taps for each LMS baseline it runs.
  /// One thread per kCostPerThread of the bank's cost (about 15 us of a
  /// core's work per frame, more than a worker's wake-up costs), at least
  /// one and at most `hardware`.
  static constexpr std::size_t kCostPerThread = 50'000;
  [[nodiscard]] static std::size_t automatic_threads(double cost, std::size_t hardware);

  /// frame: frame_width samples of one instant. Returns one row per chain
  /// (NoiseCanceller::process), valid until the next call.
  std::span<const std::span<const double>> process(std::span<const double> frame);
  /// One lost instant of a short gap in every chain (NoiseCanceller::bridge);
  /// the trigger is held as well.
  std::span<const std::span<const double>> bridge();
  /// A long gap: every chain restarts (NoiseCanceller::restart).
  void restart();

  [[nodiscard]] std::size_t size() const noexcept { return chains_.size(); }
  [[nodiscard]] const NoiseCanceller& chain(std::size_t i) const { return chains_.at(i); }
  [[nodiscard]] NoiseCanceller& chain(std::size_t i) { return chains_.at(i); }
  [[nodiscard]] const CancellerConfig& config(std::size_t i) const { return chains_.at(i).config(); }
  [[nodiscard]] std::size_t delay(std::size_t i) const { return chains_.at(i).delay(); }
  [[nodiscard]] std::size_t divergence_events(std::size_t i) const { return chains_.at(i).dnf().divergence_events(); }
  [[nodiscard]] const std::optional<SignalGuard>& guard(std::size_t i) const { return chains_.at(i).guard(); }
  [[nodiscard]] const ChannelRoute& route(std::size_t i) const { return routes_.at(i); }
  [[nodiscard]] std::optional<std::size_t> trigger() const noexcept { return trigger_; }
  /// Threads that share the chains (at most one per chain).
  [[nodiscard]] std::size_t threads() const noexcept { return pool_ ? pool_->size() : 1; }
  /// Chains [first(g), first(g + 1)) are thread g's.
  [[nodiscard]] std::size_t first(std::size_t group) const { return group_start_.at(group); }

 private:
  // Calls step(chain index) for every chain, the groups in parallel.
  template <class Step>
  void for_each_chain(Step&& step);

  std::vector<ChannelRoute> routes_;
  std::size_t frame_width_;
  std::optional<std::size_t> trigger_;
  std::vector<NoiseCanceller> chains_;
  std::vector<std::span<const double>> out_;
  std::vector<std::vector<double>> references_;  // each chain's references of the frame
  std::vector<std::size_t> group_start_;  ///< threads + 1 entries
  std::unique_ptr<WorkerPool> pool_;       ///< none with one thread
  double last_trigger_ = 0.0;
};

}  // namespace dnfkit::dnf
