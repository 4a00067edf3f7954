// `dnfkit p300-benchmark`: the semi-synthetic P300 benchmark on the real
// ring-electrode recordings. A known P300-like waveform goes into each
// recording (inner channel, and alpha times it into the ring channel);
// the chain cleans it; the paper's SNR improvement per recording, its mean
// +- sd and paired tests, and how much of the P300 peak each filter keeps,
// are printed and written as a report.
//
// The kept peak is measured without the background EEG: the chain runs a
// second time on the recording without the waveform, and the difference of
// the two outputs is what the filter let through of the P300 (the DNF is
// nonlinear and adapts, so the waveform cannot be filtered on its own).

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include "analysis.hpp"
#include "dnfkit/io/xml.hpp"
#include "dnfkit/io/recording.hpp"
#include "dnfkit/pipeline/chain.hpp"
#include "commands.hpp"
#include "dnfkit/datasets/semi_synthetic.hpp"
#include "dnfkit/dsp/evoked.hpp"
#include "report.hpp"
#include "snr_summary.hpp"

namespace dnfkit::tools {
namespace {

namespace fs = std::filesystem;

struct BenchmarkOptions {
  std::string datasets = kSharedDatasets, report, json_file;
  double alpha = 0.1, band_high = 125.0;
  std::uint64_t seed = 1;
  std::optional<double> learning_rate;
  bool json = false;
};

// The compared outputs: the input, the DNF and the reported baselines.
const std::vector<std::string_view>& compared() { return dnf::compared_columns(); }

// Largest value of the average between 0.2 and 0.45 s: the P300 peak.
double peak(const std::vector<double>& average, double fs) {
  const auto from = static_cast<std::size_t>(0.2 * fs), to = static_cast<std::size_t>(0.45 * fs);
  return *std::max_element(average.begin() + static_cast<std::ptrdiff_t>(from),
                           average.begin() + static_cast<std::ptrdiff_t>(to));
}

std::vector<double> difference(const std::vector<double>& a, const std::vector<double>& b) {
  std::vector<double> d(a.size());
  for (std::size_t i = 0; i < a.size(); ++i) d[i] = a[i] - b[i];
  return d;
}

int run_benchmark(const BenchmarkOptions& o) {
  const fs::path folder = fs::path(o.datasets) / "ring-eeg";
  if (!fs::is_directory(folder)) {
    throw std::runtime_error(folder.string() + " not found: the benchmark needs the real recordings (see the README)");
  }
  const auto files = io::files_in(folder, ".tsv");
  if (files.empty()) throw std::runtime_error(folder.string() + ": no .tsv recordings");

  const double fs = 250.0;  // the data set's rate (its README)
  auto config = dnf::CancellerConfig::defaults_for(fs);
  if (o.learning_rate) config.dnf.learning_rate = *o.learning_rate;
  config.validate();
  const double start = std::ceil(static_cast<double>(config.dnf.warmup) / fs);
  const dsp::PaperSnrConfig snr_config{.evoked = {.fs = fs, .start = start}, .band_low = 5.0, .band_high = o.band_high};

  std::vector<SnrRecording> rows;
  std::vector<std::vector<double>> kept(compared().size());  // [filter][recording]
  std::vector<ReportRecording> report;
  for (std::size_t f = 0; f < files.size(); ++f) {
    const auto rec = load_recording(files[f], fs);
    const auto inner = finite_column(rec, 1, "inner"), outer = finite_column(rec, 2, "outer");
    const auto semi = datasets::add_evoked_potentials(
        inner, outer, {.fs = fs, .alpha = o.alpha, .first_onset = start, .seed = o.seed + f});
    auto with = pipeline::clean({config}, semi.inner, semi.outer, semi.trigger);
    const auto without = pipeline::clean({config}, inner, outer, semi.trigger);
    const auto& trigger = pipeline::column(with.output, dnf::trigger_column);
    SnrRecording row{files[f].filename().string(), {}};
    const auto truth = dnf::clean_as_output(semi.evoked, config);
    const double truth_peak = peak(dsp::paper_evoked(truth, trigger, snr_config.evoked).average, fs);
    for (std::size_t k = 0; k < compared().size(); ++k) {
      const auto& x = pipeline::column(with.output, compared()[k]);
      row.columns.push_back(dsp::paper_snr(x, trigger, snr_config));
      const auto through = difference(x, pipeline::column(without.output, compared()[k]));
      kept[k].push_back(peak(dsp::paper_evoked(through, trigger, snr_config.evoked).average, fs) / truth_peak);
    }
    rows.push_back(std::move(row));
    report.push_back({files[f].filename().string(), std::move(with.output), std::move(with.distance_times),
                      std::move(with.distances)});
  }
  const auto summary = summarise_snr(pipeline::labels_of(compared()), rows, snr_config);

  char line[256];
  std::string text = "Semi-synthetic P300 benchmark: " + std::to_string(files.size()) + " recordings of " +
                     folder.string() + "\n";
  std::snprintf(line, sizeof line,
                "P300-like waveform (10 uV peak at 300 ms) every 7-13 s after %g s, alpha %g into the ring channel, "
                "seed %llu; `dnfkit clean` defaults (DNF learning rate %g)\n\n",
                start, o.alpha, static_cast<unsigned long long>(o.seed), config.dnf.learning_rate);
  text += line;
  text += snr_text(summary);
  text += "\nP300 peak kept (peak of the averaged output difference with/without the waveform, over the peak of the "
          "waveform through the pre-filter):\n";
  std::snprintf(line, sizeof line, "%-32s", "recording");
  text += line;
  for (const auto output : compared()) {
    std::snprintf(line, sizeof line, " %8s",
                  output == dnf::signal_column ? "inner" : std::string(output).c_str());
    text += line;
  }
  std::snprintf(line, sizeof line, "\n");
  text += line;
  const auto percent_row = [&](const std::string& name, const auto& value_of) {
    std::snprintf(line, sizeof line, "%-32s", name.c_str());
    text += line;
    for (std::size_t k = 0; k < compared().size(); ++k) {
      std::snprintf(line, sizeof line, " %7.1f%%", 100 * value_of(k));
      text += line;
    }
    text += "\n";
  };
  for (std::size_t r = 0; r < rows.size(); ++r) percent_row(rows[r].name, [&](std::size_t k) { return kept[k][r]; });
  percent_row("mean", [&](std::size_t k) { return dsp::mean(kept[k]); });
  // The paper's two figures: the DNF's (column 1) and LMS's.
  const auto lms = static_cast<std::size_t>(std::find(compared().begin(), compared().end(), "lms") - compared().begin());
  const double dnf_gain = dsp::mean(summary.improvement[1]);
  const double lms_gain = lms < compared().size() ? dsp::mean(summary.improvement[lms]) : std::nan("");
  std::snprintf(line, sizeof line,
                "\nagainst the paper (its own data: DNF %+.1f +- 2.8 dB, LMS %+.1f +- 1.3 dB, DNF keeps ~75%% of the "
                "peak):\n  DNF %+.2f dB (%+.2f dB vs the paper), LMS %+.2f dB (%+.2f dB), DNF keeps %.1f%% of the peak "
                "(%+.1f points)\n",
                4.1, 1.8, dnf_gain, dnf_gain - 4.1, lms_gain, lms_gain - 1.8, 100 * dsp::mean(kept[1]),
                100 * dsp::mean(kept[1]) - 75.0);
  text += line;
  std::fputs(text.c_str(), stdout);

  if (o.json || !o.json_file.empty()) {
    auto j = snr_json(summary);
    j["alpha"] = o.alpha;
    j["seed"] = o.seed;
    j["learning_rate"] = config.dnf.learning_rate;
    for (std::size_t k = 0; k < compared().size(); ++k) j["peak_kept"][std::string(compared()[k])] = kept[k];
    write_text(o.json_file, j.dump(2) + "\n");
  }
  if (!o.report.empty()) {
    std::ostringstream html;
    html << "<h2>Semi-synthetic benchmark</h2>\n<pre>" << io::xml_escape(text) << "</pre>\n";
    write_report(o.report, report,
                 {.title = "dnfkit semi-synthetic P300 benchmark", .start = start, .band_low = 5.0,
                  .band_high = o.band_high, .extra_html = html.str()});
    std::printf("wrote %s/index.html\n", o.report.c_str());
  }
  return 0;
}

}  // namespace

Action add_p300_benchmark_command(CLI::App& app) {
  auto o = std::make_shared<BenchmarkOptions>();
  auto* cmd = app.add_subcommand("p300-benchmark",
                                 "Semi-synthetic P300 benchmark on the real ring-electrode recordings: SNR table and report");
  cmd->add_option("--datasets", o->datasets, "Folder of the shared data sets (default ../shared/datasets)");
  cmd->add_option("--alpha", o->alpha, "Fraction of the P300 in the ring channel (default 0.1)");
  cmd->add_option("--seed", o->seed, "Seed of the trigger times (recording i uses seed + i)");
  cmd->add_option("--band-high", o->band_high, "Upper edge of the noise band in Hz (default 125; the published script 100)");
  cmd->add_option("--eta,--learning-rate", o->learning_rate, "DNF learning rate (default: `dnfkit clean`'s)");
  cmd->add_option("--report", o->report, "Write the report into this folder");
  cmd->add_flag("--json", o->json, "Also print the numbers as JSON");
  cmd->add_option("--json-file", o->json_file, "Write the JSON to this file");
  return [o] { return run_benchmark(*o); };
}

}  // namespace dnfkit::tools
