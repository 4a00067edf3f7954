// `dnfkit clean`: cleans whole recordings with the DNF chain (and the LMS,
// NLMS and Laplace baselines on the same delay).

#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cctype>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <future>
#include <memory>
#include <mutex>
#include <optional>
#include <span>
#include <string>
#include <thread>
#include <vector>

#include <nlohmann/json.hpp>

#include "analysis.hpp"
#include "clean.hpp"
#include "commands.hpp"
#include "config.hpp"
#include "dnfkit/dnf/noise_canceller.hpp"
#include "dnfkit/dsp/format.hpp"
#include "dnfkit/dsp/quality.hpp"
#include "dnfkit/io/atomic_file.hpp"
#include "dnfkit/io/live_recorder.hpp"
#include "dnfkit/io/recording.hpp"
#include "dnfkit/io/table.hpp"
#include "dnfkit/pipeline/chain.hpp"
#include "dnfkit/pipeline/channels.hpp"

namespace dnfkit::tools {
namespace {

namespace fs = std::filesystem;

// What the command line gave. Chain settings go straight into `settings`
// as they are parsed, so that they win over the config file read after.
struct CleanOptions {
  std::vector<std::string> inputs;
  std::string output, output_dir, config_file, weight_distances, save_chain, load_chain, channel;
  std::string output_format = "tsv";
  unsigned jobs = 1;
  bool quiet = false;
  bool json = false;         ///< --json: the summary as JSON on stdout, no prose
  std::string summary_file;  ///< --summary F: the JSON into F as well
  std::optional<double> fs;
  /// Columns by label or 1-based number (trigger 0: none); several
  /// references: a chain of K references.
  std::optional<std::string> signal_column, trigger_column;
  std::vector<std::string> reference_columns;
  std::size_t threads = 0;                     ///< chains at once in a multi-channel run (0: automatic)
  pipeline::ChainSettings settings;
  /// A --config's [[channel]] tables, when every one of them is cleaned (no
  /// --channel, no column given), each with its settings over the flags.
  std::vector<pipeline::ChannelSpec> channels;
  /// --channel LABEL: that [[channel]], whose source channels are found by
  /// name in each input unless columns are given.
  std::optional<pipeline::ChannelSpec> selected;
  std::optional<std::string> trigger_name;  ///< a --config's [stream] trigger
  io::ReadOptions read;                     ///< --stream: an XDF file's stream
};

struct Columns {
  std::size_t signal = 0, trigger = 0;  // 1-based, trigger 0 = none
  std::vector<std::size_t> references;
};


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

// A --config is usage: its problems ("FILE:LINE: KEY: ...") exit 2 as a
// bad flag does.
void read_config(CleanOptions& o) {
  try {
    read_config_file(o);
  } catch (const CLI::Error&) {
    throw;
  } catch (const std::runtime_error& e) {
    throw CLI::ValidationError(e.what());
  }
}

// The trigger of a [[channel]] run: the column given, else the
// configuration's [stream] trigger by name; 0 = the file's events.
// A column flag's value: a 1-based number as given (channel() names one
// that does not exist), else a label of the input (--signal-column Cz).
std::size_t column_given(const std::string& spec, const io::Recording& in, const std::string& where) {
  if (!spec.empty() && spec.size() < 10 && std::all_of(spec.begin(), spec.end(), [](char c) { return c >= '0' && c <= '9'; })) {
    return static_cast<std::size_t>(std::stoul(spec));
  }
  return pipeline::find_channel(in.labels, spec, where) + 1;
}

std::size_t named_trigger_column(const CleanOptions& o, const io::Recording& in) {
  if (o.trigger_column) return column_given(*o.trigger_column, in, "--trigger-column");
  if (!o.trigger_name) return 0;
  return pipeline::find_channel(in.labels, *o.trigger_name, o.config_file + ": stream.trigger") + 1;
}

Columns columns_for(const CleanOptions& o, const fs::path& input, const io::Recording& in) {
  if (o.selected && !o.signal_column && o.reference_columns.empty()) {
    const std::string where = o.config_file + ": channel '" + o.selected->label + "' of " + input.string();
    Columns c{pipeline::find_channel(in.labels, o.selected->signal, where + ": signal") + 1, named_trigger_column(o, in), {}};
    for (const auto& r : o.selected->references) {
      c.references.push_back(pipeline::find_channel(in.labels, r, where + ": reference") + 1);
    }
    return c;
  }
  // The data sets: 1 sample index, 2 signal, 3 reference, 4 trigger. Audio
  // and EDF carry no index column: 1 signal, 2 reference, triggers from
  // annotations.
  const bool text = io::file_kind(input) == io::FileKind::text;
  const std::string where = input.string() + ": ";
  Columns c{o.signal_column ? column_given(*o.signal_column, in, where + "--signal-column") : (text ? 2u : 1u),
            o.trigger_column ? column_given(*o.trigger_column, in, where + "--trigger-column") : (text ? 4u : 0u), {}};
  for (const auto& r : o.reference_columns) c.references.push_back(column_given(r, in, where + "--reference-column"));
  if (c.references.empty()) c.references = {text ? 3u : 2u};
  return c;
}

const std::vector<double>& channel(const io::Recording& r, std::size_t one_based, const char* role,
                                   const fs::path& file) {
  if (one_based == 0 || one_based > r.channels.size()) {
    throw std::runtime_error(file.string() + ": " + role + " column " + std::to_string(one_based) +
                             " does not exist (the file has " + std::to_string(r.channels.size()) + ")");
  }
  return r.channels[one_based - 1];
}

// After the warm-up, and without the rows a restart over a long gap left
// NaN (the same rows in every column).
double noise_band_power(const std::vector<double>& x, double fs, std::size_t skip) {
  std::vector<double> kept;
  for (std::size_t i = std::min(skip, x.size()); i < x.size(); ++i) {
    if (std::isfinite(x[i])) kept.push_back(x[i]);
  }
  return dsp::noise_band_power(kept, fs);
}

class Progress {
 public:
  Progress(bool enabled, std::string name) : enabled_(enabled && ::isatty(2)), name_(std::move(name)) {}
  void update(std::size_t done, std::size_t total) {
    if (!enabled_ || total == 0) return;
    const auto percent = done * 100 / total;
    if (percent == last_) return;
    last_ = percent;
    const auto bar = static_cast<int>(percent * 30 / 100);
    std::fprintf(stderr, "\r%s [%-30.*s] %3zu%%", name_.c_str(), bar, "##############################", percent);
    if (done == total) std::fputc('\n', stderr);
  }

 private:
  bool enabled_;
  std::string name_;
  std::size_t last_ = 101;
};

// The settings resolved at a recording's rate: a setting that does not fit
// them (a high-pass above fs/2, the guard's band empty) is bad usage, exit 2.
pipeline::ChainConfig resolved(const pipeline::ChainSettings& settings, double fs, std::size_t references) {
  try {
    return settings.resolve(fs, references);
  } catch (const std::invalid_argument& e) {
    throw CLI::ValidationError(e.what());
  }
}

// The chain for one recording: loaded whole from a saved chain (the
// settings given must agree with it), or built from the settings.
pipeline::Chain make_chain(const CleanOptions& o, double fs, std::size_t references) {
  if (o.load_chain.empty()) return pipeline::Chain(resolved(o.settings, fs, references));
  auto chain = pipeline::Chain::load(o.load_chain);
  o.settings.check_matches(chain.config(), o.load_chain);
  pipeline::check_chain_fits(chain, o.load_chain, fs, references);
  return chain;
}

// Every [[channel]]'s chain: loaded from a file of several chains (by
// label; each channel's settings must agree with its chain), or built.
std::vector<pipeline::Chain> make_chains(const CleanOptions& o, double fs) {
  std::vector<pipeline::Chain> chains;
  if (o.load_chain.empty()) {
    for (const auto& spec : o.channels) chains.emplace_back(resolved(spec.settings, fs, spec.references.size()));
    return chains;
  }
  for (auto& loaded : pipeline::load_chains_for(o.load_chain, o.channels, fs)) chains.push_back(std::move(loaded.chain));
  return chains;
}

void write_weight_distances(const std::string& file, const pipeline::CleanedRecording& cleaned) {
  io::AtomicFile side(file);
  std::vector<std::string> header{std::string(pipeline::time_label)};
  std::vector<const std::vector<double>*> columns{&cleaned.distance_times};
  for (std::size_t l = 0; l < cleaned.distances.size(); ++l) {
    header.push_back("layer" + std::to_string(l + 1));
    columns.push_back(&cleaned.distances[l]);
  }
  io::write_table(side.stream(), header, columns);
  side.commit();
}

// The trigger of a recording: a column, else its events (EDF annotations,
// without the daemon's own notes) as unit pulses.
std::vector<double> trigger_of(const io::Recording& in, std::size_t column, const fs::path& input) {
  if (column > 0) return channel(in, column, "trigger", input);
  std::vector<double> trigger(in.samples(), 0.0);
  for (const auto& e : in.events) {
    if (e.sample < trigger.size() && !pipeline::is_link_note(e.text)) trigger[e.sample] = 1.0;
  }
  return trigger;
}

// Rate-carrying formats need no time column.
void drop_time_unless_text(io::Recording& out, const fs::path& output) {
  if (io::file_kind(output) == io::FileKind::text) return;
  out.channels.erase(out.channels.begin());
  out.labels.erase(out.labels.begin());
  if (!out.units.empty()) out.units.erase(out.units.begin());
}

// How the files clean writes name one channel's columns
// (pipeline::output_labels: "Cz", "Cz_dnf", ..., the reference "Ring") and
// their units: the signal's for the signal and what is computed from it,
// the reference's for the reference, the trigger column's for the trigger
// ("": a trigger made of the input's events is a count).
struct ChannelNaming {
  std::string prefix, reference;  ///< reference empty: PREFIX_reference
  std::string signal_unit{io::volts}, reference_unit{io::volts}, trigger_unit;
  /// The label of the input's trigger column whose rising edges the
  /// output's events mark; empty: the events are the input's own.
  std::string trigger_label;

  [[nodiscard]] std::vector<std::string> labels(std::span<const std::string> chain_columns) const {
    return pipeline::output_labels(chain_columns, prefix, reference);
  }
  [[nodiscard]] std::vector<std::string> units(std::span<const std::string> chain_columns) const {
    std::vector<std::string> u;
    for (const auto& c : chain_columns) {
      u.push_back(c == pipeline::time_label       ? "s"
                  : c == dnf::trigger_column      ? trigger_unit
                  : c == dnf::reference_column    ? reference_unit
                                                  : signal_unit);
    }
    return u;
  }
};

// The naming of a run of one chain over `in`'s columns `cols`: by the
// signal's label; the reference by its own unless that would clash with
// the signal's columns (a signal cleaned against itself).
ChannelNaming naming_for(const io::Recording& in, const Columns& cols) {
  // A column that is not there is named by channel() before anything is written.
  const auto label = [&](std::size_t one_based) {
    return one_based >= 1 && one_based <= in.labels.size() ? in.labels[one_based - 1] : "channel" + std::to_string(one_based);
  };
  ChannelNaming n;
  n.prefix = label(cols.signal);
  n.signal_unit = in.unit(cols.signal - 1);
  const auto& ref = label(cols.references.front());
  n.reference_unit = in.unit(cols.references.front() - 1);
  const bool clashes = ref == n.prefix || ref == pipeline::time_label || ref == dnf::trigger_column ||
                       (ref.size() > n.prefix.size() && ref.starts_with(n.prefix + "_"));
  if (!clashes) n.reference = ref;
  if (cols.trigger > 0) {
    n.trigger_label = label(cols.trigger);
    // Text tables carry no units: a trigger column there is a count.
    if (!in.units.empty()) n.trigger_unit = in.unit(cols.trigger - 1);
  }
  return n;
}

// The events of an output: the input's own (EDF annotations without the
// daemon's notes) with their texts, each at the row where the delayed
// outputs carry its instant; or, with a trigger column, the chain's
// events at its rising edges under the column's label.
std::vector<io::Event> output_events(const io::Recording& in, const ChannelNaming& naming,
                                     std::vector<io::Event> chain_events, std::size_t delay, std::size_t rows) {
  if (!naming.trigger_label.empty()) {
    for (auto& e : chain_events) e.text = naming.trigger_label;
    return chain_events;
  }
  std::vector<io::Event> events;
  for (const auto& e : in.events) {
    if (!pipeline::is_link_note(e.text) && e.sample + delay < rows) events.push_back({e.sample + delay, e.text});
  }
  return events;
}

// The notes of the gaps bridged where the input was non-finite, as dnfkitd
// notes the gaps of its link ("gap 3 samples (non-finite), bridged"):
// EDF/BDF annotations, comment lines of a text table.
std::vector<io::Event> gap_notes(std::span<const pipeline::LinkGap> gaps, const std::string& reason) {
  std::vector<io::Event> notes;
  for (const auto& g : gaps) notes.push_back({g.first, io::gap_annotation(g.count, reason, true)});
  return notes;
}

// `gaps` (rows from `offset`) among `into`, in row order: runs that touch
// or overlap are one (a run across two blocks of rows, the rows of a table
// where any of its channels was bridged).
void add_gaps(std::vector<pipeline::LinkGap>& into, std::span<const pipeline::LinkGap> gaps, std::size_t offset) {
  for (auto g : gaps) {
    g.first += offset;
    into.push_back(g);
  }
  std::sort(into.begin(), into.end(), [](const auto& a, const auto& b) { return a.first < b.first; });
  std::vector<pipeline::LinkGap> runs;
  for (const auto& g : into) {
    if (!runs.empty() && runs.back().first + runs.back().count >= g.first) {
      runs.back().count = std::max(runs.back().count, g.first + g.count - runs.back().first);
    } else {
      runs.push_back(g);
    }
  }
  into = std::move(runs);
}

// `notes` among `events`, in row order.
void add_events(std::vector<io::Event>& events, const std::vector<io::Event>& notes) {
  events.insert(events.end(), notes.begin(), notes.end());
  std::stable_sort(events.begin(), events.end(), [](const io::Event& a, const io::Event& b) { return a.sample < b.sample; });
}

// The bridged runs of non-finite input, for the summary: "; bridged in 2
// runs, the last finite values held: at 12.34 s, 3 samples; at 50.00 s, 1
// sample" (the first five, then how many more).
std::string bridged_clause(std::span<const pipeline::LinkGap> gaps, double fs) {
  if (gaps.empty()) return "";
  constexpr std::size_t shown = 5;
  std::string text = gaps.size() == 1 ? " (bridged, the last finite values held: "
                                      : " (bridged in " + std::to_string(gaps.size()) + " runs, the last finite values held: ";
  for (std::size_t i = 0; i < std::min(shown, gaps.size()); ++i) {
    char at[80];
    std::snprintf(at, sizeof at, "%sat %.2f s, %zu sample%s", i ? "; " : "", static_cast<double>(gaps[i].first) / fs,
                  gaps[i].count, gaps[i].count == 1 ? "" : "s");
    text += at;
  }
  if (gaps.size() > shown) text += "; and " + std::to_string(gaps.size() - shown) + " more";
  return text + ")";
}

// The whole-band rule (the benchmark notes): the octave band from 1 Hz to
// fs/2 where the DNF's output gains most over its input, after the warm-up.
std::string worst_band_sentence(const pipeline::CleanedRecording& cleaned, std::size_t skip, nlohmann::json& figures) {
  // The instants both columns hold (a gap the chain restarted after is NaN in every column).
  const auto& input = pipeline::column(cleaned.output, dnf::signal_column);
  const auto& output = pipeline::column(cleaned.output, dnf::dnf_column);
  std::vector<double> in, out;
  for (std::size_t i = skip; i < input.size(); ++i) {
    if (std::isfinite(input[i]) && std::isfinite(output[i])) {
      in.push_back(input[i]);
      out.push_back(output[i]);
    }
  }
  const auto bands = dsp::octave_band_changes(in, out, cleaned.output.fs);
  const auto* worst = dsp::worst_band(bands);
  figures["worst_band"] = nullptr;
  if (!worst) return " Octave bands: not measured (under 4 s after the warm-up).";
  figures["worst_band"] = {{"low_hz", worst->low}, {"high_hz", worst->high}, {"change_db", worst->change_db()}};
  char text[200];
  std::snprintf(text, sizeof text, " Octave bands 1-%g Hz: the worst, %g-%g Hz, %+.1f dB against the input (%s).",
                cleaned.output.fs / 2, worst->low, worst->high, worst->change_db(),
                worst->change_db() > 0.5 ? "WARNING: the output adds power there" : "none gains more than 0.5 dB: ok");
  return text;
}

// The guard's readings over the run, as the prose gives them.
nlohmann::json guard_figures(const dnf::SignalGuard& guard) {
  const auto r = guard.overall();
  return {{"enabled", guard.config().enabled},
          {"below_hz", guard.reference_highpass()},
          {"counted", guard.counted()},
          {"snr_db", r.snr_db},
          {"snr", r.snr_text()},
          {"applied", r.applied},
          {"held_back", guard.held_back_share()},
          {"loss_db", r.loss_db},
          {"added", r.added},
          {"harm", r.harm()},
          {"summary", dnf::guard_summary(guard)}};
}

// What one cleaned channel did: the line `clean` prints, and its figures
// (`figures`, given the channel's names, gains the rest: --json).
std::string channel_summary(const std::string& what, const pipeline::Chain& chain, const pipeline::CleanedRecording& cleaned,
                            const std::string& loaded_from, nlohmann::json& figures) {
  const auto& config = chain.config().canceller;
  const double fs = config.fs;
  const std::size_t n = cleaned.output.samples();
  // Noise-band figures on the signal and DNF columns.
  const std::size_t skip = std::min(n, config.dnf.warmup);
  // The two estimates at once: a summary after the run is time the run's
  // cores otherwise spend idle.
  auto before_estimate = std::async(std::launch::async, [&] {
    return noise_band_power(pipeline::column(cleaned.output, dnf::signal_column), fs, skip);
  });
  const double after = noise_band_power(pipeline::column(cleaned.output, dnf::dnf_column), fs, skip);
  const double before = before_estimate.get();
  const std::string harm =
      cleaned.guard ? " " + dnf::guard_summary(*cleaned.guard) : " Do-no-harm guard: none (it needs the pre-filter).";
  char band[300];
  if (std::isfinite(before) && std::isfinite(after) && before > 0) {
    // (For --json: this branch's figures are numbers, the others say why not.)
    std::snprintf(band, sizeof band, "Noise-band (5-%g Hz) power after the warm-up: %.3e before, %.3e after the DNF (%+.1f dB)",
                  std::min(125.0, fs / 2), before, after, 10 * std::log10(after / before));
  } else if (n <= skip) {
    // The estimates need a second of samples after the warm-up (dsp::noise_band_power).
    std::snprintf(band, sizeof band, "Noise band not scored: the recording ends before the warm-up does (%.1f s)",
                  static_cast<double>(config.dnf.warmup) / fs);
  } else if (std::isfinite(before) && std::isfinite(after)) {
    std::snprintf(band, sizeof band, "Noise band not scored: the signal has no power in it after the warm-up");
  } else {
    std::snprintf(band, sizeof band, "Noise band not scored: less than 1 s of finite samples after the warm-up (%.1f s)",
                  static_cast<double>(skip) / fs);
  }
  const bool scored = std::isfinite(before) && std::isfinite(after) && before > 0;
  auto gaps = nlohmann::json::array();
  for (const auto& g : cleaned.nonfinite_gaps) {
    gaps.push_back({{"first", g.first}, {"at_s", static_cast<double>(g.first) / fs}, {"samples", g.count}});
  }
  figures.update({{"samples", n},
                  {"fs", fs},
                  {"seconds", static_cast<double>(n) / fs},
                  {"taps", config.dnf.taps},
                  {"layers", config.dnf.layers},
                  {"delay", cleaned.delay},
                  {"loaded_from", loaded_from.empty() ? nlohmann::json(nullptr) : nlohmann::json(loaded_from)},
                  {"noise_band",
                   {{"low_hz", 5.0},
                    {"high_hz", std::min(125.0, fs / 2)},
                    {"before", scored ? nlohmann::json(before) : nlohmann::json(nullptr)},
                    {"after", scored ? nlohmann::json(after) : nlohmann::json(nullptr)},
                    {"change_db", scored ? nlohmann::json(10 * std::log10(after / before)) : nlohmann::json(nullptr)},
                    {"not_scored", scored ? nlohmann::json(nullptr) : nlohmann::json(std::string(band))}}},
                  {"divergences", cleaned.divergences},
                  {"nonfinite_samples", cleaned.nonfinite},
                  {"bridged_gaps", std::move(gaps)},
                  {"guard", cleaned.guard ? guard_figures(*cleaned.guard) : nlohmann::json(nullptr)}});
  char text[2000];
  std::snprintf(text, sizeof text,
                "%s: %zu samples (%.1f s at %g Hz), DNF %zu taps, %zu layers, delay %zu samples%s%s. %s. "
                "Divergence events %zu, non-finite samples %zu%s.%s",
                what.c_str(), n, static_cast<double>(n) / fs, fs, config.dnf.taps, config.dnf.layers, cleaned.delay,
                loaded_from.empty() ? "" : ", settings and weights from ", loaded_from.c_str(), band,
                cleaned.divergences, cleaned.nonfinite, bridged_clause(cleaned.nonfinite_gaps, fs).c_str(), harm.c_str());
  return text + worst_band_sentence(cleaned, skip, figures);
}

// The speed, said and into `figures`.
std::string timing(std::chrono::steady_clock::time_point start, std::size_t samples, nlohmann::json& figures) {
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  figures["wall_s"] = seconds;
  figures["samples_per_s"] = static_cast<double>(samples) / seconds;
  char text[100];
  std::snprintf(text, sizeof text, " %.2f s wall time, %.0f samples/s.", seconds, static_cast<double>(samples) / seconds);
  return text;
}

// Rows a block of a streamed text table holds: large enough that handing
// blocks between threads costs nothing beside the chain, small enough to
// stay in the caches' reach (2 x 32768 rows x 4 columns x 8 bytes).
constexpr std::size_t kBlockRows = std::size_t{1} << 15;

// The input of clean_one a block of rows at a time. A text table with its
// rate given (--fs) is read as it is cleaned: the next block on another
// thread while the chain cleans this one (reading 30 minutes at 500 Hz took
// 0.2 s of 2.4). Any other input, and a table whose rate its time column
// gives (from its whole span), is loaded whole: one block.
class InputBlocks {
 public:
  InputBlocks(const fs::path& file, std::optional<double> fs, const io::ReadOptions& read) {
    if (io::file_kind(file) == io::FileKind::text && fs) {
      table_.emplace(file);
      fs_ = *fs;
    } else {
      auto loaded = load_recording(file, fs, read);
      fs_ = loaded.fs;
      whole_ = std::move(loaded.data);
    }
  }
  [[nodiscard]] double fs() const noexcept { return fs_; }
  [[nodiscard]] bool streamed() const noexcept { return table_.has_value(); }
  /// The next block into `into`; false at the end.
  bool read(io::Recording& into) {
    if (!table_) {
      if (!whole_) return false;
      into = std::move(*whole_);
      whole_.reset();
      return true;
    }
    if (table_->read(block_, kBlockRows) == 0) return false;
    if (into.labels.empty()) into.labels = block_.labels();
    into.channels.swap(block_.columns);
    into.lines.swap(block_.lines);
    return true;
  }
  /// Bytes read of the table, and its size (0: unknown, or not streamed).
  [[nodiscard]] std::size_t done() const noexcept { return table_ ? table_->bytes_read() : 0; }
  [[nodiscard]] std::size_t total() const noexcept { return table_ ? table_->file_size() : 0; }

 private:
  double fs_ = 0.0;
  std::optional<io::TableReader> table_;
  io::Table block_;
  std::optional<io::Recording> whole_;
};

// Where clean_one's cleaned blocks go: a text table row by row as they come,
// any other format whole at the end. It keeps what the summary and the
// weight distances need: the signal and DNF columns (every column when the
// file is written at the end), the distances and the last counts.
class OutputBlocks {
 public:
  /// The reason in the notes of the bridged non-finite input.
  /// (EDF's annotations hold 40 characters: "gap 12345 samples (non-finite), bridged".)
  static constexpr const char* non_finite_reason = "non-finite";
  OutputBlocks(fs::path file, ChannelNaming naming, std::optional<io::StartTime> start)
      : file_(std::move(file)), text_(io::file_kind(file_) == io::FileKind::text), naming_(std::move(naming)) {
    whole_.start = start;
  }
  void add(pipeline::CleanedRecording&& block) {
    auto& out = block.output;
    if (kept_.output.labels.empty()) {
      for (std::size_t c = 0; c < out.labels.size(); ++c) {
        const auto& label = out.labels[c];
        if (label == dnf::signal_column || label == dnf::dnf_column) summary_columns_.push_back(c);
        // Other formats carry their rate and are written without the time column.
        if (!text_ && label != pipeline::time_label) whole_columns_.push_back(c);
      }
      for (const auto c : summary_columns_) kept_.output.labels.push_back(out.labels[c]);
      kept_.output.channels.resize(summary_columns_.size());
      kept_.output.fs = out.fs;
      file_labels_ = naming_.labels(out.labels);
      const auto units = naming_.units(out.labels);
      if (text_) {
        file_out_.emplace(file_);
        io::write_table_header(file_out_->stream(), file_labels_);
      } else {
        whole_.fs = out.fs;
        for (const auto c : whole_columns_) {
          whole_.labels.push_back(file_labels_[c]);
          whole_.units.push_back(units[c]);
        }
        whole_.channels.resize(whole_columns_.size());
        file_labels_ = whole_.labels;
      }
    }
    const auto notes = gap_notes(block.nonfinite_gaps, non_finite_reason);
    if (text_) {
      std::vector<const std::vector<double>*> columns;
      for (const auto& c : out.channels) columns.push_back(&c);
      io::write_table_rows(file_out_->stream(), columns, notes);
    } else {
      add_events(out.events, notes);
      for (auto& e : out.events) whole_.events.push_back({e.sample + rows_, std::move(e.text)});
      append(whole_.channels, whole_columns_, out.channels);
    }
    add_gaps(kept_.nonfinite_gaps, block.nonfinite_gaps, rows_);
    append(kept_.output.channels, summary_columns_, out.channels);
    rows_ += out.samples();
    kept_.distance_times.insert(kept_.distance_times.end(), block.distance_times.begin(), block.distance_times.end());
    kept_.distances.resize(block.distances.size());
    for (std::size_t l = 0; l < block.distances.size(); ++l) {
      kept_.distances[l].insert(kept_.distances[l].end(), block.distances[l].begin(), block.distances[l].end());
    }
    kept_.delay = block.delay;
    kept_.divergences = block.divergences;  // the chain's counts so far
    kept_.nonfinite = block.nonfinite;
    kept_.guard = std::move(block.guard);
  }
  /// Writes the file (text: commits it); kept() stays as it is.
  void finish() {
    if (text_) {
      if (file_out_) file_out_->commit();
      return;
    }
    io::write_recording(file_, whole_);
  }
  /// The signal and DNF columns (by the chain's names) and the figures, for the summary.
  [[nodiscard]] const pipeline::CleanedRecording& kept() const noexcept { return kept_; }
  /// The labels of the file's columns.
  [[nodiscard]] const std::vector<std::string>& file_labels() const noexcept { return file_labels_; }

 private:
  static void append(std::vector<std::vector<double>>& into, std::span<const std::size_t> columns,
                     const std::vector<std::vector<double>>& from) {
    for (std::size_t k = 0; k < columns.size(); ++k) {
      const auto& c = from[columns[k]];
      into[k].insert(into[k].end(), c.begin(), c.end());
    }
  }
  fs::path file_;
  bool text_;
  ChannelNaming naming_;
  std::optional<io::AtomicFile> file_out_;
  std::vector<std::size_t> summary_columns_, whole_columns_;
  std::vector<std::string> file_labels_;
  pipeline::CleanedRecording kept_;
  io::Recording whole_;  ///< a file in another format than text, written at the end
  std::size_t rows_ = 0;
};

// What cleaning one input did: the prose `clean` prints, and its figures
// (--json, --summary): input, channels (each with its labels, output and
// figures), wall_s, samples_per_s.
struct FileSummary {
  std::string prose;
  nlohmann::json figures;
};

// The channels a one-channel run cleaned, by their labels: " (signal Cz, reference Ring)".
std::string channels_named(const nlohmann::json& figures) {
  const auto name = [](const nlohmann::json& l) { return l.is_string() ? l.get<std::string>() : std::string("(unlabelled)"); };
  std::string refs;
  for (const auto& r : figures["references"]) refs += (refs.empty() ? "" : ", ") + name(r);
  return " (signal " + name(figures["signal"]) + ", reference" + (figures["references"].size() > 1 ? "s " : " ") + refs + ")";
}

FileSummary clean_one(const CleanOptions& o, const fs::path& input, const fs::path& output, bool show_progress) {
  const auto start = std::chrono::steady_clock::now();
  InputBlocks blocks(input, o.fs, o.read);
  io::Recording block, next;
  if (!blocks.read(block)) throw std::runtime_error(input.string() + ": no data rows");
  // load_recording checks a table read whole; one read as it streams, here by its first block.
  if (blocks.streamed()) {
    io::infer_rate_from_time_column(input, block);
    check_time_column_rate(input, blocks.fs(), block.time_column_fs);
  }
  const auto cols = columns_for(o, input, block);
  nlohmann::json figures{{"output", output.string()}};
  {
    const auto labels = block.labels;
    const auto label_of = [&](std::size_t one_based) {
      return one_based >= 1 && one_based <= labels.size() ? nlohmann::json(labels[one_based - 1]) : nlohmann::json(nullptr);
    };
    figures["label"] = o.selected ? nlohmann::json(o.selected->label) : label_of(cols.signal);
    figures["signal"] = label_of(cols.signal);
    figures["references"] = nlohmann::json::array();
    for (const auto r : cols.references) figures["references"].push_back(label_of(r));
  }
  // A dnfkitd recording: its gaps are bridged or restart the chain as they
  // did live (only recordings read whole carry them: text tables have no
  // annotations).
  const auto gaps = pipeline::link_gaps(block);
  auto chain = make_chain(o, blocks.fs(), cols.references.size());
  chain.sample_weight_distances(!o.weight_distances.empty());  // only what is written
  Progress progress(show_progress && !o.quiet, input.filename().string());
  const auto in_block = [&](std::size_t done, std::size_t total) {
    if (!blocks.streamed()) progress.update(done, total);
  };
  const auto naming = naming_for(block, cols);
  OutputBlocks written(output, naming, block.start);
  std::size_t samples = 0;
  // Declared after the blocks they fill: destroyed (and so waited for) first.
  std::future<bool> reading;
  std::future<void> writing;
  for (bool more = true; more;) {
    reading = std::async(std::launch::async, [&] { return blocks.read(next); });
    const auto& signal = channel(block, cols.signal, "signal", input);
    std::vector<std::span<const double>> references;
    for (const auto r : cols.references) references.emplace_back(channel(block, r, "reference", input));
    const auto trigger = trigger_of(block, cols.trigger, input);
    auto cleaned = chain.run(signal, references, trigger, in_block, gaps);
    cleaned.output.events =
        output_events(block, naming, std::move(cleaned.output.events), chain.delay(), cleaned.output.samples());
    samples += signal.size();
    if (writing.valid()) writing.get();
    writing = std::async(std::launch::async, [&written, c = std::move(cleaned)]() mutable { written.add(std::move(c)); });
    more = reading.get();
    std::swap(block, next);
    if (blocks.streamed()) progress.update(more ? blocks.done() : blocks.total(), blocks.total());
  }
  writing.get();
  // The file is finished while the summary's spectra are estimated.
  auto finishing = std::async(std::launch::async, [&written] { written.finish(); });
  const auto summary =
      channel_summary(input.string() + " -> " + output.string() + channels_named(figures), chain, written.kept(), o.load_chain,
                      figures);
  finishing.get();
  figures["columns"] = written.file_labels();
  if (!o.weight_distances.empty()) write_weight_distances(o.weight_distances, written.kept());
  if (!o.save_chain.empty()) chain.save(o.save_chain);
  FileSummary done{summary, {{"input", input.string()}, {"channels", nlohmann::json::array({std::move(figures)})}}};
  done.prose += timing(start, samples, done.figures);
  return done;
}

// Every [[channel]] of the --config over one recording in one pass. With
// -o, one table of every channel's columns (Cz, Cz_dnf, Cz_remover, Cz_lms
// ..., Cz_reference; by the [[channel]] label where two clean one signal),
// then the trigger, on the longest of their delays; with -O DIR, one file
// per channel, STEM.LABEL.EXT, each what `--channel LABEL` writes.
FileSummary clean_channels(const CleanOptions& o, const fs::path& input, const fs::path& output, bool per_channel) {
  const auto start = std::chrono::steady_clock::now();
  const auto loaded = load_recording(input, o.fs, o.read);
  const io::Recording& in = loaded.data;
  std::vector<pipeline::ChannelInputs> inputs;
  std::vector<ChannelNaming> naming;
  const auto trigger_column = named_trigger_column(o, in);
  for (std::size_t i = 0; i < o.channels.size(); ++i) {
    const auto& spec = o.channels[i];
    const std::string where = o.config_file + ": channel[" + std::to_string(i) + "] of " + input.string();
    Columns cols{pipeline::find_channel(in.labels, spec.signal, where + ": signal") + 1, trigger_column, {}};
    pipeline::ChannelInputs ci{in.channels[cols.signal - 1], {}};
    for (const auto& r : spec.references) {
      cols.references.push_back(pipeline::find_channel(in.labels, r, where + ": reference") + 1);
      ci.references.emplace_back(in.channels[cols.references.back() - 1]);
    }
    inputs.push_back(std::move(ci));
    naming.push_back(naming_for(in, cols));
  }
  // Two channels that clean the same signal are told apart by their labels.
  for (std::size_t i = 0; i < naming.size(); ++i) {
    for (std::size_t j = 0; j < naming.size(); ++j) {
      if (i != j && naming[i].prefix == naming[j].prefix) {
        naming[i].prefix = o.channels[i].label;
        break;
      }
    }
  }
  const auto trigger = trigger_of(in, trigger_column, input);
  const auto gaps = pipeline::link_gaps(in);

  auto chains = make_chains(o, loaded.fs);
  for (auto& chain : chains) chain.sample_weight_distances(false);
  auto cleaned = pipeline::run_channels(chains, inputs, trigger, gaps, o.threads);

  std::string summary;
  auto channels = nlohmann::json::array();
  const auto stem = input.stem().string();
  for (std::size_t i = 0; i < chains.size(); ++i) {
    const auto& spec = o.channels[i];
    const auto& label = spec.label;
    const fs::path file = per_channel ? output / (stem + "." + label + "." + o.output_format) : output;
    nlohmann::json figures{{"output", file.string()}, {"label", label}, {"signal", spec.signal}, {"references", spec.references}};
    summary += channel_summary(input.string() + " [" + label + "] -> " + file.string(), chains[i], cleaned[i],
                               o.load_chain, figures) + "\n";
    if (per_channel) {
      auto& out = cleaned[i].output;
      out.events = output_events(in, naming[i], std::move(out.events), chains[i].delay(), out.samples());
      add_events(out.events, gap_notes(cleaned[i].nonfinite_gaps, OutputBlocks::non_finite_reason));
      out.units = naming[i].units(out.labels);
      out.labels = naming[i].labels(out.labels);
      out.start = in.start;
      drop_time_unless_text(out, file);
      figures["columns"] = out.labels;
      io::write_recording(file, out);
    }
    channels.push_back(std::move(figures));
  }
  if (!per_channel) {
    // One table on the longest delay: a channel whose chain lags less is
    // delayed by the difference (its first rows 0), so that every row holds
    // one instant of every channel, and the trigger (of that chain) with it.
    std::size_t longest = 0;
    for (std::size_t i = 1; i < chains.size(); ++i) {
      if (chains[i].delay() > chains[longest].delay()) longest = i;
    }
    const auto aligned = [&](const std::vector<double>& column, std::size_t i) {
      const std::size_t shift = chains[longest].delay() - chains[i].delay();
      if (shift == 0) return column;
      std::vector<double> out(column.size(), 0.0);
      std::copy(column.begin(), column.end() - static_cast<std::ptrdiff_t>(std::min(shift, column.size())),
                out.begin() + static_cast<std::ptrdiff_t>(std::min(shift, column.size())));
      return out;
    };
    io::Recording table;
    table.fs = loaded.fs;
    table.start = in.start;
    table.labels = {std::string(pipeline::time_label)};
    table.units = {"s"};
    table.channels.push_back(cleaned[0].output.channels[0]);
    for (std::size_t i = 0; i < chains.size(); ++i) {
      // Each channel's columns but time and the trigger, the reference as
      // PREFIX_reference (channels may share one).
      auto& out = cleaned[i].output;
      auto name = naming[i];
      name.reference.clear();
      const auto labels = name.labels(out.labels);
      const auto units = name.units(out.labels);
      for (std::size_t c = 0; c < out.labels.size(); ++c) {
        if (out.labels[c] == pipeline::time_label || out.labels[c] == dnf::trigger_column) continue;
        table.labels.push_back(labels[c]);
        table.units.push_back(units[c]);
        table.channels.push_back(aligned(out.channels[c], i));
      }
    }
    table.labels.emplace_back(dnf::trigger_column);
    table.units.push_back(naming[longest].trigger_unit);
    table.channels.push_back(cleaned[longest].output.channels[chains[longest].canceller().trigger_index() + 1]);
    table.events = output_events(in, naming[longest], std::move(cleaned[longest].output.events),
                                 chains[longest].delay(), table.samples());
    // One note per run of rows where any channel was bridged (the summary
    // names the channel), each channel's on its rows of the table: EDF's
    // annotations hold 40 characters.
    std::vector<pipeline::LinkGap> bridged;
    for (std::size_t i = 0; i < chains.size(); ++i) {
      add_gaps(bridged, cleaned[i].nonfinite_gaps, chains[longest].delay() - chains[i].delay());
    }
    add_events(table.events, gap_notes(bridged, OutputBlocks::non_finite_reason));
    drop_time_unless_text(table, output);
    for (auto& c : channels) c["columns"] = table.labels;
    io::write_recording(output, table);
  }
  if (!o.save_chain.empty()) {
    std::vector<std::string> labels;
    std::vector<const dnf::NoiseCanceller*> running;
    for (std::size_t i = 0; i < chains.size(); ++i) {
      labels.push_back(o.channels[i].label);
      running.push_back(&chains[i].canceller());
    }
    pipeline::save_chains(o.save_chain, labels, running);
  }
  FileSummary done{summary + input.string() + ": " + std::to_string(chains.size()) + " channels in one pass.",
                   {{"input", input.string()}, {"channels", std::move(channels)}}};
  done.prose += timing(start, in.samples() * chains.size(), done.figures);
  return done;
}

// The run's figures as one JSON document (docs/cleaning.md): on stdout
// with --json, into --summary's file (atomically). `files` in input order.
void write_json_summary(const CleanOptions& o, const std::vector<nlohmann::json>& files,
                        const std::vector<std::string>& failures) {
  if (!o.json && o.summary_file.empty()) return;
  const nlohmann::json doc{{"files", files}, {"cleaned", files.size()}, {"of", o.inputs.size()}, {"failures", failures}};
  const auto text = doc.dump(2);
  if (o.json) std::printf("%s\n", text.c_str());
  if (!o.summary_file.empty()) {
    io::AtomicFile out(o.summary_file);
    out.stream() << text << '\n';
    out.commit();
  }
}

// A file clean writes after the cleaning (the summary, an EDF, the saved
// chain) is checked before it: a folder that is not there is bad usage,
// not an error after minutes of work.
void check_folder_of(const std::string& file, const char* flag) {
  if (file.empty()) return;
  const auto folder = fs::path(file).parent_path();
  if (folder.empty() || fs::is_directory(folder)) return;
  throw CLI::ValidationError(flag, file + ": the folder " + folder.string() +
                                       (fs::exists(folder) ? " is not a folder" : " does not exist"));
}

int run_clean(CleanOptions& o) {
  read_config(o);
  check_folder_of(o.output, "-o");
  check_folder_of(o.summary_file, "--summary");
  check_folder_of(o.save_chain, "--save-chain");
  check_folder_of(o.weight_distances, "--weight-distances");
  if (!o.read.stream.empty()) {
    for (const auto& input : o.inputs) {
      if (io::file_kind(input) != io::FileKind::xdf) {
        throw CLI::ValidationError("--stream", input + ": not an XDF file; --stream chooses a stream of an XDF recording");
      }
    }
  }
  if (o.inputs.size() > 1 && o.output_dir.empty()) {
    throw CLI::ValidationError("several inputs need -O OUTDIR (one output per input)");
  }
  if (o.output.empty() == o.output_dir.empty()) throw CLI::ValidationError("give exactly one of -o OUTPUT and -O OUTDIR");
  const bool all_channels = !o.channels.empty();
  if (all_channels && !o.weight_distances.empty()) {
    throw CLI::ValidationError("--weight-distances", "names one file: use it with --channel LABEL");
  }
  if (!o.output.empty()) {
    const auto summary = all_channels ? clean_channels(o, o.inputs.front(), o.output, false)
                                      : clean_one(o, o.inputs.front(), o.output, true);
    if (!o.json) std::printf("%s\n", summary.prose.c_str());
    write_json_summary(o, {summary.figures}, {});
    return 0;
  }
  if (fs::exists(o.output_dir) && !fs::is_directory(o.output_dir)) {
    throw CLI::ValidationError("--output-dir", o.output_dir + ": exists and is not a folder");
  }
  if (!o.weight_distances.empty() || (!o.save_chain.empty() && !(all_channels && o.inputs.size() == 1))) {
    throw CLI::ValidationError("--weight-distances and --save-chain name one file: use them with -o, one input at a time");
  }
  // One output per input name: two inputs with the same stem would overwrite each other.
  std::vector<std::string> stems;
  for (const auto& in : o.inputs) stems.push_back(fs::path(in).stem().string());
  std::sort(stems.begin(), stems.end());
  if (const auto dup = std::adjacent_find(stems.begin(), stems.end()); dup != stems.end()) {
    throw CLI::ValidationError("two inputs are named '" + *dup + "': their outputs in " + o.output_dir +
                               " would overwrite each other");
  }
  fs::create_directories(o.output_dir);
  std::atomic<std::size_t> next{0};
  std::mutex lock;
  std::vector<std::string> failures;
  std::vector<std::optional<nlohmann::json>> figures(o.inputs.size());
  const auto worker = [&] {
    for (std::size_t i; (i = next++) < o.inputs.size();) {
      const fs::path in = o.inputs[i];
      const fs::path outp = fs::path(o.output_dir) / (in.stem().string() + "." + o.output_format);
      try {
        auto summary = all_channels ? clean_channels(o, in, o.output_dir, true) : clean_one(o, in, outp, false);
        std::lock_guard g(lock);
        figures[i] = std::move(summary.figures);
        if (o.json) continue;
        std::printf("%s\n", summary.prose.c_str());
        std::fflush(stdout);
      } catch (const std::exception& e) {
        std::lock_guard g(lock);
        failures.push_back(e.what());
        std::fprintf(stderr, "dnfkit clean: %s\n", e.what());
      }
    }
  };
  std::vector<std::thread> pool;
  for (unsigned j = 0; j < std::max(1u, o.jobs); ++j) pool.emplace_back(worker);
  for (auto& t : pool) t.join();
  if (!failures.empty()) {
    std::fprintf(stderr, "dnfkit clean: %zu of %zu files failed:\n", failures.size(), o.inputs.size());
    for (const auto& f : failures) std::fprintf(stderr, "  %s\n", f.c_str());
  }
  std::vector<nlohmann::json> files;
  for (auto& f : figures) {
    if (f) files.push_back(std::move(*f));
  }
  if (o.inputs.size() > 1) {
    // The batch's last line (on stderr beside --json's document).
    std::fprintf(o.json ? stderr : stdout, "%zu of %zu files cleaned\n", files.size(), o.inputs.size());
  }
  write_json_summary(o, files, failures);
  return failures.empty() ? 0 : 1;
}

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

nlohmann::json clean_file(const std::filesystem::path& input, const std::filesystem::path& output,
                          const std::filesystem::path& config, std::size_t threads) {
  CleanOptions o;
  o.inputs = {input.string()};
  o.output = output.string();
  o.config_file = config.string();
  o.quiet = true;
  o.threads = threads;
  read_config(o);
  auto summary = o.channels.empty() ? clean_one(o, input, output, false) : clean_channels(o, input, output, false);
  return std::move(summary.figures);
}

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
