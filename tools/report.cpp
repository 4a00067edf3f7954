// `dnfkit report DIR [--from CLEANED...]`: figures and an HTML page of
// cleaned recordings (without --from: a simulated recording, cleaned here).

#include "report.hpp"

#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <memory>
#include <optional>
#include <random>
#include <sstream>

#include "analysis.hpp"
#include "commands.hpp"
#include "dnfkit/datasets/simulator.hpp"
#include "dnfkit/dsp/welch.hpp"
#include "dnfkit/io/table.hpp"
#include "plot.hpp"
#include "snr_summary.hpp"

namespace dnfkit::tools {

namespace fs = std::filesystem;

namespace {

constexpr const char* kMarker = "<!-- dnfkit report -->";

std::vector<double> scaled(const std::vector<double>& x, double factor) {
  std::vector<double> y(x.size());
  for (std::size_t i = 0; i < x.size(); ++i) y[i] = factor * x[i];
  return y;
}

std::vector<double> slice(const std::vector<double>& x, std::size_t from) {
  return {x.begin() + static_cast<std::ptrdiff_t>(std::min(from, x.size())), x.end()};
}

// Centre of the 1 s window with the most reference power after `from`:
// the largest noise burst (the ring electrode carries mostly noise).
std::size_t largest_burst(const std::vector<double>& reference, std::size_t width, std::size_t from) {
  if (reference.size() < from + width) return reference.size() / 2;
  double power = 0.0, best = -1.0;
  std::size_t best_end = from + width;
  for (std::size_t i = from; i < reference.size(); ++i) {
    power += reference[i] * reference[i];
    if (i >= from + width) power -= reference[i - width] * reference[i - width];
    if (i + 1 >= from + width && power > best) {
      best = power;
      best_end = i + 1;
    }
  }
  return best_end - width / 2;
}

struct Figure {
  std::string caption;
  std::vector<std::string> files;  // png, svg
};

std::string figure_html(const Figure& f) {
  return "<figure><img src=\"" + html_escape(f.files.at(1)) + "\" alt=\"" + html_escape(f.caption) +
         "\"><figcaption>" + html_escape(f.caption) + " (<a href=\"" + html_escape(f.files.at(0)) +
         "\">PNG</a>)</figcaption></figure>\n";
}

// printf of one number; the pattern is always a literal at the call site.
template <std::size_t N>
std::string format(const char (&pattern)[N], double v) {
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wformat-nonliteral"
  char text[64];
  std::snprintf(text, sizeof text, pattern, v);
#pragma GCC diagnostic pop
  return text;
}

struct RecordingFigures {
  std::vector<Figure> figures;
  std::optional<dsp::PaperSnr> snr[4];  // signal, dnf, lms, laplace
  std::string snr_problem;
};

constexpr const char* kOutputs[] = {"signal", "dnf", "lms", "laplace"};
constexpr const char* kOutputNames[] = {"inner", "DNF", "LMS", "Laplace"};

RecordingFigures render_recording(const fs::path& dir, std::size_t index, const ReportRecording& r,
                                  const ReportOptions& o) {
  RecordingFigures out;
  const double fs = r.output.fs;
  const auto& time = column(r.output, "time");
  const auto& signal = column(r.output, "signal");
  const auto& reference = column(r.output, "reference");
  const auto& remover = column(r.output, "remover");
  const auto& dnf = column(r.output, "dnf");
  const auto& trigger = column(r.output, "trigger");
  const std::string prefix = "r" + std::to_string(index + 1) + "-";
  const auto from = std::min(signal.size(), static_cast<std::size_t>(o.start * fs));

  const auto traces = [&](std::optional<std::pair<double, double>> range) {
    std::vector<PlotPanel> p;
    const std::pair<const char*, const std::vector<double>*> rows[] = {
        {"inner (signal, pre-filtered and delayed)", &signal},
        {"reference (ring, pre-filtered)", &reference},
        {"remover (DNF prediction of the noise)", &remover},
        {"output (DNF: inner - remover)", &dnf}};
    for (const auto& [title, x] : rows) {
      p.push_back({title, "time / s", "uV", {{time, scaled(*x, 1e6), "", false}}, false, range, std::nullopt});
    }
    return p;
  };
  out.figures.push_back({r.name + ": traces, whole run", render_figure(dir / (prefix + "traces"), traces(std::nullopt))});
  const auto centre = largest_burst(reference, static_cast<std::size_t>(fs), from);
  const double t0 = std::max(0.0, static_cast<double>(centre) / fs - 0.5);
  out.figures.push_back({r.name + ": 1 s around the largest noise burst (t = " + format("%.1f", t0 + 0.5) + " s)",
                         render_figure(dir / (prefix + "zoom"), traces(std::pair{t0, t0 + 1.0}))});

  // PSD with 1 Hz bins (nperseg = fs), after the learning period.
  if (signal.size() >= from + static_cast<std::size_t>(fs)) {
    dsp::Welch welch({.fs = fs, .nperseg = static_cast<std::size_t>(fs)});
    PlotPanel psd{r.name + ": Welch PSD after " + format("%g", o.start) + " s", "frequency / Hz", "V^2/Hz", {}, true,
                  std::nullopt, std::nullopt};
    for (std::size_t k = 0; k < 3; ++k) {
      const auto s = welch.estimate(slice(column(r.output, kOutputs[k]), from));
      // Bin 0 is zero after detrending and cannot be drawn in log scale.
      psd.lines.push_back({slice(s.frequencies, 1), slice(s.power, 1), kOutputNames[k], false});
    }
    out.figures.push_back({r.name + ": power spectral density (log power, 1 Hz bins)",
                           render_figure(dir / (prefix + "psd"), {psd}, {.columns = 1, .width = 1000, .height = 600})});
  }

  // P300 averages and the paper's SNR, when the recording has triggers.
  const dsp::PaperSnrConfig snr_config{.evoked = {.fs = fs, .start = o.start, .drop_incomplete = true},
                                       .band_low = o.band_low, .band_high = o.band_high};
  const bool has_trigger = std::any_of(trigger.begin(), trigger.end(), [](double v) { return v > 0.5; });
  if (!has_trigger) {
    out.snr_problem = "no trigger in this recording";
  } else {
    try {
      std::vector<PlotPanel> p300;
      for (std::size_t k = 0; k < 4; ++k) {
        out.snr[k] = dsp::paper_snr(column(r.output, kOutputs[k]), trigger, snr_config);
        p300.push_back({kOutputNames[k], "time / s", "uV",
                        {{out.snr[k]->evoked.times, scaled(out.snr[k]->evoked.average, 1e6), "", false}}, false,
                        std::nullopt, std::nullopt});
      }
      // One y axis for all four, so that the amplitudes compare by eye.
      double lo = 0, hi = 0;
      for (const auto& panel : p300) {
        for (const double v : panel.lines[0].y) {
          lo = std::min(lo, v);
          hi = std::max(hi, v);
        }
      }
      for (auto& panel : p300) panel.y_range = std::pair{lo - 0.05 * (hi - lo), hi + 0.05 * (hi - lo)};
      out.figures.push_back({r.name + ": P300 averages (" + std::to_string(out.snr[0]->epochs) +
                                 " epochs, 1 s from each trigger, no baseline)",
                             render_figure(dir / (prefix + "p300"), p300, {.columns = 4, .width = 1400, .height = 420})});
    } catch (const std::invalid_argument& e) {
      for (auto& s : out.snr) s.reset();
      out.snr_problem = e.what();
    }
  }

  if (!r.distances.empty()) {
    PlotPanel w{r.name + ": weight distance per layer", "time / s", "|W - W0|", {}, false, std::nullopt, std::nullopt};
    for (std::size_t l = 0; l < r.distances.size(); ++l) {
      w.lines.push_back({r.distance_times, r.distances[l], "layer " + std::to_string(l + 1), false});
    }
    out.figures.push_back({r.name + ": per-layer weight distance from the initial weights",
                           render_figure(dir / (prefix + "weights"), {w}, {.columns = 1, .width = 1000, .height = 500})});
  }
  return out;
}

fs::path staging_folder(const fs::path& folder) {
  std::random_device entropy;
  const fs::path parent = folder.parent_path().empty() ? fs::path(".") : folder.parent_path();
  return parent / ("." + folder.filename().string() + ".tmp-" + std::to_string(entropy()));
}

}  // namespace

std::string html_escape(const std::string& text) {
  std::string out;
  for (const char c : text) {
    switch (c) {
      case '&': out += "&amp;"; break;
      case '<': out += "&lt;"; break;
      case '>': out += "&gt;"; break;
      case '"': out += "&quot;"; break;
      default: out += c;
    }
  }
  return out;
}

void write_report(const fs::path& folder, const std::vector<ReportRecording>& recordings, const ReportOptions& o) {
  if (recordings.empty()) throw std::invalid_argument("report: no recordings");
  if (fs::exists(folder)) {
    const bool ours = [&] {
      std::ifstream index(folder / "index.html");
      std::string first;
      std::getline(index, first);
      return first.find(kMarker) != std::string::npos;
    }();
    if (!fs::is_directory(folder) || (!fs::is_empty(folder) && !ours)) {
      throw std::runtime_error(folder.string() + ": exists and is not an earlier dnfkit report; choose another folder");
    }
  }
  const fs::path stage = staging_folder(folder);
  fs::create_directories(stage);
  try {
    std::vector<RecordingFigures> rendered;
    for (std::size_t i = 0; i < recordings.size(); ++i) rendered.push_back(render_recording(stage, i, recordings[i], o));

    std::ostringstream html;
    html << kMarker << "\n<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\"><title>"
         << html_escape(o.title) << "</title>\n<style>body{font-family:sans-serif;max-width:1400px;margin:auto;padding:1em}"
         << "img{max-width:100%}table{border-collapse:collapse}td,th{border:1px solid #999;padding:2px 8px;"
         << "text-align:right}th{background:#eee}figure{margin:1em 0}</style></head><body>\n<h1>"
         << html_escape(o.title) << "</h1>\n";

    // The SNR table over the recordings that have one.
    std::vector<SnrRecording> with_snr;
    for (std::size_t i = 0; i < recordings.size(); ++i) {
      if (!rendered[i].snr[0]) continue;
      SnrRecording s{recordings[i].name, {}};
      for (const auto& v : rendered[i].snr) s.columns.push_back(*v);
      with_snr.push_back(std::move(s));
    }
    html << "<h2>SNR (thesis eq. 7.19)</h2>\n";
    if (with_snr.empty()) {
      html << "<p>No recording has triggers: no P300 average and no SNR.</p>\n";
    } else {
      const dsp::PaperSnrConfig cfg{.evoked = {.start = o.start}, .band_low = o.band_low, .band_high = o.band_high};
      const auto summary = summarise_snr({kOutputs, kOutputs + 4}, with_snr, cfg);
      const auto& used = summary.recordings.front().columns.front();
      html << "<p>Signal power: median of the squared average 0.3-0.5 s after each trigger (1 s windows, no "
              "baseline, no rejection). Noise power: Welch, 1 Hz bins, scaling \"spectrum\", summed over "
           << format("%g", used.band_low) << "-" << format("%g", used.band_high) << " Hz. The first "
           << format("%g", o.start) << " s (learning) are skipped.</p>\n<table><tr><th>recording</th><th>epochs</th>";
      for (const char* n : kOutputNames) html << "<th>" << n << " dB</th>";
      for (std::size_t k = 1; k < 4; ++k) html << "<th>" << kOutputNames[k] << " - inner dB</th>";
      html << "</tr>\n";
      for (std::size_t r = 0; r < summary.recordings.size(); ++r) {
        html << "<tr><td style=\"text-align:left\">" << html_escape(summary.recordings[r].name) << "</td><td>"
             << summary.recordings[r].columns[0].epochs << "</td>";
        for (const auto& c : summary.recordings[r].columns) html << "<td>" << format("%.2f", c.snr_db) << "</td>";
        for (std::size_t k = 1; k < 4; ++k) html << "<td>" << format("%+.2f", summary.improvement[k][r]) << "</td>";
        html << "</tr>\n";
      }
      html << "</table>\n<p>Improvement over the inner signal, mean &plusmn; sd over " << summary.recordings.size()
           << " recording(s): ";
      for (std::size_t k = 1; k < 4; ++k) {
        html << kOutputNames[k] << " " << format("%+.2f", dsp::mean(summary.improvement[k]));
        if (summary.recordings.size() > 1) html << " &plusmn; " << format("%.2f", dsp::sample_sd(summary.improvement[k]));
        html << " dB" << (k < 3 ? "; " : ".");
      }
      html << "</p>\n<table><tr><th>test</th><th>Wilcoxon T</th><th>p</th><th>paired t</th><th>p</th></tr>\n";
      for (const auto& c : summary.comparisons) {
        html << "<tr><td style=\"text-align:left\">" << html_escape(c.a) << " vs " << html_escape(c.b) << "</td>";
        if (c.wilcoxon) {
          html << "<td>" << format("%g", c.wilcoxon->statistic) << "</td><td>" << format("%.3g", c.wilcoxon->p_value)
               << "</td><td>" << format("%.3f", c.t->statistic) << "</td><td>" << format("%.3g", c.t->p_value) << "</td>";
        } else {
          html << "<td colspan=\"4\">not done: " << html_escape(c.why_not) << "</td>";
        }
        html << "</tr>\n";
      }
      html << "</table>\n";
      const double last = static_cast<double>(summary.recordings.size()) + 0.5;
      PlotPanel before{"SNR per recording", "recording", "dB", {}, false, std::pair{0.5, last},
                       std::nullopt};
      PlotPanel gain{"improvement over the inner signal", "recording", "dB", {}, false,
                     std::pair{0.5, last}, std::nullopt};
      std::vector<double> x;
      for (std::size_t r = 0; r < summary.recordings.size(); ++r) x.push_back(static_cast<double>(r + 1));
      for (std::size_t k = 0; k < 4; ++k) {
        std::vector<double> y;
        for (const auto& rec : summary.recordings) y.push_back(rec.columns[k].snr_db);
        before.lines.push_back({x, y, kOutputNames[k], true});
        if (k > 0) gain.lines.push_back({x, summary.improvement[k], kOutputNames[k], true});
      }
      html << figure_html({"SNR before/after and the improvements, per recording",
                           render_figure(stage / "snr", {before, gain}, {.columns = 2, .width = 1300, .height = 500})});
    }
    for (std::size_t i = 0; i < recordings.size(); ++i) {
      if (!rendered[i].snr_problem.empty()) {
        html << "<p>" << html_escape(recordings[i].name) << ": no SNR (" << html_escape(rendered[i].snr_problem)
             << ").</p>\n";
      }
    }
    html << o.extra_html;
    for (std::size_t i = 0; i < recordings.size(); ++i) {
      html << "<h2>" << html_escape(recordings[i].name) << "</h2>\n";
      for (const auto& f : rendered[i].figures) html << figure_html(f);
      if (recordings[i].distances.empty()) html << "<p>No weight distances were recorded for this file.</p>\n";
    }
    html << "</body></html>\n";
    std::ofstream index(stage / "index.html");
    index << html.str();
    index.close();
    if (!index) throw std::runtime_error((stage / "index.html").string() + ": cannot write");
    if (fs::exists(folder)) fs::remove_all(folder);
    fs::rename(stage, folder);
  } catch (...) {
    std::error_code ignored;
    fs::remove_all(stage, ignored);
    throw;
  }
}

namespace {

struct ReportOptionsCli {
  std::string folder, band = "5:125";
  std::vector<std::string> from;
  std::optional<double> fs, start;
  double seconds = 120.0;
  std::uint64_t seed = 1;
};

// NAME.tsv -> NAME.weights.tsv, as `dnfkit clean --weight-distances` is
// told to write it for the report to find.
fs::path weights_file(const fs::path& cleaned) {
  auto w = cleaned;
  w.replace_extension(".weights.tsv");
  return w;
}

int run_report(const ReportOptionsCli& c) {
  ReportOptions o;
  std::tie(o.band_low, o.band_high) = parse_range(c.band, "--band");
  std::vector<ReportRecording> recordings;
  if (c.from.empty()) {
    // A simulated recording cleaned with the defaults of `dnfkit clean`.
    const auto sim = datasets::simulate({.seconds = c.seconds, .seed = c.seed});
    const auto config = dnf::CancellerConfig::defaults_for(sim.fs);
    auto cleaned = clean(config, sim.inner, sim.outer, sim.trigger);
    recordings.push_back({"simulation (ring model, seed " + std::to_string(c.seed) + ")", std::move(cleaned.output),
                          std::move(cleaned.distance_times), std::move(cleaned.distances)});
    o.title = "dnfkit report: simulated recording";
    o.start = c.start.value_or(std::ceil(static_cast<double>(config.dnf.warmup) / sim.fs));
  } else {
    o.title = "dnfkit report: " + std::to_string(c.from.size()) + " cleaned recording(s)";
    o.start = c.start.value_or(0.0);
    for (const auto& file : c.from) {
      auto loaded = load_recording(file, c.fs);
      for (const char* label : {"time", "signal", "reference", "remover", "dnf", "lms", "laplace", "trigger"}) {
        (void)finite_column(loaded, column_index(loaded, label, "report"), "report");
      }
      ReportRecording r{fs::path(file).filename().string(), std::move(loaded.data), {}, {}};
      r.output.fs = loaded.fs;
      if (const auto w = weights_file(file); fs::exists(w)) {
        const auto t = io::read_table(w);
        if (t.columns.size() < 2) throw std::runtime_error(w.string() + ": expected time and one column per layer");
        r.distance_times = t.columns[0];
        r.distances.assign(t.columns.begin() + 1, t.columns.end());
      }
      recordings.push_back(std::move(r));
    }
  }
  write_report(c.folder, recordings, o);
  std::printf("wrote %s/index.html\n", c.folder.c_str());
  return 0;
}

}  // namespace

Action add_report_command(CLI::App& app) {
  auto o = std::make_shared<ReportOptionsCli>();
  auto* cmd = app.add_subcommand("report", "Figures (PNG, SVG) and an HTML page of cleaned recordings");
  cmd->add_option("folder", o->folder, "Report folder to write (new, empty, or an earlier report)")->required();
  cmd->add_option("--from", o->from,
                  "Files written by `dnfkit clean` (TSV); NAME.weights.tsv beside one (clean --weight-distances) "
                  "adds its weight-distance figure. Without --from: a simulated recording")
      ->check(CLI::ExistingFile);
  cmd->add_option("--fs", o->fs, "Sampling rate in Hz (required for text files)")->check(CLI::PositiveNumber);
  cmd->add_option("--start", o->start, "Seconds skipped by SNR, PSD and P300 (default 0; simulation: the warm-up)")
      ->check(CLI::NonNegativeNumber);
  cmd->add_option("--band", o->band, "Noise band LOW:HIGH in Hz (default 5:125)");
  cmd->add_option("--seconds", o->seconds, "Length of the simulated recording")->check(CLI::Range(20.0, 3600.0));
  cmd->add_option("--seed", o->seed, "Seed of the simulated recording");
  return [o] { return run_report(*o); };
}

}  // namespace dnfkit::tools
