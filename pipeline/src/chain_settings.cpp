#include "dnfkit/pipeline/chain_settings.hpp"

#include <algorithm>
#include <stdexcept>

#include "dnfkit/dnf/activation.hpp"
#include "dnfkit/dnf/dnf_fields.hpp"
#include "dnfkit/dsp/format.hpp"

namespace dnfkit::pipeline {
namespace {

using dnf::CancellerConfig;

std::uint64_t count_of(const SettingValue& v) { return std::get<std::uint64_t>(v); }
bool bool_of(const SettingValue& v) { return std::get<bool>(v); }

// Field accessors as plain functions, so the table below is a constant.
#define DNFKIT_FIELD(field, convert)                                                      \
  [](ChainConfig& c, const SettingValue& v) { c.field = convert(v); },                     \
      [](const ChainConfig& c) -> SettingValue { return c.field; }
#define DNFKIT_COUNT_FIELD(field)                                                                              \
  [](ChainConfig& c, const SettingValue& v) { c.field = static_cast<decltype(c.field)>(count_of(v)); },        \
      [](const ChainConfig& c) -> SettingValue { return static_cast<std::uint64_t>(c.field); }
// The chain's own rows beside the DNF's fields (dnf/dnf_fields.hpp, which
// make the rest of [dnf]).
const Setting chain_rows[] = {
    {"dnf", "float", SettingType::boolean, 0, "the net computes in single precision (faster)",
     DNFKIT_FIELD(single_precision, bool_of)},
    {"prefilter", "enabled", SettingType::boolean, 0, "high-pass and mains band-stop before the DNF",
     DNFKIT_FIELD(canceller.prefilter.enabled, bool_of)},
    {"prefilter", "order", SettingType::count, 1, "Butterworth order of each pre-filter (default 2)",
     DNFKIT_COUNT_FIELD(canceller.prefilter.order)},
    {"prefilter", "mains", SettingType::number, 0,
     "mains frequency in Hz: 50, 60, or 0 for no band-stop (default 50; 0 where it lies at Nyquist)",
     DNFKIT_FIELD(canceller.prefilter.mains, dnf::number_value)},
    {"prefilter", "signal_highpass", SettingType::number, 0, "signal high-pass in Hz (default 0.5)",
     DNFKIT_FIELD(canceller.prefilter.signal_highpass, dnf::number_value)},
    {"prefilter", "reference_highpass", SettingType::number, 0, "reference high-pass in Hz (default 40)",
     DNFKIT_FIELD(canceller.prefilter.reference_highpass, dnf::number_value)},
    {"prefilter", "mains_width", SettingType::number, 0, "band-stop width in Hz (default 2.5)",
     DNFKIT_FIELD(canceller.prefilter.mains_width, dnf::number_value)},
    {"guard", "enabled", SettingType::boolean, 0,
     "the do-no-harm guard applies the remover in proportion to the noise found (false: it only watches)",
     DNFKIT_FIELD(canceller.guard.enabled, bool_of)},
    {"guard", "noise_share", SettingType::number, 0,
     "muscle noise's power below reference_highpass over its power above (default 0.5)",
     DNFKIT_FIELD(canceller.guard.noise_share, dnf::number_value)},
    {"guard", "noisy_db", SettingType::number, 0, "signal-band SNR at or below which the whole remover is applied (default 5)",
     DNFKIT_FIELD(canceller.guard.noisy_db, dnf::number_value)},
    {"guard", "quiet_db", SettingType::number, 0, "signal-band SNR at or above which none of it is (default 11)",
     DNFKIT_FIELD(canceller.guard.quiet_db, dnf::number_value)},
    {"guard", "gate_low", SettingType::number, 0,
     "Hz: the gate's SNR counts the signal from here to the reference high-pass (default 0: the whole band below it)",
     DNFKIT_FIELD(canceller.guard.gate_low, dnf::number_value)},
    {"guard", "matched_removal", SettingType::number, 0,
     "where the SNR gate holds the remover back, apply what takes at most this share of the estimated noise out "
     "of the signal band (0-1; default 0: off)",
     DNFKIT_FIELD(canceller.guard.matched_removal, dnf::number_value)},
    {"guard", "bands", SettingType::boolean, 0,
     "scale the remover in each octave band by its least-squares gain on the input, at most 1 (default false)",
     DNFKIT_FIELD(canceller.guard.bands, bool_of)},
    {"guard", "baselines", SettingType::boolean, 0,
     "each baseline column (lms, nlms, ...) through a guard of its own (default false: as published)",
     DNFKIT_FIELD(canceller.guard.baselines, bool_of)},
    {"guard", "seconds", SettingType::number, 0, "time constant of the guard's running averages (default 5 s)",
     [](ChainConfig& c, const SettingValue& v) { c.canceller.guard.time_constant = dnf::number_value(v) * c.canceller.fs; },
     [](const ChainConfig& c) -> SettingValue { return c.canceller.guard.time_constant / c.canceller.fs; }},
};
#undef DNFKIT_FIELD
#undef DNFKIT_COUNT_FIELD

// The reference high-pass over the signal's at least: two octaves of signal
// band for the guard to watch.
constexpr double kGuardBandRatio = 4.0;

std::string dotted(const Setting& s) { return std::string(s.section) + "." + std::string(s.key); }

// The DNF's fields, the chain's own rows, then each registered baseline's,
// built once.
const std::vector<Setting>& schema_rows() {
  static const std::vector<Setting> rows = [] {
    std::vector<Setting> all;
    for (const auto& field : dnf::dnf_fields()) {
      if (field.form == dnf::ChainForm::none) continue;
      all.push_back({"dnf", field.chain_key, field.type, field.minimum, field.help, nullptr, nullptr, nullptr, &field});
    }
    all.insert(all.end(), std::begin(chain_rows), std::end(chain_rows));
    for (const auto* type : dnf::baseline_types()) {
      for (const auto& spec : type->settings) {
        all.push_back({spec.section, spec.key, spec.type, spec.minimum, spec.help, nullptr, nullptr, &spec});
      }
    }
    return all;
  }();
  return rows;
}

std::string expected(const Setting& s) {
  switch (s.type) {
    case SettingType::boolean: return "true or false";
    case SettingType::count: return "a whole number >= " + std::to_string(s.minimum);
    case SettingType::number: return "a number";
    case SettingType::activation: return "one of \"tanh\", \"shifted_logistic\", \"relu\", \"linear\"";
  }
  return "";
}

// The value if it has the setting's type, else nullopt.
std::optional<SettingValue> typed(const Setting& s, const SettingValue& v) {
  switch (s.type) {
    case SettingType::boolean:
      if (std::holds_alternative<bool>(v)) return v;
      break;
    case SettingType::count:
      if (const auto* u = std::get_if<std::uint64_t>(&v); u && *u >= s.minimum) return v;
      break;
    case SettingType::number:
      if (std::holds_alternative<double>(v)) return v;
      if (const auto* u = std::get_if<std::uint64_t>(&v)) return static_cast<double>(*u);
      break;
    case SettingType::activation:
      if (const auto* str = std::get_if<std::string>(&v)) {
        try {
          (void)dnf::parse_activation(*str);
          return v;
        } catch (const std::exception&) {
        }
      }
      break;
  }
  return std::nullopt;
}

// What is wrong with a value of the right type, or "" (the documented
// mains frequencies: the library's band-stop takes any below fs/2).
std::string value_problem(const Setting& s, const SettingValue& v) {
  if (s.section == "prefilter" && s.key == "mains") {
    const double hz = std::get<double>(v);
    if (hz != 0.0 && hz != 50.0 && hz != 60.0) return dsp::format_number(hz) + " must be 50, 60 or 0";
  }
  return "";
}

}  // namespace

void Setting::set_in(ChainConfig& config, const SettingValue& value) const {
  if (baseline) {
    config.canceller.baselines[baseline->dotted()] = value;
  } else if (dnf_field) {
    dnf::set_chain_value(*dnf_field, config.canceller.dnf, value, config.canceller.fs);
  } else {
    apply(config, value);
  }
}

SettingValue Setting::value_in(const ChainConfig& config) const {
  if (baseline) return dnf::setting_or_default(config.canceller.baselines, *baseline);
  if (dnf_field) return dnf::chain_value(*dnf_field, config.canceller.dnf, config.canceller.fs);
  return get(config);
}

std::span<const Setting> chain_schema() { return schema_rows(); }

const Setting& chain_setting(std::string_view key) {
  for (const auto& s : schema_rows()) {
    if (dotted(s) == key) return s;
  }
  throw std::invalid_argument("no chain setting " + std::string(key));
}

std::string format_value(const SettingValue& v) {
  if (const auto* b = std::get_if<bool>(&v)) return *b ? "true" : "false";
  if (const auto* u = std::get_if<std::uint64_t>(&v)) return std::to_string(*u);
  if (const auto* d = std::get_if<double>(&v)) return dsp::format_number(*d);
  return "\"" + std::get<std::string>(v) + "\"";
}

bool ChainSettings::has(const Setting& s) const noexcept {
  return std::any_of(entries_.begin(), entries_.end(), [&](const Entry& e) { return e.setting == &s; });
}

void ChainSettings::set(std::string_view key, SettingValue value, std::string origin) {
  const auto& s = chain_setting(key);
  const auto v = typed(s, value);
  if (!v) throw std::invalid_argument(origin + ": " + dotted(s) + ": expected " + expected(s) + ", got " + format_value(value));
  if (const auto problem = value_problem(s, *v); !problem.empty()) {
    throw std::invalid_argument(origin + ": " + dotted(s) + ": " + problem);
  }
  if (!has(s)) entries_.push_back({&s, *v, std::move(origin)});
}

void ChainSettings::read(const toml::table& root, const TomlReader& reader, std::string_view where) {
  for (const auto section : chain_sections) {
    const auto* table = reader.table(root, where, section);
    if (!table) continue;
    const std::string prefix = std::string(where) + std::string(section) + ".";
    for (const auto& [key, node] : *table) {
      // A copy: lambdas may not capture structured bindings before clang 16.
      const std::string_view name = key.str();
      const auto& schema = schema_rows();
      const auto it = std::find_if(schema.begin(), schema.end(),
                                   [&](const Setting& s) { return s.section == section && s.key == name; });
      if (it == schema.end()) reader.fail(&node, prefix + std::string(key.str()), "unknown key");
      std::optional<SettingValue> value;
      if (const auto* b = node.as_boolean()) value = b->get();
      // A negative whole number is a number (gate_low = -1), refused by its range, not by its type.
      if (const auto* i = node.as_integer()) {
        value = i->get() >= 0 ? SettingValue(static_cast<std::uint64_t>(i->get())) : SettingValue(static_cast<double>(i->get()));
      }
      if (const auto* f = node.as_floating_point()) value = f->get();
      if (const auto* str = node.as_string()) value = str->get();
      const auto v = value ? typed(*it, *value) : std::nullopt;
      if (!v) reader.fail(&node, prefix + std::string(key.str()), "expected " + expected(*it) + ", got " + describe(node));
      if (const auto problem = value_problem(*it, *v); !problem.empty()) reader.fail(&node, prefix + std::string(key.str()), problem);
      if (!has(*it)) {
        entries_.push_back({&*it, *v, reader.position(&node)});
      }
    }
  }
}

ChainConfig ChainSettings::resolve(double fs, std::size_t references) const {
  ChainConfig c{dnf::CancellerConfig::defaults_for(fs)};
  c.canceller.dnf.references = references;
  bool warmup_given = false;
  for (const auto& s : schema_rows()) {  // schema order: fs-dependent keys see fs
    for (const auto& e : entries_) {
      if (e.setting != &s) continue;
      s.set_in(c, e.value);
      warmup_given = warmup_given || s.key == "warmup";
    }
  }
  if (!warmup_given) c.canceller.dnf.warmup = c.canceller.default_warmup();
  try {
    c.canceller.validate();
  } catch (const std::invalid_argument& e) {
    // The ranges live with the settings' structs: name where the given
    // setting was that makes the same error on its own (file and line, or
    // flag); an error of several together is said as it is.
    for (const auto& entry : entries_) {
      ChainConfig probe{dnf::CancellerConfig::defaults_for(fs)};
      probe.canceller.dnf.references = references;
      entry.setting->set_in(probe, entry.value);
      try {
        probe.canceller.validate();
      } catch (const std::invalid_argument& alone) {
        if (std::string_view(alone.what()) == e.what()) throw std::invalid_argument(entry.origin + ": " + e.what());
      }
    }
    throw;
  }
  // The guard watches the signal band between the two high-passes: with
  // --reference-highpass 1 it was empty, and the summary said "ok" while
  // the QRS lost 10.8 dB.
  const auto& p = c.canceller.prefilter;
  if (p.enabled && !(p.reference_highpass >= kGuardBandRatio * p.signal_highpass)) {
    std::string origin;
    for (const auto& e : entries_) {
      const auto key = dotted(*e.setting);
      if (origin.empty() && (key == "prefilter.reference_highpass" || key == "prefilter.signal_highpass")) origin = e.origin + ": ";
    }
    throw std::invalid_argument(origin + "prefilter.reference_highpass = " + dsp::format_number(p.reference_highpass) +
                                " Hz must be at least " + dsp::format_number(kGuardBandRatio) +
                                " x prefilter.signal_highpass = " + dsp::format_number(p.signal_highpass) +
                                " Hz: the do-no-harm guard watches the signal band between them");
  }
  return c;
}

void ChainSettings::check_matches(const ChainConfig& loaded, std::string_view loaded_from) const {
  std::string differences;
  for (const auto& e : entries_) {
    ChainConfig probe = loaded;
    e.setting->set_in(probe, e.value);
    const auto theirs = e.setting->value_in(loaded);
    if (e.setting->value_in(probe) != theirs) {
      differences += "\n  " + e.origin + ": " + dotted(*e.setting) + " = " + format_value(e.value) +
                     ", the loaded chain has " + format_value(theirs);
    }
  }
  if (!differences.empty()) {
    throw std::runtime_error(std::string(loaded_from) +
                             ": a loaded chain brings its own settings, and these differ from them:" + differences +
                             "\n(drop those settings, or give the loaded chain's values)");
  }
}

toml::table chain_table(const ChainConfig& config) {
  toml::table root;
  for (const auto section : chain_sections) root.insert_or_assign(section, toml::table{});
  for (const auto& s : schema_rows()) {
    auto& t = *root[s.section].as_table();
    std::visit(
        [&](const auto& v) {
          using V = std::decay_t<decltype(v)>;
          if constexpr (std::is_same_v<V, std::uint64_t>) {
            t.insert_or_assign(s.key, static_cast<std::int64_t>(v));
          } else {
            t.insert_or_assign(s.key, v);
          }
        },
        s.value_in(config));
  }
  return root;
}

std::vector<std::string> chain_keys() {
  std::vector<std::string> keys;
  for (const auto& s : chain_schema()) keys.push_back(std::string(s.section) + "." + std::string(s.key));
  return keys;
}

std::vector<std::string_view> with_chain_sections(std::span<const std::string_view> own) {
  std::vector<std::string_view> keys(own.begin(), own.end());
  keys.insert(keys.end(), std::begin(chain_sections), std::end(chain_sections));
  return keys;
}

std::string channel_label(const toml::table& channel, const TomlReader& reader, std::string_view where) {
  if (auto label = reader.string(channel, where, "label")) return *label;
  return reader.string(channel, where, "signal").value_or("") + "_dnf";
}

}  // namespace dnfkit::pipeline
