#pragma once
// The cleaning chain's settings, named once. One schema of TOML keys in the
// sections [dnf], [prefilter] and [baselines] means the same thing in
// `dnfkit clean --config`, in dnfkitd's configuration (globally and per
// [[channel]]), in a saved chain and on the command line.
//
// Settings are layered: what was given first wins (flags, then a channel's
// own tables, then the file's sections), and everything not given comes
// from CancellerConfig::defaults_for(fs).

#include <cstdint>
#include <span>
#include <string>
#include <string_view>
#include <variant>
#include <vector>

#include "dnfkit/dnf/noise_canceller.hpp"
#include "dnfkit/pipeline/toml_reader.hpp"

namespace dnfkit::dnf {
struct DnfField;
}

namespace dnfkit::pipeline {

/// What the chain runs: the canceller's settings and the net's arithmetic.
struct ChainConfig {
  dnf::CancellerConfig canceller;
  bool single_precision = false;  ///< [dnf] float: the net computes in float
  bool operator==(const ChainConfig&) const = default;
};

using SettingValue = dnf::SettingValue;
using SettingType = dnf::SettingType;

/// One key of the schema: a field of the DNF (dnf/dnf_fields.hpp), a
/// setting of the chain itself (the pre-filters, the guard, the net's
/// precision), or one a registered baseline declares (dnf/canceller.hpp),
/// kept by its key in CancellerConfig::baselines.
struct Setting {
  std::string_view section, key;
  SettingType type;
  std::uint64_t minimum;  ///< counts only
  std::string_view help;
  void (*apply)(ChainConfig&, const SettingValue&) = nullptr;
  SettingValue (*get)(const ChainConfig&) = nullptr;
  const dnf::SettingSpec* baseline = nullptr;  ///< set for a baseline's setting (apply and get unused)
  const dnf::DnfField* dnf_field = nullptr;    ///< set for a field of the DNF (apply and get unused)

  void set_in(ChainConfig& config, const SettingValue& value) const;
  [[nodiscard]] SettingValue value_in(const ChainConfig& config) const;
};

/// Every chain setting, in the order files list them: the chain's own, then
/// each registered baseline's.
std::span<const Setting> chain_schema();
/// The setting "section.key"; throws std::invalid_argument for an unknown one.
const Setting& chain_setting(std::string_view dotted_key);
/// The value as TOML writes it (true, 50, 0.01, "tanh").
std::string format_value(const SettingValue& v);

class ChainSettings {
 public:
  /// Reads the chain sections of `root`: a file's top level or a channel's
  /// table. `where` prefixes key names in messages ("channel[0].").
  /// Unknown keys in these sections and wrong types are errors; keys
  /// already set stay.
  void read(const toml::table& root, const TomlReader& reader, std::string_view where = "");
  /// One setting by its dotted key, from `origin` (a flag such as "--taps").
  /// Throws std::invalid_argument for a value of the wrong type.
  void set(std::string_view dotted_key, SettingValue value, std::string origin);
  /// These settings over the defaults for `fs`, validated, for a channel of
  /// `references` references. The warm-up follows taps and high-passes
  /// unless it was given.
  [[nodiscard]] ChainConfig resolve(double fs, std::size_t references = 1) const;
  /// A loaded chain brings its own settings. Throws std::runtime_error
  /// naming every given setting that would change it.
  void check_matches(const ChainConfig& loaded, std::string_view loaded_from) const;
  [[nodiscard]] bool empty() const noexcept { return entries_.empty(); }

 private:
  struct Entry {
    const Setting* setting;
    SettingValue value;
    std::string origin;  ///< "FILE:LINE" or the flag
  };
  [[nodiscard]] bool has(const Setting& s) const noexcept;
  std::vector<Entry> entries_;
};

/// The whole configuration as TOML sections [dnf], [prefilter], [baselines]
/// (every key, so that a file says exactly what ran).
toml::table chain_table(const ChainConfig& config);

/// The label under which dnfkitd streams a [[channel]] table: its `label`,
/// by default "SIGNAL_dnf".
std::string channel_label(const toml::table& channel, const TomlReader& reader, std::string_view where);

/// The sections of the schema, for readers that accept them beside their own.
inline constexpr std::string_view chain_sections[] = {"dnf", "prefilter", "guard", "baselines"};
/// `own` keys of a reader followed by the schema's sections.
std::vector<std::string_view> with_chain_sections(std::span<const std::string_view> own);
inline std::vector<std::string_view> with_chain_sections(std::initializer_list<std::string_view> own) {
  return with_chain_sections(std::span<const std::string_view>(own.begin(), own.size()));
}
/// Every key of the schema as "section.key" ("dnf.taps", "baselines.lms").
std::vector<std::string> chain_keys();

}  // namespace dnfkit::pipeline
