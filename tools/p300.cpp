// `dnfkit p300`: the event-related average of one column, in the DNF
// paper's form (1 s windows from every trigger sample above 0.5, no
// baseline, no rejection) or with MNE-Python's Epochs conventions.

#include <cstdio>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>

#include "analysis.hpp"
#include "commands.hpp"
#include "dnfkit/dsp/epochs.hpp"
#include "dnfkit/dsp/evoked.hpp"
#include "dnfkit/dsp/format.hpp"

namespace dnfkit::tools {
namespace {

struct P300Options {
  std::string file, column, mode = "paper", baseline = ":0", output;
  std::optional<std::string> trigger_column;
  std::optional<double> fs, reject;
  double tmin = -0.2, tmax = 0.5, start = 0.0, window = 1.0, threshold = 0.5;
  bool drop_incomplete = false, json = false;
};

std::optional<dsp::Baseline> parse_baseline(const std::string& text) {
  if (text == "none") return std::nullopt;
  const auto colon = text.find(':');
  if (colon == std::string::npos) throw std::runtime_error("--baseline '" + text + "': expected START:END or none");
  const auto side = [&](const std::string& s) -> std::optional<double> {
    if (s.empty()) return std::nullopt;
    std::size_t used = 0;
    double v = 0;
    try {
      v = std::stod(s, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    if (used != s.size()) throw std::runtime_error("--baseline '" + text + "': '" + s + "' is not a number");
    return v;
  };
  return dsp::Baseline{side(text.substr(0, colon)), side(text.substr(colon + 1))};
}

// Rising edges through the threshold at or after `from`: MNE's events from
// a stim channel (each onset once).
std::vector<std::int64_t> rising_edges(const std::vector<double>& trigger, double threshold, std::size_t from) {
  std::vector<std::int64_t> events;
  for (std::size_t i = from; i < trigger.size(); ++i) {
    if (trigger[i] > threshold && (i == 0 || trigger[i - 1] <= threshold)) events.push_back(static_cast<std::int64_t>(i));
  }
  return events;
}

int run_p300(const P300Options& o) {
  const auto rec = load_recording(o.file, o.fs);
  const auto index = column_index(rec, o.column, "signal");
  const auto x = finite_column(rec, index, "signal");
  const auto trigger = trigger_signal(rec, o.trigger_column);
  const std::string where = o.file + ": ";
  nlohmann::json j{{"file", o.file}, {"column", rec.data.labels.at(index)}, {"fs", rec.fs}, {"mode", o.mode}};
  std::vector<double> times, average;
  std::size_t used = 0, rejected = 0, incomplete = 0;
  if (o.mode == "paper") {
    const dsp::PaperEvokedConfig c{.fs = rec.fs, .start = o.start, .window = o.window, .threshold = o.threshold,
                                   .drop_incomplete = o.drop_incomplete};
    dsp::PaperEvoked e;
    try {
      e = dsp::paper_evoked(x, trigger, c);
    } catch (const dsp::IncompleteEpoch& error) {
      throw std::runtime_error(where + error.what() + "; pass --drop-incomplete to leave such epochs out");
    }
    times = std::move(e.times);
    average = std::move(e.average);
    used = e.used;
    incomplete = e.incomplete;
    j["start"] = o.start;
    j["window"] = o.window;
  } else {
    const dsp::EpochConfig c{.fs = rec.fs, .tmin = o.tmin, .tmax = o.tmax, .baseline = parse_baseline(o.baseline),
                             .reject_peak_to_peak = o.reject};
    const auto events = rising_edges(trigger, o.threshold, static_cast<std::size_t>(o.start * rec.fs));
    const std::span<const double> channel[] = {x};
    auto e = dsp::average_epochs(channel, events, c);
    if (e.out_of_range && !o.drop_incomplete) {
      throw std::runtime_error(where + std::to_string(e.out_of_range) + " of " + std::to_string(events.size()) +
                               " epochs (" + dsp::format_number(o.tmin) + " .. " + dsp::format_number(o.tmax) +
                               " s) run past the ends of the data; pass --drop-incomplete to leave them out");
    }
    times = std::move(e.times);
    average = std::move(e.average.front());
    used = e.used;
    rejected = e.rejected;
    incomplete = e.out_of_range;
    j["tmin"] = o.tmin;
    j["tmax"] = o.tmax;
    j["baseline"] = o.baseline;
    j["reject"] = o.reject ? nlohmann::json(*o.reject) : nlohmann::json(nullptr);
    j["events"] = events;
  }
  if (used == 0) {
    throw std::runtime_error(where + "no epoch to average (" + std::to_string(rejected) + " rejected, " +
                             std::to_string(incomplete) + " past the end; trigger threshold " +
                             dsp::format_number(o.threshold) + ")");
  }
  j["epochs_used"] = used;
  j["epochs_rejected"] = rejected;
  j["epochs_incomplete"] = incomplete;
  std::string text;
  if (o.json) {
    j["times"] = times;
    j["average"] = average;
    text = j.dump() + "\n";
  } else {
    char line[96];
    std::snprintf(line, sizeof line, "# %zu epochs used, %zu rejected, %zu incomplete\ntime\taverage", used, rejected,
                  incomplete);
    text = two_column_text(line, times, average);
  }
  write_text(o.output, text);
  return 0;
}

}  // namespace

Action add_p300_command(CLI::App& app) {
  auto o = std::make_shared<P300Options>();
  auto* cmd = app.add_subcommand("p300", "Event-related average (the DNF paper's analysis or MNE's Epochs)");
  cmd->add_option("file", o->file, "Recording (text, audio, EDF/BDF)")->required()->check(CLI::ExistingFile);
  cmd->add_option("--column", o->column, "Column label (Cz_dnf), 1-based number, or the chain's name in a file of one cleaned channel (dnf)")->required();
  cmd->add_option("--trigger-column", o->trigger_column,
                  "Trigger column label or number (default: 'trigger', else the file's events)");
  cmd->add_option("--fs", o->fs, "Sampling rate in Hz (text files without a time column)")->check(CLI::PositiveNumber);
  cmd->add_option("--mode", o->mode, "paper: 1 s windows from every trigger sample > 0.5, no baseline; "
                                     "mne: MNE Epochs on the trigger's rising edges")
      ->check(CLI::IsMember({"paper", "mne"}));
  cmd->add_option("--start", o->start, "Ignore triggers in the first S seconds (default 0)")->check(CLI::NonNegativeNumber);
  cmd->add_option("--window", o->window, "paper: window length in s (default 1)")->check(CLI::PositiveNumber);
  cmd->add_option("--tmin", o->tmin, "mne: epoch start in s (default -0.2)");
  cmd->add_option("--tmax", o->tmax, "mne: epoch end in s, included (default 0.5)");
  cmd->add_option("--baseline", o->baseline, "mne: START:END in s, empty side = epoch edge, or none (default :0)");
  cmd->add_option("--reject", o->reject, "mne: reject epochs whose peak-to-peak exceeds this (volts)")
      ->check(CLI::PositiveNumber);
  cmd->add_option("--threshold", o->threshold, "Trigger threshold (default 0.5)");
  cmd->add_flag("--drop-incomplete", o->drop_incomplete, "Leave out epochs that run past the data (default: error)");
  cmd->add_flag("--json", o->json, "JSON with times, average and epoch counts");
  cmd->add_option("-o,--output", o->output, "Write to this file (default standard output)");
  return [o] { return run_p300(*o); };
}

}  // namespace dnfkit::tools
