// `dnfkit quality`: the quality benchmark. Simulated recordings (four
// models, several seeds): SNR against the clean signal, scale-invariant
// SNR, best-fit signal gain and noise-band residual power, and the
// signal-aware SI-SNR and gain in 1-40 Hz, for the inner signal, DNF, LMS, NLMS and
// Laplace. Semi-synthetic EEG with real EMG (datasets/eeg_emg.hpp): SI-SNR
// and gain in 1-40 Hz against the recording. Real recordings: the ECG
// beat-locked SNR (ecg-emg), and noise-band power and DNF divergence events
// (ring-eeg, ecg-emg). Every table says whether it is signal-aware.

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <iterator>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include <Eigen/Dense>

#include "commands.hpp"
#include "quality_families.hpp"
#include "quality_scores.hpp"
#include "dnfkit/datasets/eeg_emg.hpp"
#include "dnfkit/datasets/simulator.hpp"
#include "dnfkit/dnf/noise_canceller.hpp"
#include "dnfkit/dsp/beat_snr.hpp"
#include "dnfkit/dsp/butterworth.hpp"
#include "dnfkit/dsp/quality.hpp"
#include "dnfkit/dsp/zero_phase.hpp"
#include "dnfkit/io/recording.hpp"
#include "dnfkit/pipeline/chain.hpp"

namespace dnfkit::tools {
namespace {

namespace fs = std::filesystem;

struct QualityOptions {
  unsigned seeds = 5;
  double seconds = 120.0;
  std::string datasets = kSharedDatasets;
  datasets::EegEmgConfig mix;  ///< the semi-synthetic EEG with real EMG (seed and level from the options)
  std::string config_file;  ///< chain settings to score instead of the defaults
  pipeline::ChainSettings settings;
  bool families = false;  ///< the benchmark families instead of the tables
  FamiliesOptions family;

  [[nodiscard]] pipeline::ChainConfig chain(double fs) const { return settings.resolve(fs); }
};

}  // namespace

const std::vector<ScoredOutput>& scored_outputs() {
  static const auto outputs = [] {
    std::vector<ScoredOutput> o{{dnf::signal_column, std::string(dnf::column_title(dnf::signal_column)), false},
                                {dnf::dnf_column, std::string(dnf::column_title(dnf::dnf_column)), false}};
    for (const bool learning : {true, false}) {
      for (const auto* type : dnf::baseline_types()) {
        if (type->learns != learning) continue;
        for (const auto column : type->columns) o.push_back({column, std::string(dnf::column_title(column)), learning});
      }
    }
    return o;
  }();
  return outputs;
}

Outputs run_chain(const pipeline::ChainConfig& config, const std::vector<double>& signal,
                  const std::vector<double>& reference) {
  const std::vector<double> no_trigger(signal.size(), 0.0);
  auto with_baselines = config;
  for (const auto* type : dnf::baseline_types()) with_baselines.canceller.baselines[std::string(type->enabled_key)] = true;
  auto cleaned = pipeline::clean(with_baselines, signal, reference, no_trigger);
  Outputs o;
  for (const auto& scored : scored_outputs()) o.column.push_back(pipeline::column(cleaned.output, scored.column));
  o.divergences = cleaned.divergences;
  o.warned = cleaned.guard && cleaned.guard->overall().harm();
  for (const auto& d : cleaned.distances) o.layer_distance.push_back(d.empty() ? 0.0 : d.back());
  o.net_share = cleaned.net_share;
  o.wiener_share = cleaned.wiener_share;
  o.reference = pipeline::column(cleaned.output, dnf::reference_column);
  return o;
}

InBand in_band(std::span<const double> output, std::span<const double> truth, double fs, std::size_t from) {
  const auto band = dsp::butterworth_bandpass(2, fs, 1.0, 40.0);
  if (!std::all_of(output.begin(), output.end(), [](double v) { return std::isfinite(v); })) {
    return {std::nan(""), std::nan("")};
  }
  const auto y = dsp::sosfiltfilt(band, output), c = dsp::sosfiltfilt(band, truth);
  const auto ys = std::span<const double>(y).subspan(from), cs = std::span<const double>(c).subspan(from);
  return {dsp::scale_invariant_snr_db(ys, cs), dsp::best_fit_gain(ys, cs)};
}

InBand linear_ceiling(std::span<const double> signal, std::span<const double> reference, std::span<const double> truth,
                      std::size_t taps, std::size_t delay, double fs, std::size_t from) {
  const std::size_t n = signal.size();
  const auto band = dsp::butterworth_bandpass(2, fs, 1.0, 40.0);
  std::vector<double> noise(n);
  for (std::size_t i = 0; i < n; ++i) noise[i] = signal[i] - truth[i];
  const auto noise_in_band = dsp::sosfiltfilt(band, noise), reference_in_band = dsp::sosfiltfilt(band, reference);
  // Tap k of output i is the reference column at i + delay - k (the column
  // is delayed by D already); outside the recording it is 0.
  const auto windows = [&](std::span<const double> r, std::size_t first, std::size_t count) {
    Eigen::MatrixXd x = Eigen::MatrixXd::Zero(static_cast<Eigen::Index>(count), static_cast<Eigen::Index>(taps));
    for (std::size_t i = 0; i < count; ++i) {
      for (std::size_t k = 0; k < taps; ++k) {
        const auto at = static_cast<std::ptrdiff_t>(first + i + delay) - static_cast<std::ptrdiff_t>(k);
        if (at >= 0 && at < static_cast<std::ptrdiff_t>(n)) x(static_cast<Eigen::Index>(i), static_cast<Eigen::Index>(k)) = r[static_cast<std::size_t>(at)];
      }
    }
    return x;
  };
  const auto block = static_cast<std::size_t>(10.0 * fs);
  std::vector<double> output(signal.begin(), signal.end());
  for (std::size_t start = block; start < n; start += block) {
    const Eigen::MatrixXd fit = windows(reference_in_band, start - block, block);
    const Eigen::Map<const Eigen::VectorXd> target(noise_in_band.data() + (start - block), static_cast<Eigen::Index>(block));
    Eigen::MatrixXd gram = fit.transpose() * fit;
    // A ridge of 1e-4 of the mean eigenvalue: the band-limited lags are
    // nearly collinear, and an unloaded fit amplifies what lies outside the band.
    gram.diagonal().array() += 1e-4 * gram.trace() / static_cast<double>(taps);
    const Eigen::VectorXd w = gram.ldlt().solve(fit.transpose() * target);
    const std::size_t count = std::min(block, n - start);
    const Eigen::VectorXd remover = windows(reference, start, count) * w;
    for (std::size_t i = 0; i < count; ++i) output[start + i] -= remover(static_cast<Eigen::Index>(i));
  }
  return in_band(output, truth, fs, from);
}

std::size_t scored_from(std::size_t n, double fs) {
  return n - std::min(n / 2, static_cast<std::size_t>(60 * fs));
}

namespace {

void simulated(const char* title, const datasets::SimConfig& model, const QualityOptions& o) {
  const std::size_t outputs = scored_outputs().size();
  std::vector<std::array<double, 6>> sum(outputs);
  double fs = 0;
  for (unsigned seed = 1; seed <= o.seeds; ++seed) {
    auto sim = model;
    sim.seconds = o.seconds;
    sim.seed = seed;
    const auto rec = datasets::simulate(sim);
    fs = rec.fs;
    const auto config = o.chain(rec.fs);
    const auto out = run_chain(config, rec.inner, rec.outer);
    const auto clean = dnf::clean_as_output(rec.clean, config.canceller);
    const std::size_t from = scored_from(rec.inner.size(), rec.fs);
    const auto c = std::span<const double>(clean).subspan(from);
    for (std::size_t k = 0; k < outputs; ++k) {
      const auto y = std::span<const double>(out.column[k]).subspan(from);
      std::vector<double> residual(y.size());
      for (std::size_t i = 0; i < y.size(); ++i) residual[i] = y[i] - c[i];
      sum[k][0] += dsp::snr_db(y, c);
      sum[k][1] += dsp::scale_invariant_snr_db(y, c);
      sum[k][2] += dsp::best_fit_gain(y, c);
      sum[k][3] += dsp::noise_band_power(residual, rec.fs);
      const auto aware = in_band(out.column[k], clean, rec.fs, from);
      sum[k][4] += aware.si_snr_db;
      sum[k][5] += aware.gain;
    }
  }
  std::printf("\nsimulation, %s (fs %g Hz, %u seeds x %g s, scored on the last 60 s; means) [signal-aware: truth known]\n",
              title, fs, o.seeds, o.seconds);
  std::printf("  %-8s %9s %9s %7s %16s %10s %9s\n", "output", "SNR dB", "SI-SNR dB", "gain", "residual 5-125Hz",
              "SI 1-40 dB", "kept 1-40");
  for (std::size_t k = 0; k < outputs; ++k) {
    const double n = o.seeds;
    std::printf("  %-8s %9.2f %9.2f %7.2f %16.3e %10.2f %9.3f\n", scored_outputs()[k].title.c_str(), sum[k][0] / n, sum[k][1] / n,
                sum[k][2] / n, sum[k][3] / n, sum[k][4] / n, sum[k][5] / n);
  }
  if (model.model == datasets::SimModel::published) {
    // The published implementation on this model, as its authors' code scores it.
    std::printf("  %-8s %9.2f %9.2f %7.2f %16s %10s %9s   (published DNF, for comparison)\n", "paper", 3.0, 0.0, 0.49,
                "-", "-", "-");
  }
}

// Semi-synthetic EEG with real muscle noise (datasets/eeg_emg.hpp, the mix
// described there): SI-SNR and gain in 1-40 Hz of every output against the
// recorded inner channel through the same pre-filter and delay.
void eeg_with_real_emg(const QualityOptions& o) {
  const fs::path root(o.datasets);
  if (!fs::is_directory(root / "ring-eeg") || !fs::is_directory(root / "ecg-emg")) {
    std::printf("\nsemi-synthetic EEG with real EMG: %s needs ring-eeg/ and ecg-emg/, not found, skipped\n",
                root.string().c_str());
    return;
  }
  const auto& mix = o.mix;
  const auto set = datasets::load_eeg_emg(root, mix);
  std::printf("\nsemi-synthetic EEG with real EMG [signal-aware: truth known], %s: ring-eeg recordings (truth = the\n"
              "  recorded inner channel) + ecg-emg reference EMG (%g Hz high-pass, 1 s windows in the top quartile of\n"
              "  power); inner SNR %g dB in 1-40 Hz; inner path 90 Hz low-pass + tanh knee %g RMS; ring path %zu samples\n"
              "  later, 60 Hz low-pass, x%g; %g of the EEG leaks into the ring; seed %llu (file k: seed + k).\n"
              "  SI-SNR in 1-40 Hz (dB) and gain kept, last 60 s, vs the truth through the pre-filter and delay\n  %-26s",
              root.string().c_str(), mix.emg_highpass, mix.input_snr_db, mix.knee, mix.ring_delay, mix.ring_gain,
              mix.leak, static_cast<unsigned long long>(mix.seed), "file");
  for (const auto& scored : scored_outputs()) std::printf(" %14s", scored.title.c_str());
  std::printf("\n");
  const std::size_t outputs = scored_outputs().size();
  std::vector<std::array<double, 2>> sum(outputs);
  std::vector<double> change(outputs), worst_gain(outputs, 1e300), worst_change(outputs, 1e300);
  for (const auto& rec : set) {
    const auto config = o.chain(rec.fs);
    const auto out = run_chain(config, rec.inner, rec.outer);
    const auto truth = dnf::clean_as_output(rec.truth, config.canceller);
    const std::size_t from = scored_from(rec.inner.size(), rec.fs);
    std::printf("  %-26s", rec.name.c_str());
    double base = 0;
    for (std::size_t k = 0; k < outputs; ++k) {
      const auto s = in_band(out.column[k], truth, rec.fs, from);
      if (k == 0) base = s.si_snr_db;
      sum[k][0] += s.si_snr_db;
      sum[k][1] += s.gain;
      change[k] += s.si_snr_db - base;
      worst_change[k] = std::min(worst_change[k], s.si_snr_db - base);
      worst_gain[k] = std::min(worst_gain[k], s.gain);
      std::printf("   %6.2f %5.3f", s.si_snr_db, s.gain);
    }
    std::printf("\n");
  }
  const double n = static_cast<double>(set.size());
  std::printf("  %-26s", "mean");
  for (std::size_t k = 0; k < outputs; ++k) std::printf("   %6.2f %5.3f", sum[k][0] / n, sum[k][1] / n);
  std::printf("\n  %-26s", "mean change vs inner, dB");
  for (std::size_t k = 0; k < outputs; ++k) std::printf(" %14.2f", change[k] / n);
  std::printf("\n  %-26s", "worst change, lowest gain");
  for (std::size_t k = 0; k < outputs; ++k) std::printf("   %+6.2f %5.3f", worst_change[k], worst_gain[k]);
  std::printf("\n");
}

void real(const QualityOptions& o, const char* name, const char* what) {
  const fs::path folder = fs::path(o.datasets) / name;
  if (!fs::is_directory(folder)) {
    std::printf("\nreal recordings: %s not found, skipped\n", folder.string().c_str());
    return;
  }
  const auto files = io::files_in(folder, ".tsv");
  std::printf("\nreal recordings, %s (%s, fs 250 Hz): noise-band 5-125 Hz power after the warm-up, in V^2\n"
              "  [NOT signal-aware: power only; removing the signal lowers it too, so lower is not better cleaning]\n",
              folder.string().c_str(), what);
  std::printf("  %-28s", "file");
  for (const auto& scored : scored_outputs()) std::printf(" %11s", scored.title.c_str());
  std::printf(" %6s\n", "diverg");
  const std::size_t outputs = scored_outputs().size();
  std::vector<double> log_sum(outputs);
  for (const auto& file : files) {
    const auto rec = io::read_recording(file);
    const double fs = 250.0;
    const auto config = o.chain(fs);
    const auto out = run_chain(config, rec.channels.at(1), rec.channels.at(2));
    const std::size_t divergences = out.divergences;
    std::printf("  %-28s", file.filename().string().c_str());
    for (std::size_t k = 0; k < outputs; ++k) {
      const double p = dsp::noise_band_power(std::span<const double>(out.column[k]).subspan(config.canceller.dnf.warmup), fs);
      log_sum[k] += 10 * std::log10(p);
      std::printf(" %11.3e", p);
    }
    std::printf(" %6zu\n", divergences);
  }
  std::printf("  %-28s", "mean change vs inner, dB");
  for (std::size_t k = 0; k < outputs; ++k) std::printf(" %11.2f", (log_sum[k] - log_sum[0]) / static_cast<double>(files.size()));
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
  const auto files = io::files_in(folder, ".tsv");
  const double fs = 250.0;  // the data set's rate (its README)
  std::printf("\nECG beat-locked SNR [signal-aware], %s (R-peaks on the delayed input; epochs -0.25..0.45 s after 30 s,\n"
              "  0.5-45 Hz):\n"
              "  SNR in dB, change vs inner in dB, and the beat kept (1 = intact)\n  %-18s", folder.string().c_str(), "file");
  for (const auto& scored : scored_outputs()) std::printf(" %22s", scored.title.c_str());
  std::printf("\n");
  const std::size_t outputs = scored_outputs().size();
  std::vector<double> change_sum(outputs);
  for (const auto& file : files) {
    const auto rec = io::read_recording(file);
    const auto out = run_chain(o.chain(fs), rec.channels.at(1), rec.channels.at(2));
    const dsp::BeatSnrConfig config{.fs = fs};
    const auto& input = out.column[0];
    const auto peaks = dsp::find_r_peaks(input, config);
    const double base = dsp::beat_locked_snr(input, input, peaks, config).snr_db;
    std::printf("  %-18s", file.filename().string().c_str());
    for (std::size_t k = 0; k < outputs; ++k) {
      const auto score = dsp::beat_locked_snr(out.column[k], input, peaks, config);
      change_sum[k] += score.snr_db - base;
      std::printf("   %6.2f %+6.2f %5.2f", score.snr_db, score.snr_db - base, score.beat_kept);
    }
    std::printf("\n");
  }
  std::printf("  %-18s", "mean change, dB");
  for (std::size_t k = 0; k < outputs; ++k) std::printf(" %22.2f", change_sum[k] / static_cast<double>(files.size()));
  std::printf("\n");
}

int run_quality(QualityOptions& o) {
  if (!o.config_file.empty()) {
    o.settings.read(pipeline::TomlReader::parse_file(o.config_file), pipeline::TomlReader(o.config_file));
  }
  if (o.families) {
    std::printf("dnfkit quality --families (%s)\n",
                o.config_file.empty() ? "default settings of `dnfkit clean`" : ("settings of " + o.config_file).c_str());
    o.family.datasets = o.datasets;
    o.family.sim_seconds = o.seconds;
    return run_families(o.family, [&](double fs) { return o.chain(fs); });
  }
  std::printf("dnfkit quality benchmark (%s)\n",
              o.config_file.empty() ? "default settings of `dnfkit clean`" : ("settings of " + o.config_file).c_str());
  std::printf("signal-aware figures (they see the signal: cancelling it counts against) are marked [signal-aware];\n"
              "noise-band power alone is marked [NOT signal-aware]\n");
  // The signal-aware crosstalk and nonlinear-path models (datasets/simulator.hpp).
  constexpr double kCrosstalk = 0.15, kKnee = 3.0;
  char crosstalk[96], nonlinear[160];
  std::snprintf(crosstalk, sizeof crosstalk, "ring model with crosstalk %g (default ring: 0.1)", kCrosstalk);
  std::snprintf(nonlinear, sizeof nonlinear,
                "ring model with crosstalk %g + nonlinear inner noise path (tanh, knee %g x background RMS)", kCrosstalk,
                kKnee);
  simulated("published model", {.model = datasets::SimModel::published}, o);
  simulated("ring (default) model", {.model = datasets::SimModel::ring}, o);
  simulated(crosstalk, {.model = datasets::SimModel::ring, .crosstalk = kCrosstalk}, o);
  simulated(nonlinear, {.model = datasets::SimModel::ring, .crosstalk = kCrosstalk, .nonlinear_knee = kKnee}, o);
  eeg_with_real_emg(o);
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
  cmd->add_option("--mix-seed", o->mix.seed, "Seed of the semi-synthetic EEG with real EMG");
  cmd->add_option("--mix-snr", o->mix.input_snr_db,
                  "Inner SNR of the semi-synthetic EEG with real EMG: recorded inner channel over added noise, power "
                  "in 1-40 Hz, in dB")
      ->capture_default_str();
  cmd->add_option("--config", o->config_file, "Chain settings ([dnf], [prefilter], [baselines]) instead of the defaults")
      ->check(CLI::ExistingFile);
  auto* families = cmd->add_option("--families", o->family.families,
                                   "The benchmark families instead of the tables: all, or some of " + [] {
                                     std::string names;
                                     for (const auto& n : datasets::family_names()) names += (names.empty() ? "" : ", ") + n;
                                     return names;
                                   }())
                       ->expected(0, -1);
  families->check(CLI::IsMember([] {
    auto names = datasets::family_names();
    names.push_back("all");
    return names;
  }()));
  cmd->add_option_function<std::string>(
         "--part",
         [o](const std::string& p) {
           o->family.part = p == "tuning" ? datasets::FamilyPart::tuning : datasets::FamilyPart::report;
         },
         "With --families: only the tuning or the report part")
      ->check(CLI::IsMember({"tuning", "report"}))
      ->needs(families);
  cmd->add_option("--cases", o->family.cases_file, "With --families: every case's scores as TSV")->needs(families);
  cmd->callback([o, families] { o->families = families->count() > 0; });
  return [o] { return run_quality(*o); };
}

}  // namespace dnfkit::tools
