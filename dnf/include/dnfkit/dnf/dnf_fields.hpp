#pragma once
// DnfConfig's fields in one table. DnfConfig's comparison, the
// DNF's text format (save and load, with the version that added each field)
// and the cleaning chain's [dnf] rows (the TOML schema, the command line's
// help, saved chains, Python's keyword arguments and settings dicts) all
// come from it: a new field is its member in DnfConfig plus one row here.
//
// A row reads and writes the field as DnfConfig holds it, which is how the
// text format stores it: time constants in samples, since a DNF has no
// sampling rate. The chain gives each field one way, in its [dnf] key's own
// unit everywhere (TOML, flags, Python): time constants in seconds
// (power_seconds, burst_seconds), frequencies in Hz (net_highpass), the output neuron's start as
// random_output_weights (zero_output_weights negated), the delay as the one
// the filter runs with (taps / 2 unless set).

#include <cstdint>
#include <span>
#include <string_view>

#include "dnfkit/dnf/canceller.hpp"
#include "dnfkit/dnf/deep_neuronal_filter.hpp"

namespace dnfkit::dnf {

/// How the chain's [dnf] key gives a field.
enum class ChainForm {
  same,     ///< as DnfConfig holds it
  seconds,  ///< a count of samples, given in seconds (times the chain's fs)
  negated,  ///< a boolean, given as its negation
  hertz,    ///< a fraction of the sampling rate, given in Hz (divided by the chain's fs)
  none,     ///< the chain sets it itself: the references, from the channel's list
};

struct DnfField {
  std::string_view name;       ///< DnfConfig's member, the text format's key
  std::string_view chain_key;  ///< the [dnf] key; empty with ChainForm::none
  ChainForm form;
  SettingType type;       ///< as the chain gives it
  std::uint64_t minimum;  ///< counts only
  std::string_view help;  ///< the chain key's help
  int since;              ///< the text format's version that added it (1..3)
  /// As DnfConfig holds it: counts as uint64, numbers as double, booleans,
  /// activations by name.
  SettingValue (*get)(const DnfConfig&);
  void (*set)(DnfConfig&, const SettingValue&);
};

/// Every field, in the text format's order.
std::span<const DnfField> dnf_fields();
/// The field as the chain gives it at rate `fs`, and set from that.
SettingValue chain_value(const DnfField& field, const DnfConfig& config, double fs);
void set_chain_value(const DnfField& field, DnfConfig& config, const SettingValue& value, double fs);

}  // namespace dnfkit::dnf
