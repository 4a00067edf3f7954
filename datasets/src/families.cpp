#include "dnfkit/datasets/families.hpp"

#include <algorithm>
#include <cmath>
#include <random>
#include <stdexcept>

#include "dnfkit/datasets/eeg_emg.hpp"
#include "dnfkit/datasets/simulator.hpp"
#include "dnfkit/dsp/beat_snr.hpp"
#include "dnfkit/dsp/butterworth.hpp"
#include "dnfkit/dsp/format.hpp"
#include "dnfkit/dsp/zero_phase.hpp"
#include "dnfkit/io/recording.hpp"
#include "dnfkit/io/table.hpp"
#include "levels.hpp"

namespace dnfkit::datasets {
namespace {

namespace fs = std::filesystem;
using detail::band_power;
using detail::mean_of;
using detail::mean_square;

constexpr double kFs = 250.0;  // the shared recordings' rate
const std::vector<double> kLevels = {-10, -5, 0, 5, 10, 20};  // input SNR, dB in 1-40 Hz

std::string level_name(double db) { return (db > 0 ? "+" : "") + dsp::format_number(db) + " dB"; }

struct Part {
  FamilyPart part;
  std::vector<std::uint64_t> seeds;   // simulations
  std::vector<std::size_t> subjects;  // ring-eeg subjects (1-based), both eyes-open and -closed files
  std::vector<std::size_t> ecg;       // ecg-emg recordings (1-based): ECG and EMG source
};
const Part kParts[] = {{FamilyPart::tuning, {1, 2}, {1, 2, 3}, {1, 2}}, {FamilyPart::report, {3, 4}, {4, 5, 6}, {3, 4}}};

// --- simulations -------------------------------------------------------------

// The ring simulation with its noise scaled (in both electrodes) to an input
// SNR in 1-40 Hz, or as simulated.
BenchmarkCase simulated(const SimConfig& sim, std::optional<double> snr_db, std::string family, std::string member,
                        FamilyPart part) {
  const auto r = simulate(sim);
  BenchmarkCase c{.family = std::move(family), .member = std::move(member), .name = "seed " + std::to_string(sim.seed),
                  .part = part, .fs = r.fs};
  const std::size_t n = r.inner.size();
  double k = 1.0;
  if (snr_db) {
    const double noise = band_power(r.noise, r.fs);
    k = noise > 0.0 ? std::sqrt(band_power(r.clean, r.fs) / noise * std::pow(10.0, -*snr_db / 10.0)) : 0.0;
  }
  c.inner.resize(n);
  c.outer.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    const double ring_noise = r.outer[i] - sim.crosstalk * r.clean[i];
    c.inner[i] = r.clean[i] + k * r.noise[i];
    c.outer[i] = sim.crosstalk * r.clean[i] + k * ring_noise;
  }
  c.truth = r.clean;
  c.quiet = snr_db ? *snr_db > 0.0 : band_power(r.clean, r.fs) > band_power(r.noise, r.fs) * k * k;
  return c;
}

template <class Member>
std::vector<BenchmarkCase> sim_family(const std::string& family, const FamilyConfig& config,
                                      const std::vector<Member>& members,
                                      const std::function<void(const Member&, SimConfig&, std::optional<double>&, std::string&)>& set) {
  std::vector<BenchmarkCase> cases;
  for (const auto& part : kParts) {
    for (const auto& m : members) {
      for (const auto seed : part.seeds) {
        SimConfig sim{.seconds = config.sim_seconds, .seed = seed};
        std::optional<double> snr;
        std::string name;
        set(m, sim, snr, name);
        cases.push_back(simulated(sim, snr, family, name, part.part));
      }
    }
  }
  return cases;
}

// --- recordings ----------------------------------------------------------------

struct TwoChannels {
  std::string name;
  std::vector<double> inner, outer;
};

TwoChannels read_two(const fs::path& file) {
  const auto t = io::read_table(file);
  if (t.columns.size() < 3) throw std::runtime_error(file.string() + ": expected at least 3 columns");
  return {file.filename().replace_extension().string(), t.columns[1], t.columns[2]};
}

fs::path folder(const FamilyConfig& config, const char* name) {
  const auto f = config.datasets / name;
  if (!fs::is_directory(f)) {
    throw std::runtime_error("benchmark families: " + f.string() + " not found (the shared data sets, ../shared/datasets)");
  }
  return f;
}

fs::path ecg_file(const FamilyConfig& config, std::size_t k) {
  return folder(config, "ecg-emg") / ("recording" + std::to_string(k) + ".tsv");
}

// ring-eeg files of the given subjects, eyes closed then open.
std::vector<fs::path> eeg_files(const FamilyConfig& config, const std::vector<std::size_t>& subjects) {
  std::vector<fs::path> files;
  for (const auto s : subjects) {
    for (const char* eyes : {"closed", "open"}) {
      const auto f = folder(config, "ring-eeg") / ("subject" + std::to_string(s) + "-eyes-" + eyes + ".tsv");
      if (!fs::exists(f)) throw std::runtime_error("benchmark families: " + f.string() + " not found");
      files.push_back(f);
    }
  }
  return files;
}

// The muscle-dominated EMG of these ecg-emg recordings' reference channels.
std::vector<std::vector<double>> emg_of(const FamilyConfig& config, const std::vector<std::size_t>& recordings,
                                        const EegEmgConfig& mix) {
  std::vector<std::vector<double>> emg;
  for (const auto k : recordings) emg.push_back(read_two(ecg_file(config, k)).outer);
  return muscle_segments(emg, mix);
}

enum class NoiseType { natural, tonic, bursty };

// Steady muscle tension: the EMG divided by its own envelope (RMS over
// 0.25 s, zero phase); a jaw clench: that, 5 times as large for 1.5 s
// (0.1 s raised-cosine edges) every 10-16 s. The mix sets the level after.
std::vector<double> shaped(std::vector<double> emg, NoiseType type, double fs, std::uint64_t seed) {
  if (type == NoiseType::natural) return emg;
  const auto half = static_cast<std::ptrdiff_t>(0.125 * fs);
  std::vector<double> prefix(emg.size() + 1, 0.0);
  for (std::size_t i = 0; i < emg.size(); ++i) prefix[i + 1] = prefix[i] + emg[i] * emg[i];
  const double rms = std::sqrt(mean_square(emg));
  std::vector<double> out(emg.size());
  const auto n = static_cast<std::ptrdiff_t>(emg.size());
  for (std::ptrdiff_t i = 0; i < n; ++i) {
    const auto a = std::max<std::ptrdiff_t>(0, i - half), b = std::min(n, i + half + 1);
    const double env = std::sqrt((prefix[static_cast<std::size_t>(b)] - prefix[static_cast<std::size_t>(a)]) /
                                 static_cast<double>(b - a));
    out[static_cast<std::size_t>(i)] = env > 0.0 ? emg[static_cast<std::size_t>(i)] / env * rms : 0.0;
  }
  if (type == NoiseType::bursty) {
    std::mt19937_64 rng(seed ^ 0xB0B5ULL);
    std::uniform_real_distribution<double> first(3.0, 10.0), period(10.0, 16.0);
    const double edge = 0.1, length = 1.5;
    for (double t0 = first(rng); t0 * fs < static_cast<double>(emg.size()); t0 += period(rng)) {
      for (double t = t0; t < t0 + length && t * fs < static_cast<double>(emg.size()); t += 1.0 / fs) {
        const double rise = std::min({1.0, (t - t0) / edge, (t0 + length - t) / edge});
        const double w = 0.5 - 0.5 * std::cos(3.14159265358979323846 * std::max(0.0, rise));
        out[static_cast<std::size_t>(t * fs)] *= 1.0 + 4.0 * w;
      }
    }
  }
  return out;
}

BenchmarkCase mixed_case(const TwoChannels& rec, const std::vector<std::vector<double>>& segments, EegEmgConfig mix,
                         NoiseType type, std::string family, std::string member, FamilyPart part) {
  const auto emg = shaped(emg_sequence(segments, rec.inner.size(), mix), type, mix.fs, mix.seed);
  const auto m = mix_eeg_emg(rec.inner, rec.outer, emg, mix);
  // Quiet: less noise than signal in 1-40 Hz (with a level in volts, as mixed).
  const bool quiet = mix.noise_rms > 0.0 ? band_power(m.noise_inner, mix.fs) < band_power(m.truth, mix.fs)
                                         : mix.input_snr_db > 0.0;
  return {.family = std::move(family), .member = std::move(member), .name = rec.name, .part = part,
          .quiet = quiet, .fs = mix.fs, .inner = m.inner, .outer = m.outer, .truth = m.truth};
}

struct EegMember {
  std::string name;
  double snr = 0.0, leak = 0.15, knee = 2.5;
  double noise_rms = 0.0;  ///< volts; > 0 sets the level instead of snr
  NoiseType type = NoiseType::natural;
};

std::vector<BenchmarkCase> eeg_family(const std::string& family, const FamilyConfig& config,
                                      const std::vector<EegMember>& members) {
  std::vector<BenchmarkCase> cases;
  for (const auto& part : kParts) {
    const auto segments = emg_of(config, part.ecg, {});
    const auto files = eeg_files(config, part.subjects);
    std::vector<TwoChannels> recordings;
    for (const auto& f : files) recordings.push_back(read_two(f));
    for (const auto& m : members) {
      for (std::size_t k = 0; k < recordings.size(); ++k) {
        EegEmgConfig mix{.seed = 1 + k + (part.part == FamilyPart::report ? 100 : 0), .input_snr_db = m.snr,
                         .leak = m.leak, .knee = m.knee, .noise_rms = m.noise_rms};
        cases.push_back(mixed_case(recordings[k], segments, mix, m.type, family, m.name, part.part));
      }
    }
  }
  return cases;
}

// The 80 s of an ecg-emg recording whose reference has the least muscle
// power (45-120 Hz: above the QRS), in 1 s steps.
TwoChannels quiet_stretch(const FamilyConfig& config, std::size_t k) {
  auto rec = read_two(ecg_file(config, k));
  const auto w = static_cast<std::size_t>(80 * kFs);
  if (rec.inner.size() < w) throw std::runtime_error(ecg_file(config, k).string() + ": shorter than 80 s");
  std::vector<double> centred(rec.outer);
  const double m = mean_of(centred);
  for (double& v : centred) v -= m;
  const auto muscle = dsp::sosfiltfilt(dsp::butterworth_bandpass(4, kFs, 45.0, 120.0), centred);
  std::vector<double> prefix(muscle.size() + 1, 0.0);
  for (std::size_t i = 0; i < muscle.size(); ++i) prefix[i + 1] = prefix[i] + muscle[i] * muscle[i];
  std::size_t best = 0;
  for (std::size_t at = 0; at + w <= muscle.size(); at += static_cast<std::size_t>(kFs)) {
    if (prefix[at + w] - prefix[at] < prefix[best + w] - prefix[best]) best = at;
  }
  const auto from = static_cast<std::ptrdiff_t>(best), to = static_cast<std::ptrdiff_t>(best + w);
  return {"recording" + std::to_string(k) + " quiet 80 s",
          std::vector<double>(rec.inner.begin() + from, rec.inner.begin() + to),
          std::vector<double>(rec.outer.begin() + from, rec.outer.begin() + to)};
}

// An ECG with the truth known: each ecg-emg recording's mean beat (inner
// channel, and the QRS trace its reference carries: that channel's mean
// beat on the same R-peaks), placed at the recording's own R-peaks, so that
// morphology and heart-rate variability are real and no muscle noise is in
// it. Beats: -0.3 .. +0.5 s around each R-peak of the 0.5 Hz high-passed
// inner channel (dsp::find_r_peaks), each template's edge level removed and
// its first and last 0.08 s tapered to 0 (raised cosine).
TwoChannels template_ecg(const FamilyConfig& config, std::size_t k) {
  const auto rec = read_two(ecg_file(config, k));
  const auto highpass = dsp::butterworth_highpass(2, kFs, 0.5);
  const auto x = dsp::sosfiltfilt(highpass, rec.inner), r = dsp::sosfiltfilt(highpass, rec.outer);
  const auto peaks = dsp::find_r_peaks(x, {.fs = kFs});
  const auto before = static_cast<std::size_t>(0.3 * kFs), after = static_cast<std::size_t>(0.5 * kFs);
  const std::size_t length = before + after, taper = static_cast<std::size_t>(0.08 * kFs), edge = 10;
  std::vector<double> tx(length, 0.0), tr(length, 0.0);
  std::size_t beats = 0;
  for (const auto p : peaks) {
    if (p < before || p + after > x.size()) continue;
    for (std::size_t i = 0; i < length; ++i) {
      tx[i] += x[p - before + i];
      tr[i] += r[p - before + i];
    }
    ++beats;
  }
  if (beats < 10) throw std::runtime_error(ecg_file(config, k).string() + ": fewer than 10 beats for a template ECG");
  for (auto* t : {&tx, &tr}) {
    auto& v = *t;
    for (double& e : v) e /= static_cast<double>(beats);
    double level = 0.0;
    for (std::size_t i = 0; i < edge; ++i) level += v[i] + v[length - 1 - i];
    level /= 2.0 * static_cast<double>(edge);
    for (std::size_t i = 0; i < length; ++i) {
      const double ramp = static_cast<double>(std::min(i, length - 1 - i)) / static_cast<double>(taper);
      const double w = ramp >= 1.0 ? 1.0 : 0.5 - 0.5 * std::cos(3.14159265358979323846 * ramp);
      v[i] = (v[i] - level) * w;
    }
  }
  TwoChannels out{"recording" + std::to_string(k) + " template ECG", std::vector<double>(x.size(), 0.0),
                  std::vector<double>(x.size(), 0.0)};
  for (const auto p : peaks) {
    for (std::size_t i = 0; i < length; ++i) {
      if (p + i < before || p + i - before >= x.size()) continue;
      out.inner[p + i - before] += tx[i];
      out.outer[p + i - before] += tr[i];
    }
  }
  return out;
}

// Template ECG (truth) with real EMG from the part's other recording, the
// reference carrying the beat's real trace times `trace`.
std::vector<BenchmarkCase> ecg_mixes(const FamilyConfig& config, const std::string& family,
                                     const std::vector<std::pair<double, double>>& snr_and_trace) {
  std::vector<BenchmarkCase> cases;
  for (const auto& part : kParts) {
    for (std::size_t i = 0; i < part.ecg.size(); ++i) {
      const auto base = template_ecg(config, part.ecg[i]);
      const auto segments = emg_of(config, {part.ecg[1 - i]}, {});
      for (const auto& [snr, trace] : snr_and_trace) {
        auto rec = base;
        for (double& v : rec.outer) v *= trace;
        EegEmgConfig mix{.seed = part.ecg[i], .input_snr_db = snr, .leak = 0.0};
        const std::string member = family == "ecg-level" ? level_name(snr) : "trace x" + dsp::format_number(trace);
        cases.push_back(mixed_case(rec, segments, mix, NoiseType::natural, family, member, part.part));
      }
    }
  }
  return cases;
}

std::vector<BenchmarkCase> ecg_quiet(const FamilyConfig& config) {
  std::vector<BenchmarkCase> cases;
  for (const auto& part : kParts) {
    for (const auto k : part.ecg) {
      const auto base = quiet_stretch(config, k);
      const double m = mean_of(base.inner);
      for (const double trace : {0.0, 0.15, 0.3}) {
        BenchmarkCase c{.family = "ecg-quiet", .member = "trace +" + dsp::format_number(trace), .name = base.name, .part = part.part,
                        .score = CaseScore::ecg_beats, .quiet = true, .fs = kFs, .inner = base.inner, .outer = base.outer};
        for (std::size_t i = 0; i < c.outer.size(); ++i) c.outer[i] += trace * (base.inner[i] - m);
        cases.push_back(std::move(c));
      }
    }
  }
  return cases;
}

std::vector<BenchmarkCase> ecg_real(const FamilyConfig& config) {
  std::vector<BenchmarkCase> cases;
  for (const auto& part : kParts) {
    for (const auto k : part.ecg) {
      auto rec = read_two(ecg_file(config, k));
      cases.push_back({.family = "ecg-real", .member = "as recorded", .name = rec.name, .part = part.part,
                       .score = CaseScore::ecg_beats, .fs = kFs, .inner = std::move(rec.inner),
                       .outer = std::move(rec.outer)});
    }
  }
  return cases;
}

}  // namespace

const std::vector<std::string>& family_names() {
  static const std::vector<std::string> names = {"sim-leak",  "sim-level", "sim-type",  "sim-path",  "sim-rate",
                                                 "eeg-level", "eeg-leak",  "eeg-type",  "eeg-path",  "eeg-uv",
                                                 "eeg-knee",  "ecg-level", "ecg-trace", "ecg-quiet", "ecg-real"};
  return names;
}

bool family_needs_datasets(const std::string& family) { return !family.starts_with("sim-"); }

std::vector<BenchmarkCase> family_cases(const std::string& family, const FamilyConfig& config) {
  if (family == "sim-leak") {
    return sim_family<double>(family, config, {0.0, 0.1, 0.2, 0.3, 0.4, 0.5},
                              [](const double& leak, SimConfig& s, std::optional<double>&, std::string& name) {
                                s.crosstalk = leak;
                                name = "leak " + dsp::format_number(leak);
                              });
  }
  if (family == "sim-level") {
    return sim_family<double>(family, config, kLevels,
                              [](const double& snr, SimConfig&, std::optional<double>& level, std::string& name) {
                                level = snr;
                                name = level_name(snr);
                              });
  }
  if (family == "sim-type") {
    return sim_family<bool>(family, config, {true, false},
                            [](const bool& bursty, SimConfig& s, std::optional<double>& level, std::string& name) {
                              level = 0.0;
                              if (!bursty) s.burst_gain = 1.0;
                              name = bursty ? "bursty" : "tonic";
                            });
  }
  if (family == "sim-path") {
    return sim_family<bool>(family, config, {false, true},
                            [](const bool& nonlinear, SimConfig& s, std::optional<double>& level, std::string& name) {
                              level = 0.0;
                              s.crosstalk = 0.15;
                              if (nonlinear) s.nonlinear_knee = 3.0;
                              name = nonlinear ? "nonlinear" : "linear";
                            });
  }
  if (family == "eeg-level") {
    std::vector<EegMember> members;
    for (const double snr : kLevels) members.push_back({.name = level_name(snr), .snr = snr});
    return eeg_family(family, config, members);
  }
  if (family == "eeg-leak") {
    std::vector<EegMember> members;
    for (const double leak : {0.0, 0.15, 0.3, 0.5}) members.push_back({.name = "leak " + dsp::format_number(leak), .leak = leak});
    return eeg_family(family, config, members);
  }
  if (family == "eeg-type") {
    return eeg_family(family, config, {{.name = "bursty", .type = NoiseType::bursty}, {.name = "tonic", .type = NoiseType::tonic}});
  }
  if (family == "sim-rate") {
    // The ring model's nonlinear path at the amplifier rates users run, with
    // noise up to the rate's Nyquist: the whole-band rule at 500 and 1000 Hz.
    return sim_family<double>(family, config, {250.0, 500.0, 1000.0},
                              [](const double& fs, SimConfig& s, std::optional<double>& level, std::string& name) {
                                level = 0.0;
                                s.fs = fs;
                                s.crosstalk = 0.15;
                                s.nonlinear_knee = 3.0;
                                name = dsp::format_number(fs) + " Hz";
                              });
  }
  if (family == "eeg-uv") {
    // The EMG's size as a lab states it (RMS at the electrode), the
    // default mild compression.
    std::vector<EegMember> members;
    for (const double uv : {15.0, 40.0, 80.0}) members.push_back({.name = dsp::format_number(uv) + " uV", .noise_rms = uv * 1e-6});
    return eeg_family(family, config, members);
  }
  if (family == "eeg-knee") {
    // Strongly compressed inner paths: the knee at 0.4-1x the noise RMS (40
    // uV of EMG), and 80 uV compressed above 20 uV.
    std::vector<EegMember> members;
    for (const double knee : {0.4, 0.7, 1.0}) {
      members.push_back({.name = "40 uV knee " + dsp::format_number(knee), .knee = knee, .noise_rms = 40e-6});
    }
    members.push_back({.name = "80 uV knee 0.25", .knee = 0.25, .noise_rms = 80e-6});
    return eeg_family(family, config, members);
  }
  if (family == "eeg-path") return eeg_family(family, config, {{.name = "linear", .knee = 0.0}, {.name = "nonlinear"}});
  if (family == "ecg-level") {
    std::vector<std::pair<double, double>> members;
    for (const double snr : kLevels) members.emplace_back(snr, 1.0);
    return ecg_mixes(config, family, members);
  }
  if (family == "ecg-trace") return ecg_mixes(config, family, {{20.0, 0.0}, {20.0, 1.0}, {20.0, 3.0}});
  if (family == "ecg-quiet") return ecg_quiet(config);
  if (family == "ecg-real") return ecg_real(config);
  throw std::invalid_argument("unknown benchmark family '" + family + "'");
}

}  // namespace dnfkit::datasets
