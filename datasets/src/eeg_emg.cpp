#include "dnfkit/datasets/eeg_emg.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <numeric>
#include <random>
#include <stdexcept>

#include "dnfkit/dsp/biquad.hpp"
#include "dnfkit/dsp/butterworth.hpp"
#include "dnfkit/dsp/format.hpp"
#include "dnfkit/io/recording.hpp"
#include "dnfkit/dsp/zero_phase.hpp"
#include "dnfkit/io/table.hpp"
#include "levels.hpp"

namespace dnfkit::datasets {
namespace {

namespace fs = std::filesystem;
using detail::band_power;
using detail::mean_of;
using detail::mean_square;

double uniform01(std::mt19937_64& rng) { return static_cast<double>(rng() >> 11) * (1.0 / 9007199254740992.0); }

std::size_t below(std::mt19937_64& rng, std::size_t n) {
  return std::min(n - 1, static_cast<std::size_t>(uniform01(rng) * static_cast<double>(n)));
}

std::vector<fs::path> tsv_files(const fs::path& folder) {
  if (!fs::is_directory(folder)) {
    throw std::runtime_error("semi-synthetic EEG with real EMG: folder " + folder.string() +
                             " not found (the shared data sets, ../shared/datasets, hold ring-eeg/ and ecg-emg/)");
  }
  auto files = io::files_in(folder, ".tsv");
  if (files.empty()) throw std::runtime_error("semi-synthetic EEG with real EMG: no .tsv file in " + folder.string());
  return files;
}

const std::vector<double>& column(const io::Table& table, std::size_t c, const fs::path& file) {
  if (table.columns.size() <= c) {
    throw std::runtime_error(file.string() + ": " + std::to_string(table.columns.size()) + " columns, need " +
                             std::to_string(c + 1));
  }
  return table.columns[c];
}

}  // namespace

void EegEmgConfig::validate() const {
  using dsp::format_number;
  auto fail = [](const std::string& what) { throw std::invalid_argument("semi-synthetic EEG with real EMG: " + what); };
  if (!std::isfinite(fs) || fs < 100.0) fail("fs " + format_number(fs) + " Hz must be at least 100 Hz");
  if (!(emg_highpass > 0.0) || !(emg_highpass < fs / 2)) fail("EMG high-pass must lie in (0, fs/2)");
  if (!(window * fs >= 16.0) || !std::isfinite(window)) fail("window " + format_number(window) + " s is too short");
  if (!(quantile >= 0.0 && quantile < 1.0)) fail("quantile " + format_number(quantile) + " must lie in [0, 1)");
  if (!(crossfade >= 0.0) || !(crossfade < window)) fail("cross-fade must be shorter than a window");
  if (!std::isfinite(input_snr_db)) fail("input SNR must be finite");
  if (!std::isfinite(leak) || std::abs(leak) > 10.0) fail("leak " + format_number(leak) + " is implausible");
  if (!std::isfinite(ring_gain)) fail("ring gain must be finite");
  if (!std::isfinite(knee) || knee < 0.0) fail("knee must be 0 (linear) or positive");
  if (!std::isfinite(noise_rms) || noise_rms < 0.0) fail("noise RMS must be 0 (use the input SNR) or positive");
  if (static_cast<double>(ring_delay) > fs) fail("ring delay is over a second");
}

std::vector<std::vector<double>> muscle_segments(std::span<const std::vector<double>> emg_channels,
                                                 const EegEmgConfig& c) {
  c.validate();
  const auto w = static_cast<std::size_t>(std::lround(c.window * c.fs));
  const auto edge = static_cast<std::size_t>(std::lround(2.0 * c.fs));
  const auto sections = dsp::butterworth_highpass(4, c.fs, c.emg_highpass);
  struct Window {
    std::size_t channel, start;
    double power;
  };
  std::vector<std::vector<double>> filtered;
  std::vector<Window> windows;
  for (std::size_t k = 0; k < emg_channels.size(); ++k) {
    const auto& x = emg_channels[k];
    filtered.push_back(x.size() > 2 * edge + w ? dsp::sosfiltfilt(sections, x) : std::vector<double>{});
    const auto& y = filtered.back();
    for (std::size_t at = edge; !y.empty() && at + w + edge <= y.size(); at += w) {
      windows.push_back({k, at, mean_square(std::span<const double>(y).subspan(at, w))});
    }
  }
  if (windows.empty()) throw std::invalid_argument("semi-synthetic EEG with real EMG: the EMG recordings are too short");
  std::vector<double> powers;
  for (const auto& win : windows) powers.push_back(win.power);
  std::sort(powers.begin(), powers.end());
  const double threshold = powers[static_cast<std::size_t>(c.quantile * static_cast<double>(powers.size() - 1))];
  std::vector<std::vector<double>> segments;
  std::size_t last_channel = SIZE_MAX, last_end = 0;
  for (const auto& win : windows) {
    if (win.power < threshold) continue;
    const auto& y = filtered[win.channel];
    if (win.channel != last_channel || win.start != last_end || segments.empty()) segments.emplace_back();
    segments.back().insert(segments.back().end(), y.begin() + static_cast<std::ptrdiff_t>(win.start),
                           y.begin() + static_cast<std::ptrdiff_t>(win.start + w));
    last_channel = win.channel;
    last_end = win.start + w;
  }
  return segments;
}

std::vector<double> emg_sequence(std::span<const std::vector<double>> segments, std::size_t n, const EegEmgConfig& c) {
  c.validate();
  if (segments.empty()) throw std::invalid_argument("semi-synthetic EEG with real EMG: no EMG segment");
  const auto fade = static_cast<std::size_t>(std::lround(c.crossfade * c.fs));
  for (const auto& s : segments) {
    if (s.size() <= 2 * fade) throw std::invalid_argument("semi-synthetic EEG with real EMG: a segment is shorter than two cross-fades");
  }
  std::mt19937_64 rng(c.seed);
  std::vector<std::size_t> order(segments.size());
  std::iota(order.begin(), order.end(), std::size_t{0});
  for (std::size_t i = order.size(); i > 1; --i) std::swap(order[i - 1], order[below(rng, i)]);
  std::vector<double> out;
  out.reserve(n + segments.front().size());
  std::size_t next = 0;
  // The first segment from a random offset (leaving at least two fades).
  {
    const auto& s = segments[order[next++ % order.size()]];
    const std::size_t from = below(rng, s.size() - 2 * fade);
    out.assign(s.begin() + static_cast<std::ptrdiff_t>(from), s.end());
  }
  while (out.size() < n) {
    const auto& s = segments[order[next++ % order.size()]];
    // Equal-power join of independent noise: cos^2 + sin^2 = 1.
    const std::size_t base = out.size() - fade;
    for (std::size_t j = 0; j < fade; ++j) {
      const double phase = 0.5 * std::numbers::pi * (static_cast<double>(j) + 0.5) / static_cast<double>(fade);
      out[base + j] = out[base + j] * std::cos(phase) + s[j] * std::sin(phase);
    }
    out.insert(out.end(), s.begin() + static_cast<std::ptrdiff_t>(fade), s.end());
  }
  out.resize(n);
  return out;
}

EegEmgRecording mix_eeg_emg(std::span<const double> inner, std::span<const double> outer, std::span<const double> emg,
                            const EegEmgConfig& c) {
  c.validate();
  const std::size_t n = inner.size();
  if (outer.size() != n || emg.size() != n) {
    throw std::invalid_argument("semi-synthetic EEG with real EMG: inner " + std::to_string(n) + ", outer " +
                                std::to_string(outer.size()) + " and EMG " + std::to_string(emg.size()) +
                                " samples differ");
  }
  if (static_cast<double>(n) < 4.0 * c.fs) throw std::invalid_argument("semi-synthetic EEG with real EMG: under 4 s of EEG");
  EegEmgRecording r;
  r.fs = c.fs;
  r.truth.assign(inner.begin(), inner.end());
  // Inner path: 1st-order low-pass at 90 Hz, then tanh compression.
  dsp::BiquadCascade<double> to_inner(dsp::butterworth_lowpass(1, c.fs, std::min(90.0, 0.4 * c.fs)));
  std::vector<double> x(n);
  for (std::size_t i = 0; i < n; ++i) x[i] = to_inner.filter(emg[i]);
  const double uncompressed_rms = std::sqrt(mean_square(x));
  const double knee = c.knee * uncompressed_rms;
  if (knee > 0.0) {
    for (double& v : x) v = knee * std::tanh(v / knee);
  }
  // Ring path: delayed, 2nd-order low-pass at 60 Hz, smaller.
  dsp::BiquadCascade<double> to_ring(dsp::butterworth_lowpass(2, c.fs, std::min(60.0, 0.3 * c.fs)));
  std::vector<double> y(n);
  for (std::size_t i = 0; i < n; ++i) y[i] = c.ring_gain * to_ring.filter(i >= c.ring_delay ? emg[i - c.ring_delay] : 0.0);
  // Level: the inner noise's 1-40 Hz power against the recording's.
  const double noise_power = band_power(x, c.fs);
  if (c.noise_rms > 0.0) {
    r.scale = uncompressed_rms > 0.0 ? c.noise_rms / uncompressed_rms : 0.0;
  } else {
    r.scale = noise_power > 0.0 ? std::sqrt(band_power(inner, c.fs) / noise_power * std::pow(10.0, -c.input_snr_db / 10.0)) : 0.0;
  }
  const double eeg_mean = mean_of(inner);
  r.inner.resize(n);
  r.outer.resize(n);
  r.noise_inner.resize(n);
  r.noise_outer.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    r.noise_inner[i] = r.scale * x[i];
    r.noise_outer[i] = r.scale * y[i];
    r.inner[i] = inner[i] + r.noise_inner[i];
    r.outer[i] = outer[i] + r.noise_outer[i] + c.leak * (inner[i] - eeg_mean);
  }
  return r;
}

std::vector<EegEmgRecording> load_eeg_emg(const std::filesystem::path& datasets, const EegEmgConfig& config) {
  config.validate();
  if (!fs::is_directory(datasets)) {
    throw std::runtime_error("semi-synthetic EEG with real EMG: data sets folder " + datasets.string() +
                             " not found (expected ../shared/datasets with ring-eeg/ and ecg-emg/)");
  }
  const auto eeg_files = tsv_files(datasets / "ring-eeg");
  const auto emg_files = tsv_files(datasets / "ecg-emg");
  std::vector<std::vector<double>> emg;
  for (const auto& f : emg_files) emg.push_back(column(io::read_table(f), 2, f));  // column 3: the EMG reference
  const auto segments = muscle_segments(emg, config);
  std::vector<EegEmgRecording> set;
  for (std::size_t k = 0; k < eeg_files.size(); ++k) {
    const auto table = io::read_table(eeg_files[k]);
    const auto& inner = column(table, 1, eeg_files[k]);
    const auto& outer = column(table, 2, eeg_files[k]);
    auto c = config;
    c.seed = config.seed + k;
    auto r = mix_eeg_emg(inner, outer, emg_sequence(segments, inner.size(), c), c);
    r.name = eeg_files[k].filename().string();
    set.push_back(std::move(r));
  }
  return set;
}

}  // namespace dnfkit::datasets
