// The registered baseline cancellers, in the order of their output columns.
// A new canceller: its own file in src/cancellers/ defining a `const
// CancellerType& NAME_type()`, declared and listed below.

#include <algorithm>
#include <stdexcept>

#include "dnfkit/dnf/canceller.hpp"

namespace dnfkit::dnf {

const CancellerType& lms_type();
const CancellerType& nlms_type();
const CancellerType& laplace_type();
const CancellerType& regression_type();

std::span<const CancellerType* const> baseline_types() {
  static const CancellerType* const types[] = {&lms_type(), &nlms_type(), &laplace_type(), &regression_type()};
  return types;
}

const CancellerType* find_baseline(std::string_view name) {
  for (const auto* t : baseline_types()) {
    if (t->name == name) return t;
  }
  return nullptr;
}

const CancellerType* baseline_of_column(std::string_view column) {
  for (const auto* t : baseline_types()) {
    if (std::find(t->columns.begin(), t->columns.end(), column) != t->columns.end()) return t;
  }
  return nullptr;
}

const SettingValue& setting_or_default(const CancellerSettings& settings, const SettingSpec& spec) {
  const auto it = settings.find(spec.dotted());
  return it != settings.end() ? it->second : spec.default_value;
}

namespace {
const SettingSpec& spec_of(std::span<const SettingSpec> specs, std::string_view key) {
  const auto it = std::find_if(specs.begin(), specs.end(), [&](const SettingSpec& s) { return s.dotted() == key; });
  if (it == specs.end()) throw std::logic_error("canceller setting " + std::string(key) + " is not declared");
  return *it;
}
}  // namespace

double number_value(const SettingValue& v) {
  if (const auto* u = std::get_if<std::uint64_t>(&v)) return static_cast<double>(*u);
  return std::get<double>(v);
}

double number_setting(const CancellerSettings& settings, std::span<const SettingSpec> specs, std::string_view key) {
  return number_value(setting_or_default(settings, spec_of(specs, key)));
}

bool bool_setting(const CancellerSettings& settings, std::span<const SettingSpec> specs, std::string_view key) {
  return std::get<bool>(setting_or_default(settings, spec_of(specs, key)));
}

bool is_enabled(const CancellerType& type, const CancellerSettings& settings) {
  return bool_setting(settings, type.settings, type.enabled_key);
}

}  // namespace dnfkit::dnf
