#include "dnfkit/dnf/dnf_fields.hpp"

#include <cmath>
#include <stdexcept>
#include <string>

#include "dnfkit/dnf/activation.hpp"

namespace dnfkit::dnf {
namespace {

// Accessors as plain functions of a member, so that the table is a constant.
#define DNFKIT_COUNT(member)                                                                                 \
  [](const DnfConfig& c) -> SettingValue { return static_cast<std::uint64_t>(c.member); },                   \
      [](DnfConfig& c, const SettingValue& v) { c.member = static_cast<decltype(c.member)>(std::get<std::uint64_t>(v)); }
#define DNFKIT_NUMBER(member)                                            \
  [](const DnfConfig& c) -> SettingValue { return c.member; },           \
      [](DnfConfig& c, const SettingValue& v) { c.member = number_value(v); }
#define DNFKIT_BOOL(member)                                              \
  [](const DnfConfig& c) -> SettingValue { return c.member; },           \
      [](DnfConfig& c, const SettingValue& v) { c.member = std::get<bool>(v); }
#define DNFKIT_ACTIVATION(member)                                                               \
  [](const DnfConfig& c) -> SettingValue { return to_string(c.member); },                        \
      [](DnfConfig& c, const SettingValue& v) { c.member = parse_activation(std::get<std::string>(v)); }

using enum ChainForm;
using enum SettingType;

const DnfField fields[] = {
    {"taps", "taps", same, count, 1, "delay-line taps (default fs/5)", 1, DNFKIT_COUNT(taps)},
    {"references", "", none, count, 1, "references, each with its delay line (the channel's list)", 3,
     DNFKIT_COUNT(references)},
    {"layers", "layers", same, count, 1, "layers including the output neuron (default 3)", 1, DNFKIT_COUNT(layers)},
    // Unset means taps / 2; the effective delay is what is compared and stored.
    {"signal_delay", "delay", same, count, 0, "signal delay in samples (default taps/2)", 1,
     [](const DnfConfig& c) -> SettingValue { return static_cast<std::uint64_t>(c.delay()); },
     [](DnfConfig& c, const SettingValue& v) { c.signal_delay = static_cast<std::size_t>(std::get<std::uint64_t>(v)); }},
    {"learning_rate", "learning_rate", same, number, 0, "DNF learning rate (default 0.01)", 1,
     DNFKIT_NUMBER(learning_rate)},
    {"warmup", "warmup", same, count, 0, "samples without learning (default: pre-filter settling + taps)", 1,
     DNFKIT_COUNT(warmup)},
    {"activation", "activation", same, activation, 0, "hidden activation: tanh, shifted_logistic, relu, linear", 1,
     DNFKIT_ACTIVATION(activation)},
    {"output_activation", "output_activation", same, activation, 0, "output activation (default linear)", 1,
     DNFKIT_ACTIVATION(output_activation)},
    {"normalise", "normalise", same, boolean, 0, "unit-RMS inputs to the net (false: the published raw form)", 1,
     DNFKIT_BOOL(normalise)},
    {"power_time_constant", "power_seconds", seconds, number, 0, "time constant of the running RMS (default 10 s)", 1,
     DNFKIT_NUMBER(power_time_constant)},
    {"input_gain", "input_gain", same, number, 0, "multiplies the net's inputs when not normalising", 1,
     DNFKIT_NUMBER(input_gain)},
    {"bias", "bias", same, boolean, 0, "neurons with a bias (off: the signals are DC-free)", 1, DNFKIT_BOOL(bias)},
    {"seed", "seed", same, count, 0, "seed of the initial weights", 1, DNFKIT_COUNT(seed)},
    {"divergence_bound", "divergence_bound", same, number, 0, "net output beyond which the net is reset (default 1000)",
     1, DNFKIT_NUMBER(divergence_bound)},
    {"zero_output_weights", "random_output_weights", negated, boolean, 0, "start the output neuron from random weights",
     1, DNFKIT_BOOL(zero_output_weights)},
    {"burst_exponent", "burst_exponent", same, number, 0,
     "adaptation mode control: steps weighted by (short / long reference power)^this (0 = off)", 2,
     DNFKIT_NUMBER(burst_exponent)},
    {"burst_time_constant", "burst_seconds", seconds, number, 0, "short window of the burst weighting (default 1 s)", 2,
     DNFKIT_NUMBER(burst_time_constant)},
    {"burst_weight_max", "burst_weight_max", same, number, 1, "largest step weight of the burst weighting", 2,
     DNFKIT_NUMBER(burst_weight_max)},
    {"linear_rate", "linear_rate", same, number, 0,
     "NLMS step of the linear stage whose residual the net learns (default 0.05, the NLMS column's; 0 = none)", 2,
     DNFKIT_NUMBER(linear_rate)},
    {"linear_feeds_net", "linear_feeds_net", same, boolean, 0, "the net also sees the linear stage's prediction", 4,
     DNFKIT_BOOL(linear_feeds_net)},
    {"net_highpass", "net_highpass", hertz, number, 0,
     "with the linear stage: the net learns its residual above this (default 5 Hz; 0 = the whole band)", 4,
     DNFKIT_NUMBER(net_highpass)},
    {"wiener_rate", "wiener_rate", same, number, 0,
     "with the linear stage: NLMS step of the Wiener stage, odd shapes of its prediction (0 = none, the default; 0.03 measured best)", 5,
     DNFKIT_NUMBER(wiener_rate)},
    {"wiener_highpass", "wiener_highpass", hertz, number, 0,
     "the band above which the Wiener stage learns (40 Hz measured best; 0 = the whole band)", 5,
     DNFKIT_NUMBER(wiener_highpass)},
};
#undef DNFKIT_COUNT
#undef DNFKIT_NUMBER
#undef DNFKIT_BOOL
#undef DNFKIT_ACTIVATION

}  // namespace

std::span<const DnfField> dnf_fields() { return fields; }

SettingValue chain_value(const DnfField& field, const DnfConfig& config, double fs) {
  const auto v = field.get(config);
  switch (field.form) {
    case ChainForm::seconds: return number_value(v) / fs;
    case ChainForm::hertz: return number_value(v) * fs;
    case ChainForm::negated: return !std::get<bool>(v);
    case ChainForm::same:
    case ChainForm::none: break;
  }
  return v;
}

void set_chain_value(const DnfField& field, DnfConfig& config, const SettingValue& value, double fs) {
  switch (field.form) {
    case ChainForm::seconds: return field.set(config, number_value(value) * fs);
    case ChainForm::hertz: return field.set(config, number_value(value) / fs);
    case ChainForm::negated: return field.set(config, !std::get<bool>(value));
    case ChainForm::same:
    case ChainForm::none: break;
  }
  field.set(config, value);
}

bool DnfConfig::operator==(const DnfConfig& o) const {
  for (const auto& f : fields) {
    if (f.get(*this) != f.get(o)) return false;
  }
  return true;
}

}  // namespace dnfkit::dnf
