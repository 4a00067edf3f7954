// `dnfkit snr`: the DNF paper's SNR (thesis eq. 7.19) of each output column
// of cleaned recordings, the improvement of each filter over the inner
// signal, and paired tests over the recordings.

#include <memory>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include "analysis.hpp"
#include "commands.hpp"
#include "dnfkit/pipeline/chain.hpp"
#include "snr_summary.hpp"

namespace dnfkit::tools {
namespace {

struct SnrOptions {
  std::vector<std::string> files;
  std::vector<std::string> columns = pipeline::labels_of(dnf::compared_columns());
  std::string band = "5:125", output, channel;
  std::optional<std::string> trigger_column;
  std::optional<double> fs;
  std::optional<double> start;  ///< default: the default chain's warm-up, as `report`
  bool drop_incomplete = false, json = false;
};

dsp::PaperSnrConfig snr_config(const SnrOptions& o, double fs, double start) {
  const auto [low, high] = parse_range(o.band, "--band");
  return {.evoked = {.fs = fs, .start = start, .drop_incomplete = o.drop_incomplete}, .band_low = low, .band_high = high};
}

int run_snr(const SnrOptions& o) {
  std::vector<SnrRecording> recordings;
  dsp::PaperSnrConfig config;
  std::vector<LoadedRecording> loaded;
  // One start for every file, as `report` takes it: the longest default warm-up.
  double start = 0.0;
  for (const auto& file : o.files) {
    loaded.push_back(load_recording(file, o.fs));
    loaded.back().channel = o.channel;
    start = std::max(start, default_warmup_seconds(loaded.back().fs));
  }
  if (o.start) start = *o.start;
  for (std::size_t f = 0; f < o.files.size(); ++f) {
    const auto& file = o.files[f];
    const auto& rec = loaded[f];
    const auto trigger = trigger_signal(rec, o.trigger_column);
    config = snr_config(o, rec.fs, start);
    SnrRecording row{file, {}};
    for (const auto& spec : o.columns) {
      const auto index = column_index(rec, spec, "output");
      const auto x = finite_column(rec, index, "output");
      try {
        row.columns.push_back(dsp::paper_snr(x, trigger, config));
      } catch (const dsp::IncompleteEpoch& e) {
        throw std::runtime_error(file + ": " + e.what() + "; pass --drop-incomplete to leave such epochs out");
      } catch (const std::invalid_argument& e) {
        throw std::runtime_error(file + ": column '" + spec + "': " + e.what());
      }
    }
    recordings.push_back(std::move(row));
  }
  const auto summary = summarise_snr(o.columns, std::move(recordings), config);
  write_text(o.output, o.json ? snr_json(summary).dump(2) + "\n" : snr_text(summary));
  return 0;
}

}  // namespace

Action add_snr_command(CLI::App& app) {
  auto o = std::make_shared<SnrOptions>();
  auto* cmd = app.add_subcommand("snr", "SNR of the DNF paper (eq. 7.19) per recording and output column, with paired tests");
  cmd->add_option("files", o->files, "Cleaned recordings (as `dnfkit clean` writes them)")->required()->check(CLI::ExistingFile);
  cmd->add_option("--fs", o->fs, "Sampling rate in Hz (text files without a time column)")->check(CLI::PositiveNumber);
  cmd->add_option("--columns", o->columns, "Columns to score; the first is the baseline (default signal dnf lms laplace)")
      ->delimiter(',');
  cmd->add_option("--channel", o->channel,
                  "The cleaned channel whose columns --columns' names choose in files of several (Cz: signal is Cz, "
                  "dnf is Cz_dnf); default the only one");
  cmd->add_option("--trigger-column", o->trigger_column, "Trigger column (default 'trigger', else the file's events)");
  cmd->add_option("--band", o->band, "Noise band LOW:HIGH in Hz (default 5:125, the thesis; the published script used 5:100)");
  cmd->add_option("--start", o->start, "Seconds skipped at the start (default: the default chain's warm-up, as report)")
      ->check(CLI::NonNegativeNumber);
  cmd->add_flag("--drop-incomplete", o->drop_incomplete, "Leave out epochs that run past the data (default: error)");
  cmd->add_flag("--json", o->json, "JSON instead of a table");
  cmd->add_option("-o,--output", o->output, "Write to this file (default standard output)");
  return [o] { return run_snr(*o); };
}

}  // namespace dnfkit::tools
