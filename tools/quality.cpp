// `dnfkit quality`: the quality benchmark. Simulated recordings (both
// models, several seeds): SNR against the clean signal, scale-invariant
// SNR, best-fit signal gain and noise-band residual power for the inner
// signal, DNF, LMS, NLMS and Laplace. Real recordings (shared/datasets
// ring-eeg): noise-band power and DNF divergence events. One table.

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <iterator>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "commands.hpp"
#include "dnfkit/datasets/simulator.hpp"
#include "dnfkit/dnf/noise_canceller.hpp"
#include "dnfkit/dsp/beat_snr.hpp"
#include "dnfkit/dsp/quality.hpp"
#include "dnfkit/io/recording.hpp"
#include "dnfkit/pipeline/chain.hpp"

namespace dnfkit::tools {
namespace {

namespace fs = std::filesystem;

struct QualityOptions {
  unsigned seeds = 5;
  double seconds = 120.0;
  std::string datasets = "../shared/datasets";
  std::string config_file;  ///< chain settings to score instead of the defaults
  pipeline::ChainSettings settings;

  [[nodiscard]] dnf::CancellerConfig chain(double fs) const { return settings.resolve(fs).canceller; }
};

// The outputs scored, with the names the tables print.
constexpr std::pair<dnf::Output, const char*> kScored[] = {
    {dnf::Output::signal, "inner"}, {dnf::Output::dnf, "DNF"}, {dnf::Output::lms, "LMS"},
    {dnf::Output::nlms, "NLMS"}, {dnf::Output::laplace, "Laplace"}};
constexpr std::size_t kOutputs = std::size(kScored);

struct Outputs {
  std::vector<double> column[kOutputs];
};

Outputs run_chain(const dnf::CancellerConfig& config, const std::vector<double>& signal,
                  const std::vector<double>& reference, std::size_t* divergences = nullptr) {
  const std::vector<double> no_trigger(signal.size(), 0.0);
  auto cleaned = pipeline::clean({config}, signal, reference, no_trigger);
  Outputs o;
  for (std::size_t k = 0; k < kOutputs; ++k) o.column[k] = pipeline::column(cleaned.output, kScored[k].first);
  if (divergences) *divergences = cleaned.divergences;
  return o;
}

void simulated(datasets::SimModel model, const QualityOptions& o) {
  double sum[kOutputs][4] = {};
  double fs = 0;
  for (unsigned seed = 1; seed <= o.seeds; ++seed) {
    const auto rec = datasets::simulate({.model = model, .seconds = o.seconds, .seed = seed});
    fs = rec.fs;
    const auto config = o.chain(rec.fs);
    const auto out = run_chain(config, rec.inner, rec.outer);
    const auto clean = dnf::clean_as_output(rec.clean, config);
    // Scored on the last 60 s (or the second half if shorter): after learning.
    const std::size_t from = rec.inner.size() - std::min(rec.inner.size() / 2, static_cast<std::size_t>(60 * rec.fs));
    const auto c = std::span<const double>(clean).subspan(from);
    for (std::size_t k = 0; k < kOutputs; ++k) {
      const auto y = std::span<const double>(out.column[k]).subspan(from);
      std::vector<double> residual(y.size());
      for (std::size_t i = 0; i < y.size(); ++i) residual[i] = y[i] - c[i];
      sum[k][0] += dsp::snr_db(y, c);
      sum[k][1] += dsp::scale_invariant_snr_db(y, c);
      sum[k][2] += dsp::best_fit_gain(y, c);
      sum[k][3] += dsp::noise_band_power(residual, rec.fs);
    }
  }
  std::printf("\nsimulation, %s model (fs %g Hz, %u seeds x %g s, scored on the last 60 s; means)\n",
              model == datasets::SimModel::published ? "published" : "ring (default)", fs, o.seeds, o.seconds);
  std::printf("  %-8s %9s %9s %7s %16s\n", "output", "SNR dB", "SI-SNR dB", "gain", "residual 5-125Hz");
  for (std::size_t k = 0; k < kOutputs; ++k) {
    std::printf("  %-8s %9.2f %9.2f %7.2f %16.3e\n", kScored[k].second, sum[k][0] / o.seeds, sum[k][1] / o.seeds,
                sum[k][2] / o.seeds, sum[k][3] / o.seeds);
  }
  if (model == datasets::SimModel::published) {
    // The published implementation on this model, as its authors' code scores it.
    std::printf("  %-8s %9.2f %9.2f %7.2f %16s   (published DNF, for comparison)\n", "paper", 3.0, 0.0, 0.49, "-");
  }
}

void real(const QualityOptions& o, const char* name, const char* what) {
  const fs::path folder = fs::path(o.datasets) / name;
  if (!fs::is_directory(folder)) {
    std::printf("\nreal recordings: %s not found, skipped\n", folder.string().c_str());
    return;
  }
  std::vector<fs::path> files;
  for (const auto& e : fs::directory_iterator(folder)) {
    if (e.path().extension() == ".tsv") files.push_back(e.path());
  }
  std::sort(files.begin(), files.end());
  std::printf("\nreal recordings, %s (%s, fs 250 Hz): noise-band 5-125 Hz power after the warm-up, in V^2\n"
              "  (power only: removing the signal lowers it too, so lower is not better cleaning)\n",
              folder.string().c_str(), what);
  std::printf("  %-28s", "file");
  for (const auto& scored : kScored) std::printf(" %11s", scored.second);
  std::printf(" %6s\n", "diverg");
  double log_sum[kOutputs] = {};
  for (const auto& file : files) {
    const auto rec = io::read_recording(file);
    const double fs = 250.0;
    const auto config = o.chain(fs);
    std::size_t divergences = 0;
    const auto out = run_chain(config, rec.channels.at(1), rec.channels.at(2), &divergences);
    std::printf("  %-28s", file.filename().string().c_str());
    for (std::size_t k = 0; k < kOutputs; ++k) {
      const double p = dsp::noise_band_power(std::span<const double>(out.column[k]).subspan(config.dnf.warmup), fs);
      log_sum[k] += 10 * std::log10(p);
      std::printf(" %11.3e", p);
    }
    std::printf(" %6zu\n", divergences);
  }
  std::printf("  %-28s", "mean change vs inner, dB");
  for (std::size_t k = 0; k < kOutputs; ++k) std::printf(" %11.2f", (log_sum[k] - log_sum[0]) / static_cast<double>(files.size()));
  std::printf("\n");
}

// The ECG beat-locked ensemble SNR (dsp/beat_snr.hpp) of every output on
// the ecg-emg recordings: it sees the ECG, so removing it counts against.
void ecg_beats(const QualityOptions& o) {
  const fs::path folder = fs::path(o.datasets) / "ecg-emg";
  if (!fs::is_directory(folder)) {
    std::printf("\nECG beat-locked SNR: %s not found, skipped\n", folder.string().c_str());
    return;
  }
  std::vector<fs::path> files;
  for (const auto& e : fs::directory_iterator(folder)) {
    if (e.path().extension() == ".tsv") files.push_back(e.path());
  }
  std::sort(files.begin(), files.end());
  const double fs = 250.0;  // the data set's rate (its README)
  std::printf("\nECG beat-locked SNR, %s (R-peaks on the delayed input; epochs -0.25..0.45 s after 30 s, 0.5-45 Hz):\n"
              "  SNR in dB, change vs inner in dB, and the beat kept (1 = intact)\n  %-18s", folder.string().c_str(), "file");
  for (const auto& scored : kScored) std::printf(" %22s", scored.second);
  std::printf("\n");
  double change_sum[kOutputs] = {};
  for (const auto& file : files) {
    const auto rec = io::read_recording(file);
    const auto out = run_chain(o.chain(fs), rec.channels.at(1), rec.channels.at(2));
    const dsp::BeatSnrConfig config{.fs = fs};
    const auto& input = out.column[0];
    const auto peaks = dsp::find_r_peaks(input, config);
    const double base = dsp::beat_locked_snr(input, input, peaks, config).snr_db;
    std::printf("  %-18s", file.filename().string().c_str());
    for (std::size_t k = 0; k < kOutputs; ++k) {
      const auto score = dsp::beat_locked_snr(out.column[k], input, peaks, config);
      change_sum[k] += score.snr_db - base;
      std::printf("   %6.2f %+6.2f %5.2f", score.snr_db, score.snr_db - base, score.beat_kept);
    }
    std::printf("\n");
  }
  std::printf("  %-18s", "mean change, dB");
  for (std::size_t k = 0; k < kOutputs; ++k) std::printf(" %22.2f", change_sum[k] / static_cast<double>(files.size()));
  std::printf("\n");
}

int run_quality(QualityOptions& o) {
  if (!o.config_file.empty()) {
    o.settings.read(pipeline::TomlReader::parse_file(o.config_file), pipeline::TomlReader(o.config_file));
  }
  std::printf("dnfkit quality benchmark (%s)\n",
              o.config_file.empty() ? "default settings of `dnfkit clean`" : ("settings of " + o.config_file).c_str());
  simulated(datasets::SimModel::published, o);
  simulated(datasets::SimModel::ring, o);
  ecg_beats(o);
  real(o, "ring-eeg", "EEG, inner vs ring electrode");
  real(o, "ecg-emg", "ECG with muscle noise vs an EMG reference");
  return 0;
}

}  // namespace

Action add_quality_command(CLI::App& app) {
  auto o = std::make_shared<QualityOptions>();
  auto* cmd = app.add_subcommand("quality", "Quality benchmark on simulations and the real ring-electrode recordings");
  cmd->add_option("--seeds", o->seeds, "Simulated recordings per model")->check(CLI::Range(1u, 100u));
  cmd->add_option("--seconds", o->seconds, "Length of each simulation in s")->check(CLI::Range(20.0, 3600.0));
  cmd->add_option("--datasets", o->datasets, "Folder of the shared data sets");
  cmd->add_option("--config", o->config_file, "Chain settings ([dnf], [prefilter], [baselines]) instead of the defaults")
      ->check(CLI::ExistingFile);
  return [o] { return run_quality(*o); };
}

}  // namespace dnfkit::tools
