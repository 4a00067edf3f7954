// `dnfkit clean`'s options: the --config TOML read into them, and the
// command line that sets them.

#include <algorithm>
#include <cctype>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "clean.hpp"
#include "clean_parts.hpp"
#include "commands.hpp"
#include "config.hpp"

namespace dnfkit::tools {
namespace {

namespace fs = std::filesystem;

constexpr std::string_view input_keys[] = {"fs", "signal_column", "reference_column", "trigger_column"};

// Every key --config accepts (a dnfkitd configuration's other tables aside:
// `dnfkitd --list-keys`), as "table.key".
void print_config_keys() {
  std::vector<std::string> keys;
  for (const auto k : input_keys) keys.push_back("input." + std::string(k));
  for (const auto k : pipeline::channel_keys) keys.push_back("channel." + std::string(k));
  for (auto& k : pipeline::chain_keys()) keys.push_back(std::move(k));
  std::sort(keys.begin(), keys.end());
  for (const auto& k : keys) std::printf("%s\n", k.c_str());
}

void read_input_section(const toml::table& root, const pipeline::TomlReader& reader, CleanOptions& o) {
  const auto* input = reader.table(root, "", "input");
  if (!input) return;
  reader.only(*input, "input.", input_keys);
  if (!o.fs) o.fs = reader.number(*input, "input.", "fs");
  if (o.fs && !(*o.fs > 0)) reader.fail(input->get("fs"), "input.fs", "must be positive");
  const auto take = [&](const char* key, std::optional<std::string>& into, std::uint64_t minimum) {
    if (!into) {
      if (const auto v = reader.count(*input, "input.", key, minimum)) into = std::to_string(*v);
    }
  };
  take("signal_column", o.signal_column, 1);
  take("trigger_column", o.trigger_column, 0);
  if (!o.reference_columns.empty() || !input->contains("reference_column")) return;
  const auto* given = input->get("reference_column");
  if (const auto* list = given->as_array()) {
    for (const auto& item : *list) {
      const auto v = item.value<std::int64_t>();
      if (!item.is_integer() || *v < 1) reader.fail(&item, "input.reference_column", "expected 1-based column numbers, got " + pipeline::describe(item));
      o.reference_columns.push_back(std::to_string(*v));
    }
    if (o.reference_columns.empty()) reader.fail(given, "input.reference_column", "an empty list");
  } else {
    o.reference_columns.push_back(std::to_string(*reader.count(*input, "input.", "reference_column", 1)));
  }
}

// With --channel LABEL, that [[channel]]'s own chain tables come first.
// Without it, and with no column given, every [[channel]] is cleaned, each
// with its own settings over the flags.
void read_channel_settings(const toml::table& root, const pipeline::TomlReader& reader, CleanOptions& o) {
  const auto* channels = root["channel"].as_array();
  if (!channels) {
    if (!o.channel.empty()) throw std::runtime_error(reader.file() + ": no [[channel]] labelled '" + o.channel + "'");
    return;
  }
  if (const auto* stream = root["stream"].as_table()) o.trigger_name = reader.string(*stream, "stream.", "trigger");
  const bool columns_given = o.signal_column || !o.reference_columns.empty();
  if (o.channel.empty() && !columns_given) {
    o.channels = pipeline::read_channel_specs(root, reader, o.settings);
    return;
  }
  if (!o.channel.empty()) {
    auto specs = pipeline::read_channel_specs(root, reader, o.settings);
    const auto it = std::find_if(specs.begin(), specs.end(), [&](const auto& s) { return s.label == o.channel; });
    if (it == specs.end()) throw std::runtime_error(reader.file() + ": no [[channel]] labelled '" + o.channel + "'");
    o.settings = it->settings;
    o.selected = std::move(*it);
    return;
  }
  for (std::size_t i = 0; i < channels->size(); ++i) {
    const auto* ch = (*channels)[i].as_table();
    if (!ch) continue;  // dnfkitd reports it
    const bool own = std::any_of(std::begin(pipeline::chain_sections), std::end(pipeline::chain_sections),
                                 [&](std::string_view s) { return ch->contains(s); });
    if (own) {
      throw std::runtime_error(reader.file() +
                               ": its channels have settings of their own: choose one with --channel LABEL, or give "
                               "no column to clean them all");
    }
  }
}

void read_config_file(CleanOptions& o) {
  if (o.config_file.empty()) {
    if (!o.channel.empty()) throw CLI::ValidationError("--channel", "names a [[channel]] of a --config file: give --config");
    return;
  }
  const auto root = pipeline::TomlReader::parse_file(o.config_file);
  const pipeline::TomlReader reader(o.config_file);
  // A daemon's configuration cleans a recording as it streamed: its own
  // tables are accepted and left to it.
  const auto daemon_tables = daemon::config_tables();
  for (const auto& [section, node] : root) {
    const auto name = section.str();
    const bool known = name == "input" ||
                       std::find(std::begin(pipeline::chain_sections), std::end(pipeline::chain_sections), name) !=
                           std::end(pipeline::chain_sections) ||
                       std::find(daemon_tables.begin(), daemon_tables.end(), name) != daemon_tables.end();
    if (!known) reader.fail(&node, std::string(name), "unknown section");
  }
  read_input_section(root, reader, o);
  read_channel_settings(root, reader, o);
  if (o.channels.empty() && !o.selected) o.settings.read(root, reader);
}

}  // namespace

void read_config(CleanOptions& o) {
  try {
    read_config_file(o);
  } catch (const CLI::Error&) {
    throw;
  } catch (const std::runtime_error& e) {
    throw CLI::ValidationError(e.what());
  }
}

namespace {

// The extensions clean writes: -o's and --format's (io::write_recording
// would write any other as a text table, the other audio ones as WAV).
const std::vector<std::string>& output_formats() {
  static const std::vector<std::string> formats{"tsv", "edf", "bdf", "vhdr", "wav", "flac"};
  return formats;
}

// -o FILE: one of output_formats(), in any case.
CLI::Validator output_file_check() {
  return CLI::Validator(
      [](std::string& file) {
        std::string ext = fs::path(file).extension().string();
        std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
        const auto& formats = output_formats();
        if (ext.size() > 1 && std::find(formats.begin(), formats.end(), ext.substr(1)) != formats.end()) return std::string();
        std::string known;
        for (std::size_t i = 0; i < formats.size(); ++i) known += (i == 0 ? "." : i + 1 == formats.size() ? " or ." : ", .") + formats[i];
        return file + ": " + (ext.empty() ? std::string("no extension") : "'" + ext + "' is not a format dnfkit writes") +
               "; give " + known;
      },
      "");
}

// A flag that sets one chain setting; its help text is the schema's.
template <class T>
CLI::Option* add_setting_option(CLI::App* cmd, const std::shared_ptr<CleanOptions>& o, const std::string& names,
                                const std::string& key) {
  const std::string flag = names.substr(names.rfind(',') + 1);
  return cmd->add_option_function<T>(
      names, [o, key, flag](const T& v) { o->settings.set(key, pipeline::SettingValue(v), flag); },
      std::string(pipeline::chain_setting(key).help) + " [" + std::string(key) + "]");
}

void add_setting_flag(CLI::App* cmd, const std::shared_ptr<CleanOptions>& o, const std::string& name,
                      std::string_view key, bool value, const std::string& help) {
  cmd->add_flag_function(name, [o, key, name, value](std::int64_t) { o->settings.set(key, value, name); },
                         help + " [" + std::string(key) + " = " + (value ? "true" : "false") + "]");
}

// "lms, nlms, laplace or regression": the registered baselines.
std::string baseline_names(std::string_view last_joiner) {
  const auto types = dnf::baseline_types();
  std::string names;
  for (std::size_t i = 0; i < types.size(); ++i) {
    names += (i == 0 ? "" : i + 1 == types.size() ? std::string(last_joiner) : ", ") + std::string(types[i]->name);
  }
  return names;
}

// --baselines none | NAME,NAME,...: each registered baseline on or off.
void set_baselines(CleanOptions& o, const std::vector<std::string>& names) {
  for (const auto& n : names) {
    if (n != "none" && !dnf::find_baseline(n)) {
      throw CLI::ValidationError("--baselines", "'" + n + "': expected none, " + baseline_names(" or "));
    }
  }
  for (const auto* t : dnf::baseline_types()) {
    const bool on = std::find(names.begin(), names.end(), t->name) != names.end();
    o.settings.set(t->enabled_key, on, "--baselines");
  }
}

// A flag for each baseline's own settings ("baselines.lms_step" ->
// --lms-step), its help the registry's.
void add_baseline_options(CLI::App* cmd, const std::shared_ptr<CleanOptions>& o) {
  for (const auto* t : dnf::baseline_types()) {
    for (const auto& spec : t->settings) {
      const auto key = spec.dotted();
      if (key == t->enabled_key) continue;
      std::string flag = "--" + std::string(spec.key);
      std::replace(flag.begin(), flag.end(), '_', '-');
      if (spec.type == dnf::SettingType::number) {
        add_setting_option<double>(cmd, o, flag, key);
      } else if (spec.type == dnf::SettingType::count) {
        add_setting_option<std::uint64_t>(cmd, o, flag, key);
      } else if (spec.type == dnf::SettingType::boolean) {
        add_setting_option<bool>(cmd, o, flag, key);
      } else {
        add_setting_option<std::string>(cmd, o, flag, key);
      }
    }
  }
}

}  // namespace

bool config_has_channels(const std::filesystem::path& config) {
  CleanOptions o;
  o.config_file = config.string();
  read_config(o);
  return !o.channels.empty();
}

Action add_clean_command(CLI::App& app) {
  auto o = std::make_shared<CleanOptions>();
  auto* cmd = app.add_subcommand("clean", "Clean recordings with the Deep Neuronal Filter (and the registered baselines)");
  cmd->add_option("inputs", o->inputs, "Recordings: TSV/CSV text, WAV/FLAC, EDF/BDF")->required()->check(CLI::ExistingFile);
  cmd->add_option("-o,--output", o->output, "Output file (.tsv, .edf, .bdf, .wav, .flac)")->check(output_file_check());
  cmd->add_option("-O,--output-dir", o->output_dir, "Output folder for several inputs (created if missing)");
  cmd->add_option("--format", o->output_format, "Output extension with -O")->check(CLI::IsMember(output_formats()));
  cmd->add_option("-j,--jobs", o->jobs, "Files cleaned at once with -O")->check(CLI::Range(1u, 256u));
  cmd->add_option("--config", o->config_file,
                  "TOML settings ([input], [dnf], [prefilter], [guard], [baselines]; a dnfkitd configuration too)")
      ->check(CLI::ExistingFile);
  cmd->add_flag_callback(
         "--list-keys", [] { print_config_keys(); throw CLI::Success(); }, "Print every TOML key --config accepts, and exit")
      ->trigger_on_parse();
  cmd->add_option("--channel", o->channel, "With a dnfkitd --config: the [[channel]] whose own settings apply");
  cmd->add_option("--fs", o->fs, "Sampling rate in Hz (required for text files)")->check(CLI::PositiveNumber);
  cmd->add_option("--stream", o->read.stream,
                  "XDF: the stream to clean, by name (default: the first of type EEG); the marker streams give the triggers");
  cmd->add_option("--signal-column", o->signal_column,
                  "Column/channel of the signal: its label (Cz) or 1-based number (default 2 text, 1 audio/EDF)");
  cmd->add_option("--reference-column", o->reference_columns,
                  "Column/channel of the reference, by label or 1-based number, or several (3,5,6 or Ring,EMG) for a "
                  "chain of K references (default 3 text, 2 audio/EDF)")
      ->delimiter(',');
  cmd->add_option("--trigger-column", o->trigger_column,
                  "Trigger column by label or 1-based number, 0 = none (default 4 text; EDF: annotations)");
  add_setting_option<std::uint64_t>(cmd, o, "--taps", "dnf.taps");
  add_setting_option<std::uint64_t>(cmd, o, "--layers", "dnf.layers");
  add_setting_option<std::uint64_t>(cmd, o, "--delay", "dnf.delay");
  add_setting_option<std::uint64_t>(cmd, o, "--warmup", "dnf.warmup");
  add_setting_option<double>(cmd, o, "--eta,--learning-rate", "dnf.learning_rate");
  add_setting_option<std::string>(cmd, o, "--activation", "dnf.activation");
  add_setting_option<std::string>(cmd, o, "--output-activation", "dnf.output_activation");
  add_setting_option<std::uint64_t>(cmd, o, "--seed", "dnf.seed");
  add_setting_option<double>(cmd, o, "--power-seconds", "dnf.power_seconds");
  add_setting_option<double>(cmd, o, "--burst-exponent", "dnf.burst_exponent");
  add_setting_option<double>(cmd, o, "--burst-seconds", "dnf.burst_seconds");
  add_setting_option<double>(cmd, o, "--burst-weight-max", "dnf.burst_weight_max");
  add_setting_option<double>(cmd, o, "--linear-rate", "dnf.linear_rate");
  add_setting_flag(cmd, o, "--no-normalise", "dnf.normalise", false, "Feed raw values to the net (the published form)");
  add_setting_flag(cmd, o, "--no-prefilter", "prefilter.enabled", false, "Skip the high-pass and mains band-stop pre-filters");
  add_setting_flag(cmd, o, "--float", "dnf.float", true, "Run the DNF's net in single precision (faster)");
  add_setting_flag(cmd, o, "--bias", "dnf.bias", true, "Give the neurons a bias (off: signals are DC-free)");
  add_setting_flag(cmd, o, "--random-output-weights", "dnf.random_output_weights", true,
                   "Start the output neuron from random weights (published form)");
  add_setting_option<double>(cmd, o, "--input-gain", "dnf.input_gain");
  add_setting_option<double>(cmd, o, "--divergence-bound", "dnf.divergence_bound");
  add_setting_option<std::uint64_t>(cmd, o, "--prefilter-order", "prefilter.order");
  // The docs' three values (the library takes any band-stop below fs/2).
  add_setting_option<double>(cmd, o, "--mains", "prefilter.mains")->check(CLI::IsMember({0.0, 50.0, 60.0}));
  add_setting_option<double>(cmd, o, "--signal-highpass", "prefilter.signal_highpass");
  add_setting_option<double>(cmd, o, "--reference-highpass", "prefilter.reference_highpass");
  add_setting_option<double>(cmd, o, "--mains-width", "prefilter.mains_width");
  add_baseline_options(cmd, o);
  cmd->add_option_function<std::vector<std::string>>(
         "--baselines", [o](const std::vector<std::string>& v) { set_baselines(*o, v); },
         "Baselines to compute: none, or any of " + baseline_names(", ") + " (default: those on by default)")
      ->delimiter(',');
  cmd->add_option("--threads", o->threads,
                  "With a --config of several [[channel]]s: threads that share the chains (default: one per core)")
      ->check(CLI::Range(1u, 256u));
  cmd->add_option("--weight-distances", o->weight_distances, "Write per-layer weight distances (TSV, 10 per second)");
  cmd->add_option("--save-chain,--save-weights", o->save_chain,
                  "Write the whole trained chain: settings, DNF and baseline weights (TOML)");
  cmd->add_option("--load-chain,--load-weights", o->load_chain,
                  "Start from a saved chain; its settings apply, and any setting given must agree")
      ->check(CLI::ExistingFile);
  cmd->add_flag("-q,--quiet", o->quiet, "No progress bar");
  cmd->add_flag("--json", o->json, "Print the summary as JSON on stdout instead of the prose");
  cmd->add_option("--summary", o->summary_file, "Write the summary as JSON to this file as well (atomically)");
  return [o] { return run_clean(*o); };
}

}  // namespace dnfkit::tools
