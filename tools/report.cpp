// `dnfkit report DIR [--from CLEANED...]`: figures and an HTML page of
// cleaned recordings (without --from: a simulated recording, cleaned here).

#include "report.hpp"

#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <limits>
#include <memory>
#include <optional>
#include <random>
#include <sstream>

#include "analysis.hpp"
#include "commands.hpp"
#include "dnfkit/datasets/simulator.hpp"
#include "dnfkit/dsp/welch.hpp"
#include "dnfkit/io/xml.hpp"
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
  std::string stem, caption;
  RenderedFigure rendered;
};

Figure make_figure(const fs::path& dir, const std::string& stem, std::string caption,
                   const std::vector<PlotPanel>& panels, const FigureLayout& layout = {}) {
  return {stem, std::move(caption), render_figure(dir / stem, panels, layout)};
}

std::string figure_html(const Figure& f) {
  const auto& files = f.rendered.files;
  return "<figure><img src=\"" + io::xml_escape(files.at(1)) + "\" alt=\"" + io::xml_escape(f.caption) +
         "\"><figcaption>" + io::xml_escape(f.caption) + " (<a href=\"" + io::xml_escape(files.at(0)) +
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
  std::vector<std::optional<dsp::PaperSnr>> snr;  // as compared()
  std::string snr_problem;
};

using pipeline::column;
// The compared outputs (the registry's reported baselines), and how the
// figures name them.
const std::vector<std::string_view>& compared() { return dnf::compared_columns(); }
std::string title_of(std::size_t k) { return std::string(dnf::column_title(compared()[k])); }

// Volts are drawn in the unit that needs no x10^n on the axis.
struct VoltageUnit {
  double per_volt;
  const char* name;
};

// volts: the data's range; its axis gets 5 % padding (a flat line: none).
VoltageUnit unit_for(std::pair<double, double> volts) {
  const auto axis = volts.first < volts.second ? padded(volts) : volts;
  const double largest = std::max(std::abs(axis.first), std::abs(axis.second));
  if (largest >= 1e-3) return {1e3, "mV"};
  if (largest >= 1e-6) return {1e6, "uV"};
  return {1e9, "nV"};
}

std::pair<double, double> scaled(std::pair<double, double> range, double factor) {
  return {factor * range.first, factor * range.second};
}

// Whole-run y axes span the 0.01-99.99 % quantiles of the samples after
// the warm-up: neither the pre-filters' start-up transient nor a few
// spikes squash the rest of the run into a flat line, while the tops of
// regular peaks (ECG R waves: about 1 % of the samples) stay in view.
constexpr double kTraceTail = 1e-4;

struct Trace {
  const char* title;
  const std::vector<double>* volts;
  std::pair<double, double> settled;  ///< V, the quantile range after the warm-up
};

std::vector<Trace> settled_traces(const io::Recording& output, std::size_t from) {
  const std::pair<const char*, std::string_view> rows[] = {{"inner (signal, pre-filtered and delayed)", dnf::signal_column},
                                                 {"reference (ring, pre-filtered)", dnf::reference_column},
                                                 {"remover (DNF prediction of the noise)", dnf::remover_column},
                                                 {"output (DNF: inner - remover)", dnf::dnf_column}};
  std::vector<Trace> traces;
  for (const auto& [title, label] : rows) {
    const auto& x = column(output, label);
    // A run shorter than its warm-up is scaled on all of it.
    traces.push_back({title, &x, quantile_range(from < x.size() ? slice(x, from) : x, kTraceTail)});
  }
  return traces;
}

PlotPanel trace_panel(const std::vector<double>& time, const Trace& trace, VoltageUnit unit) {
  return {trace.title, "time / s", unit.name, {{time, scaled(*trace.volts, unit.per_volt), "", false}}, false,
          std::nullopt, std::nullopt};
}

// The smallest and largest sample from t0 to t1 s.
std::pair<double, double> extremes_between(const std::vector<double>& time, const std::vector<double>& x, double t0,
                                           double t1) {
  double lo = std::numeric_limits<double>::infinity(), hi = -lo;
  for (std::size_t i = 0; i < x.size() && i < time.size(); ++i) {
    if (time[i] < t0 || time[i] > t1) continue;
    lo = std::min(lo, x[i]);
    hi = std::max(hi, x[i]);
  }
  return std::isfinite(lo) ? std::pair{lo, hi} : std::pair{0.0, 0.0};
}

Figure whole_run_figure(const fs::path& dir, const std::string& prefix, const ReportRecording& r,
                        const std::vector<Trace>& traces, double start) {
  std::vector<PlotPanel> panels;
  for (const auto& t : traces) {
    const auto unit = unit_for(t.settled);
    auto p = trace_panel(column(r.output, pipeline::time_label), t, unit);
    p.y_range = padded(scaled(t.settled, unit.per_volt));
    if (start > 0) p.shade = PlotShade{0.0, start, "warm-up"};
    panels.push_back(std::move(p));
  }
  return make_figure(dir, prefix + "traces",
                     r.name + ": traces, whole run (grey: the first " + format("%g", start) +
                         " s, warm-up, left out of PSD, P300 and SNR; y axes span " + format("%g", 100 * kTraceTail) + "-" +
                         format("%g", 100 - 100 * kTraceTail) + " % of the samples after it)",
                     panels, {.columns = 1, .width = 1100, .height = 1000});
}

Figure burst_figure(const fs::path& dir, const std::string& prefix, const ReportRecording& r,
                    const std::vector<Trace>& traces, std::size_t from) {
  const double fs = r.output.fs;
  const auto& time = column(r.output, pipeline::time_label);
  const auto centre = largest_burst(column(r.output, dnf::reference_column), static_cast<std::size_t>(fs), from);
  const double t0 = std::max(0.0, static_cast<double>(centre) / fs - 0.5), t1 = t0 + 1.0;
  std::vector<PlotPanel> panels;
  for (const auto& t : traces) {
    auto p = trace_panel(time, t, unit_for(extremes_between(time, *t.volts, t0, t1)));
    p.x_range = std::pair{t0, t1};
    panels.push_back(std::move(p));
  }
  return make_figure(dir, prefix + "zoom",
                     r.name + ": 1 s around the largest noise burst after the warm-up (t = " + format("%.1f", t0 + 0.5) +
                         " s)",
                     panels, {.columns = 1, .width = 1100, .height = 1000});
}

// Welch PSD with 1 Hz bins (nperseg = fs) after the warm-up; none for a run
// shorter than one segment after it.
std::optional<Figure> psd_figure(const fs::path& dir, const std::string& prefix, const ReportRecording& r,
                                 std::size_t from, double start) {
  const double fs = r.output.fs;
  if (column(r.output, dnf::signal_column).size() < from + static_cast<std::size_t>(fs)) return std::nullopt;
  dsp::Welch welch({.fs = fs, .nperseg = static_cast<std::size_t>(fs)});
  PlotPanel psd{r.name + ": Welch PSD after the first " + format("%g", start) + " s", "frequency / Hz", "V^2/Hz", {},
                true, std::nullopt, std::nullopt};
  // The input, the DNF and the first baseline: more lines hide each other.
  for (std::size_t k = 0; k < std::min<std::size_t>(3, compared().size()); ++k) {
    const auto s = welch.estimate(slice(column(r.output, compared()[k]), from));
    // Bin 0 is zero after detrending and cannot be drawn in log scale.
    psd.lines.push_back({slice(s.frequencies, 1), slice(s.power, 1), title_of(k), false});
  }
  return make_figure(dir, prefix + "psd", r.name + ": power spectral density (log power, 1 Hz bins)", {psd},
                     {.columns = 1, .width = 1000, .height = 600});
}

// The P300 averages, and the paper's SNR into `out`, when the recording has
// triggers; otherwise (or when there are too few epochs) out.snr_problem.
std::optional<Figure> p300_figure(const fs::path& dir, const std::string& prefix, const ReportRecording& r,
                                  const ReportOptions& o, RecordingFigures& out) {
  const auto& trigger = column(r.output, dnf::trigger_column);
  if (std::none_of(trigger.begin(), trigger.end(), [](double v) { return v > 0.5; })) {
    out.snr_problem = "no trigger in this recording";
    return std::nullopt;
  }
  const dsp::PaperSnrConfig snr_config{.evoked = {.fs = r.output.fs, .start = o.start, .drop_incomplete = true},
                                       .band_low = o.band_low, .band_high = o.band_high};
  try {
    std::vector<PlotPanel> p300;
    out.snr.resize(compared().size());
    for (std::size_t k = 0; k < compared().size(); ++k) {
      out.snr[k] = dsp::paper_snr(column(r.output, compared()[k]), trigger, snr_config);
      p300.push_back({title_of(k), "time after the trigger / s", "uV",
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
    for (auto& panel : p300) panel.y_range = padded({lo, hi});
    return make_figure(dir, prefix + "p300",
                       r.name + ": P300 averages (" + std::to_string(out.snr[0]->epochs) +
                           " epochs, 1 s from each trigger, no baseline)",
                       p300, {.columns = 4, .width = 1400, .height = 420});
  } catch (const std::invalid_argument& e) {
    for (auto& s : out.snr) s.reset();
    out.snr_problem = e.what();
    return std::nullopt;
  }
}

std::optional<Figure> weights_figure(const fs::path& dir, const std::string& prefix, const ReportRecording& r) {
  if (r.distances.empty()) return std::nullopt;
  PlotPanel w{r.name + ": weight distance per layer", "time / s", "|W - W0|", {}, false,
              std::nullopt, std::nullopt};
  for (std::size_t l = 0; l < r.distances.size(); ++l) {
    w.lines.push_back({r.distance_times, r.distances[l], "layer " + std::to_string(l + 1), false});
  }
  return make_figure(dir, prefix + "weights", r.name + ": per-layer weight distance from the initial weights", {w},
                     {.columns = 1, .width = 1000, .height = 500});
}

RecordingFigures render_recording(const fs::path& dir, std::size_t index, const ReportRecording& r,
                                  const ReportOptions& o) {
  RecordingFigures out;
  const std::string prefix = "r" + std::to_string(index + 1) + "-";
  const auto samples = column(r.output, dnf::signal_column).size();
  const auto from = std::min(samples, static_cast<std::size_t>(o.start * r.output.fs));
  const auto traces = settled_traces(r.output, from);
  out.figures.push_back(whole_run_figure(dir, prefix, r, traces, o.start));
  out.figures.push_back(burst_figure(dir, prefix, r, traces, from));
  for (auto figure : {psd_figure(dir, prefix, r, from, o.start), p300_figure(dir, prefix, r, o, out),
                      weights_figure(dir, prefix, r)}) {
    if (figure) out.figures.push_back(std::move(*figure));
  }
  return out;
}

// An existing folder is replaced only when it is empty or an earlier report.
void require_replaceable(const fs::path& folder) {
  if (!fs::exists(folder)) return;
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

std::string page_head(const std::string& title) {
  return std::string(kMarker) + "\n<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\"><title>" +
         io::xml_escape(title) +
         "</title>\n<style>body{font-family:sans-serif;max-width:1400px;margin:auto;padding:1em}"
         "img{max-width:100%}table{border-collapse:collapse}td,th{border:1px solid #999;padding:2px 8px;"
         "text-align:right}th{background:#eee}figure{margin:1em 0}</style></head><body>\n<h1>" +
         io::xml_escape(title) + "</h1>\n";
}

std::vector<SnrRecording> recordings_with_snr(const std::vector<ReportRecording>& recordings,
                                              const std::vector<RecordingFigures>& rendered) {
  std::vector<SnrRecording> with_snr;
  for (std::size_t i = 0; i < recordings.size(); ++i) {
    if (rendered[i].snr.empty() || !rendered[i].snr[0]) continue;
    SnrRecording s{recordings[i].name, {}};
    for (const auto& v : rendered[i].snr) s.columns.push_back(*v);
    with_snr.push_back(std::move(s));
  }
  return with_snr;
}

// How the SNR was measured, its table per recording and the mean gains.
std::string snr_table_html(const SnrSummary& summary, const ReportOptions& o) {
  std::ostringstream html;
  const auto& used = summary.recordings.front().columns.front();
  html << "<p>Signal power: median of the squared average 0.3-0.5 s after each trigger (1 s windows, no "
          "baseline, no rejection). Noise power: Welch, 1 Hz bins, scaling \"spectrum\", summed over "
       << format("%g", used.band_low) << "-" << format("%g", used.band_high) << " Hz. The first "
       << format("%g", o.start) << " s (learning) are skipped.</p>\n<table><tr><th>recording</th><th>epochs</th>";
  const std::size_t n = compared().size();
  for (std::size_t k = 0; k < n; ++k) html << "<th>" << title_of(k) << " dB</th>";
  for (std::size_t k = 1; k < n; ++k) html << "<th>" << title_of(k) << " - inner dB</th>";
  html << "</tr>\n";
  for (std::size_t r = 0; r < summary.recordings.size(); ++r) {
    html << "<tr><td style=\"text-align:left\">" << io::xml_escape(summary.recordings[r].name) << "</td><td>"
         << summary.recordings[r].columns[0].epochs << "</td>";
    for (const auto& c : summary.recordings[r].columns) html << "<td>" << format("%.2f", c.snr_db) << "</td>";
    for (std::size_t k = 1; k < n; ++k) html << "<td>" << format("%+.2f", summary.improvement[k][r]) << "</td>";
    html << "</tr>\n";
  }
  html << "</table>\n<p>Improvement over the inner signal, mean &plusmn; sd over " << summary.recordings.size()
       << " recording(s): ";
  for (std::size_t k = 1; k < n; ++k) {
    html << title_of(k) << " " << format("%+.2f", dsp::mean(summary.improvement[k]));
    if (summary.recordings.size() > 1) html << " &plusmn; " << format("%.2f", dsp::sample_sd(summary.improvement[k]));
    html << " dB" << (k + 1 < n ? "; " : ".");
  }
  html << "</p>\n";
  return html.str();
}

std::string snr_tests_html(const SnrSummary& summary) {
  std::ostringstream html;
  html << "<table><tr><th>test</th><th>Wilcoxon T</th><th>p</th><th>paired t</th><th>p</th></tr>\n";
  for (const auto& c : summary.comparisons) {
    html << "<tr><td style=\"text-align:left\">" << io::xml_escape(c.a) << " vs " << io::xml_escape(c.b) << "</td>";
    if (c.wilcoxon) {
      html << "<td>" << format("%g", c.wilcoxon->statistic) << "</td><td>" << format("%.3g", c.wilcoxon->p_value)
           << "</td><td>" << format("%.3f", c.t->statistic) << "</td><td>" << format("%.3g", c.t->p_value) << "</td>";
    } else {
      html << "<td colspan=\"4\">not done: " << io::xml_escape(c.why_not) << "</td>";
    }
    html << "</tr>\n";
  }
  html << "</table>\n";
  return html.str();
}

Figure snr_figure(const fs::path& dir, const SnrSummary& summary) {
  const double last = static_cast<double>(summary.recordings.size()) + 0.5;
  PlotPanel before{"SNR per recording", "recording", "SNR / dB", {}, false, std::pair{0.5, last}, std::nullopt};
  PlotPanel gain{"improvement over the inner signal", "recording", "SNR gain / dB", {}, false, std::pair{0.5, last},
                 std::nullopt};
  before.x_tick = gain.x_tick = 1.0;  // recordings are numbered
  std::vector<double> x;
  for (std::size_t r = 0; r < summary.recordings.size(); ++r) x.push_back(static_cast<double>(r + 1));
  for (std::size_t k = 0; k < compared().size(); ++k) {
    std::vector<double> y;
    for (const auto& rec : summary.recordings) y.push_back(rec.columns[k].snr_db);
    before.lines.push_back({x, y, title_of(k), true});
    if (k > 0) gain.lines.push_back({x, summary.improvement[k], title_of(k), true});
  }
  return make_figure(dir, "snr", "SNR before/after and the improvements, per recording", {before, gain},
                     {.columns = 2, .width = 1300, .height = 500});
}

// The SNR over the recordings that have one, and why the others have none.
std::string snr_section(const fs::path& dir, const std::vector<ReportRecording>& recordings,
                        const std::vector<RecordingFigures>& rendered, const ReportOptions& o,
                        std::vector<Figure>& figures) {
  std::string html = "<h2>SNR (thesis eq. 7.19)</h2>\n";
  const auto with_snr = recordings_with_snr(recordings, rendered);
  if (with_snr.empty()) {
    html += "<p>No recording has triggers: no P300 average and no SNR.</p>\n";
  } else {
    const dsp::PaperSnrConfig cfg{.evoked = {.start = o.start}, .band_low = o.band_low, .band_high = o.band_high};
    const auto summary = summarise_snr(pipeline::labels_of(compared()), with_snr, cfg);
    figures.push_back(snr_figure(dir, summary));
    html += snr_table_html(summary, o) + snr_tests_html(summary) + figure_html(figures.back());
  }
  for (std::size_t i = 0; i < recordings.size(); ++i) {
    if (!rendered[i].snr_problem.empty()) {
      html += "<p>" + io::xml_escape(recordings[i].name) + ": no SNR (" + io::xml_escape(rendered[i].snr_problem) + ").</p>\n";
    }
  }
  return html;
}

std::string recording_section(const ReportRecording& r, const RecordingFigures& rendered) {
  std::string html = "<h2>" + io::xml_escape(r.name) + "</h2>\n";
  for (const auto& f : rendered.figures) html += figure_html(f);
  if (r.distances.empty()) html += "<p>No weight distances were recorded for this file.</p>\n";
  return html;
}

// The axes every figure was drawn with, for checks and for readers who want
// the numbers behind a picture.
std::string axes_json(const std::vector<Figure>& figures) {
  const auto pair = [](std::pair<double, double> p) { return nlohmann::json::array({p.first, p.second}); };
  nlohmann::json j = nlohmann::json::array();
  for (const auto& f : figures) {
    nlohmann::json panels = nlohmann::json::array();
    for (const auto& a : f.rendered.axes) {
      panels.push_back({{"title", a.title}, {"x_label", a.x_label}, {"y_label", a.y_label}, {"x", pair(a.x)},
                        {"y", pair(a.y)}, {"log_y", a.log_y},
                        {"shade", a.shade ? pair(*a.shade) : nlohmann::json(nullptr)}});
    }
    j.push_back({{"figure", f.stem}, {"caption", f.caption}, {"panels", panels}});
  }
  return j.dump(1) + "\n";
}

void write_file(const fs::path& file, const std::string& text) {
  std::ofstream out(file);
  out << text;
  out.close();
  if (!out) throw std::runtime_error(file.string() + ": cannot write");
}

fs::path staging_folder(const fs::path& folder) {
  std::random_device entropy;
  const fs::path parent = folder.parent_path().empty() ? fs::path(".") : folder.parent_path();
  return parent / ("." + folder.filename().string() + ".tmp-" + std::to_string(entropy()));
}

}  // namespace

namespace {

// "report/" names the folder "report": without the slash its name is not
// empty (the staging folder beside it is named from it).
fs::path folder_named(const fs::path& given) {
  return given.has_filename() || !given.has_parent_path() ? given : given.parent_path();
}

}  // namespace

void write_report(const fs::path& given, const std::vector<ReportRecording>& recordings, const ReportOptions& o) {
  if (recordings.empty()) throw std::invalid_argument("report: no recordings");
  const fs::path folder = folder_named(given);
  require_replaceable(folder);
  const fs::path stage = staging_folder(folder);
  fs::create_directories(stage);
  try {
    std::vector<RecordingFigures> rendered;
    for (std::size_t i = 0; i < recordings.size(); ++i) rendered.push_back(render_recording(stage, i, recordings[i], o));
    std::vector<Figure> figures;
    std::string html = page_head(o.title) + snr_section(stage, recordings, rendered, o, figures) + o.extra_html;
    for (std::size_t i = 0; i < recordings.size(); ++i) {
      html += recording_section(recordings[i], rendered[i]);
      figures.insert(figures.end(), rendered[i].figures.begin(), rendered[i].figures.end());
    }
    html += "<p>The axis ranges of every figure: <a href=\"axes.json\">axes.json</a>.</p>\n</body></html>\n";
    write_file(stage / "axes.json", axes_json(figures));
    write_file(stage / "index.html", html);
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
  std::string folder, band = "5:125", channel;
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
    auto cleaned = pipeline::clean(pipeline::ChainSettings{}.resolve(sim.fs), sim.inner, sim.outer, sim.trigger);
    recordings.push_back({"simulation (ring model, seed " + std::to_string(c.seed) + ")", std::move(cleaned.output),
                          std::move(cleaned.distance_times), std::move(cleaned.distances)});
    o.title = "dnfkit report: simulated recording";
    o.start = c.start.value_or(default_warmup_seconds(sim.fs));
  } else {
    o.title = "dnfkit report: " + std::to_string(c.from.size()) + " cleaned recording(s)";
    double warmup = 0.0;
    for (const auto& file : c.from) {
      auto read = load_recording(file, c.fs);
      read.channel = c.channel;
      const auto rate = read.fs;
      LoadedRecording loaded{file, with_chain_labels(std::move(read)), rate, {}};
      // What the figures draw: the traces, the compared outputs and the trigger.
      std::vector<std::string> drawn{std::string(pipeline::time_label)};
      for (const auto output : {dnf::signal_column, dnf::reference_column, dnf::remover_column, dnf::dnf_column,
                                std::string_view("lms"), std::string_view("laplace"), dnf::trigger_column}) {
        drawn.emplace_back(output);
      }
      for (const auto& label : drawn) (void)finite_column(loaded, column_index(loaded, label, "report"), "report");
      ReportRecording r{fs::path(file).filename().string(), std::move(loaded.data), {}, {}};
      r.output.fs = loaded.fs;
      warmup = std::max(warmup, default_warmup_seconds(loaded.fs));
      if (const auto w = weights_file(file); fs::exists(w)) {
        const auto t = io::read_table(w);
        if (t.columns.size() < 2) throw std::runtime_error(w.string() + ": expected time and one column per layer");
        r.distance_times = t.columns[0];
        r.distances.assign(t.columns.begin() + 1, t.columns.end());
      }
      recordings.push_back(std::move(r));
    }
    o.start = c.start.value_or(warmup);
  }
  write_report(c.folder, recordings, o);
  std::printf("wrote %s\n", (folder_named(c.folder) / "index.html").string().c_str());
  return 0;
}

}  // namespace

Action add_report_command(CLI::App& app) {
  auto o = std::make_shared<ReportOptionsCli>();
  auto* cmd = app.add_subcommand("report", "Figures (PNG, SVG) and an HTML page of cleaned recordings");
  cmd->add_option("folder", o->folder, "Report folder to write (new, empty, or an earlier report)")->required();
  cmd->add_option("--from", o->from,
                  "Files written by `dnfkit clean` (any format, one channel or many); NAME.weights.tsv beside one (clean --weight-distances) "
                  "adds its weight-distance figure. Without --from: a simulated recording")
      ->check(CLI::ExistingFile);
  cmd->add_option("--fs", o->fs, "Sampling rate in Hz (default: from the files' time column)")
      ->check(CLI::PositiveNumber);
  cmd->add_option("--start", o->start,
                  "Seconds skipped by SNR, PSD and P300, shaded in the traces (default: the warm-up of "
                  "`dnfkit clean` with its defaults at the rate of the files)")
      ->check(CLI::NonNegativeNumber);
  cmd->add_option("--band", o->band, "Noise band LOW:HIGH in Hz (default 5:125)");
  cmd->add_option("--channel", o->channel,
                  "The cleaned channel to draw from files of several (its label: Cz for Cz_dnf); default the only one");
  cmd->add_option("--seconds", o->seconds, "Length of the simulated recording")->check(CLI::Range(20.0, 3600.0));
  cmd->add_option("--seed", o->seed, "Seed of the simulated recording");
  return [o] { return run_report(*o); };
}

}  // namespace dnfkit::tools
