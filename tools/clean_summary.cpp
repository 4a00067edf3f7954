// `dnfkit clean`'s summaries: the prose it prints of each cleaned channel
// and file, and the figures of --json and --summary.

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <future>
#include <span>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "clean_parts.hpp"
#include "dnfkit/dsp/quality.hpp"
#include "dnfkit/io/atomic_file.hpp"

namespace dnfkit::tools {
namespace {

// After the warm-up, and without the rows a restart over a long gap left
// NaN (the same rows in every column).
double noise_band_power(const std::vector<double>& x, double fs, std::size_t skip) {
  std::vector<double> kept;
  for (std::size_t i = std::min(skip, x.size()); i < x.size(); ++i) {
    if (std::isfinite(x[i])) kept.push_back(x[i]);
  }
  return dsp::noise_band_power(kept, fs);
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

}  // namespace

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

std::string timing(std::chrono::steady_clock::time_point start, std::size_t samples, nlohmann::json& figures) {
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  figures["wall_s"] = seconds;
  figures["samples_per_s"] = static_cast<double>(samples) / seconds;
  char text[100];
  std::snprintf(text, sizeof text, " %.2f s wall time, %.0f samples/s.", seconds, static_cast<double>(samples) / seconds);
  return text;
}

std::string channels_named(const nlohmann::json& figures) {
  const auto name = [](const nlohmann::json& l) { return l.is_string() ? l.get<std::string>() : std::string("(unlabelled)"); };
  std::string refs;
  for (const auto& r : figures["references"]) refs += (refs.empty() ? "" : ", ") + name(r);
  return " (signal " + name(figures["signal"]) + ", reference" + (figures["references"].size() > 1 ? "s " : " ") + refs + ")";
}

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

}  // namespace dnfkit::tools
