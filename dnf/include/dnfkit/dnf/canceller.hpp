#pragma once
// The baseline cancellers of a cleaning chain, behind one interface, and
// their registry (model: GNU Radio's adaptive algorithm objects
// handed to an equaliser, JUCE's prepare/process/reset).
//
// A chain (noise_canceller.hpp) pre-filters the signal and its K references,
// runs the DNF, and hands every instant to each baseline it computes. A
// baseline type declares, in one registry entry: its name (as `--baselines`
// and Python name it), its output columns, its settings (section, key,
// type, default, help: the TOML schema rows, saved chains and the Python
// keyword arguments all come from them), how to check them, its cost for
// the bank's thread split, and how to make one. Adding a canceller is its
// own source file plus a line in canceller_registry.cpp (docs/design/architecture.md,
// "Extending dnfkit").
//
// Settings of the registered types live in CancellerSettings by their
// dotted key ("baselines.lms_step"); a key not given takes the type's
// default (setting_or_default).

#include <cstddef>
#include <cstdint>
#include <map>
#include <memory>
#include <span>
#include <string>
#include <string_view>
#include <variant>
#include <vector>

#include "dnfkit/dsp/state_archive.hpp"

namespace dnfkit::dnf {

using SettingValue = std::variant<bool, std::uint64_t, double, std::string>;
enum class SettingType { boolean, count, number, activation };

/// One setting a canceller type takes.
struct SettingSpec {
  std::string_view section, key;
  SettingType type;
  std::uint64_t minimum;  ///< for counts
  std::string_view help;
  SettingValue default_value;
  [[nodiscard]] std::string dotted() const { return std::string(section) + "." + std::string(key); }
};

/// A number setting's value: given as a double, or as a count where the
/// file or flag wrote a whole number.
double number_value(const SettingValue& v);

/// The registered types' settings given, by dotted key.
using CancellerSettings = std::map<std::string, SettingValue, std::less<>>;

/// The chain around a canceller: what sizes and times it by.
struct ChainShape {
  double fs = 250.0;
  std::size_t taps = 50;        ///< delay-line taps per reference
  std::size_t references = 1;   ///< K
  std::size_t warmup = 0;       ///< samples before learning starts
  double power_time_constant = 2500.0;  ///< samples of the running RMS that scales the inputs
};

/// One instant, as every baseline sees it: the DNF has run on it.
struct Instant {
  double signal = 0;   ///< the pre-filtered signal now
  double delayed = 0;  ///< the pre-filtered signal D samples ago: what every output subtracts from
  std::span<const double> references;          ///< each pre-filtered reference now
  std::span<const double> delayed_references;  ///< each D samples ago
  bool learn = true;   ///< false over a bridged gap: the inputs are held, not measured
};

/// A canceller's trained state for a saved chain: named arrays of numbers.
using CancellerState = std::vector<std::pair<std::string, std::vector<double>>>;

class Canceller {
 public:
  virtual ~Canceller() = default;
  /// This instant's values of the type's columns, in their order.
  virtual void process(const Instant& in, std::span<double> out) = 0;
  /// A long gap: delay lines from rest (the weights stay).
  virtual void restart() {}
  [[nodiscard]] virtual CancellerState state() const { return {}; }
  /// Restores what state() gave; throws std::invalid_argument saying what does not fit.
  virtual void restore(const CancellerState&) {}
  /// The whole running state, weights and windows (dsp/state_archive.hpp),
  /// for a live chain that stops and later continues bit for bit.
  virtual void archive(dsp::StateArchive& a) = 0;
};

struct CancellerType {
  std::string_view name;
  std::span<const std::string_view> columns;
  std::span<const SettingSpec> settings;
  /// The boolean setting that turns it on (one of `settings`).
  std::string_view enabled_key;
  /// Throws std::invalid_argument (naming the key) for settings it cannot run with.
  void (*validate)(const CancellerSettings&, const ChainShape&);
  std::unique_ptr<Canceller> (*make)(const CancellerSettings&, const ChainShape&);
  /// Multiply-adds a sample, for the bank's split of chains over threads.
  double (*cost)(const ChainShape&);
  /// How the analyses' tables and figures name it ("LMS").
  std::string_view title;
  /// Whether it learns from the data: the learning baselines are those a
  /// learning canceller is judged against, member by member (the best of
  /// them per recording); a fixed one (the Laplace difference) is scored
  /// beside them.
  bool learns = true;
  /// Whether `dnfkit report`, `snr` and the P300 benchmark compare it; every
  /// registered baseline is in the quality benchmark's tables.
  bool reported = true;
};

/// The registered baselines, in column order (canceller_registry.cpp).
std::span<const CancellerType* const> baseline_types();
/// A type by name, or nullptr.
const CancellerType* find_baseline(std::string_view name);
/// The baseline whose columns include `column`, or nullptr.
const CancellerType* baseline_of_column(std::string_view column);
/// Whether a type is on with these settings.
bool is_enabled(const CancellerType& type, const CancellerSettings& settings);

/// The value given for `spec`, or its default.
const SettingValue& setting_or_default(const CancellerSettings& settings, const SettingSpec& spec);
/// Typed reads of a type's setting by key (its spec gives the default).
double number_setting(const CancellerSettings& settings, std::span<const SettingSpec> specs, std::string_view key);
bool bool_setting(const CancellerSettings& settings, std::span<const SettingSpec> specs, std::string_view key);

}  // namespace dnfkit::dnf
