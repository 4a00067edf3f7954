#include "dnfkit/datasets/simulator.hpp"

#include <cmath>
#include <numbers>
#include <random>
#include <stdexcept>

#include "dnfkit/dsp/biquad.hpp"
#include "dnfkit/dsp/butterworth.hpp"
#include "dnfkit/dsp/fir.hpp"
#include "dnfkit/dsp/format.hpp"
#include "random.hpp"

namespace dnfkit::datasets {
namespace {

using dsp::BiquadCascade;
using detail::Gaussian;

double burst_envelope(const SimConfig& c, double t) {
  const double phase = std::fmod(t, c.burst_period);
  return t >= c.burst_period && phase < c.burst_length ? c.burst_gain : 1.0;
}

// The nonlinear path of the inner electrode (SimConfig::nonlinear_knee):
// k tanh(x / k), k = knee times the RMS of x outside the bursts.
void compress_inner_noise(const SimConfig& c, double fs, std::vector<double>& x) {
  double sum = 0.0;
  std::size_t count = 0;
  for (std::size_t i = 0; i < x.size(); ++i) {
    if (burst_envelope(c, static_cast<double>(i) / fs) == 1.0) {
      sum += x[i] * x[i];
      ++count;
    }
  }
  const double rms = count > 0 ? std::sqrt(sum / static_cast<double>(count)) : 0.0;
  const double knee = c.nonlinear_knee * rms;
  if (!(knee > 0.0)) return;
  for (double& v : x) v = knee * std::tanh(v / knee);
}

SimRecording published(const SimConfig& c) {
  SimRecording r;
  r.fs = 500.0;
  const auto n = static_cast<std::size_t>(c.seconds * r.fs);
  Gaussian noise_source(c.seed), signal_source(c.seed ^ 0x5DEECE66DULL);
  BiquadCascade<double> noise_filter(dsp::butterworth_bandpass(2, r.fs, 15.0, 85.0));
  BiquadCascade<double> signal_filter(dsp::butterworth_lowpass(2, r.fs, 17.0));
  std::vector<double> noise(n), signal(n);
  for (std::size_t i = 0; i < n; ++i) {
    const double t = static_cast<double>(i) / r.fs;
    noise[i] = noise_filter.filter(noise_source(15e-6)) * burst_envelope(c, t);
    signal[i] = signal_filter.filter(signal_source(35e-6));
  }
  std::vector<double> noise_inner = noise;
  if (c.nonlinear_knee > 0.0) {
    dsp::FirFilter<double> to_inner({0.9, 0.35, -0.1});
    for (auto& v : noise_inner) v = to_inner.filter(v);
    compress_inner_noise(c, r.fs, noise_inner);
  }
  for (std::size_t i = 0; i < n; ++i) {
    r.inner.push_back(noise_inner[i] + signal[i]);
    r.outer.push_back(noise[i] + c.published_crosstalk * signal[i]);
    r.trigger.push_back(0.0);
    r.clean.push_back(signal[i]);
    r.noise.push_back(noise_inner[i]);
  }
  return r;
}

SimRecording ring(const SimConfig& c) {
  SimRecording r;
  r.fs = c.fs;
  const auto n = static_cast<std::size_t>(c.seconds * c.fs);
  Gaussian g(c.seed);
  // 1/f-like background: white noise through a one-pole low-pass at 1 Hz
  // plus a weaker broadband part; alpha: 10 Hz band noise.
  BiquadCascade<double> background(dsp::butterworth_lowpass(1, c.fs, 1.0));
  BiquadCascade<double> alpha(dsp::butterworth_bandpass(2, c.fs, 8.5, 11.5));
  BiquadCascade<double> emg(dsp::butterworth_bandpass(2, c.fs, 20.0, std::min(120.0, 0.45 * c.fs)));
  // Two different paths from the muscle to the electrodes.
  dsp::FirFilter<double> to_inner({0.9, 0.35, -0.1}), to_ring({0.6, 0.5, 0.25, -0.05});

  const auto evoked = p300_waveform(c.fs);
  const std::size_t ep_len = evoked.size();
  std::vector<double> ep(n, 0.0);
  r.trigger.assign(n, 0.0);
  for (double t = g.uniform(7.0, 13.0); t < c.seconds - 1.0; t += g.uniform(7.0, 13.0)) {
    const auto at = static_cast<std::size_t>(t * c.fs);
    r.trigger[at] = 1.0;
    for (std::size_t i = 0; i < ep_len && at + i < n; ++i) ep[at + i] += evoked[i];
  }

  std::vector<double> eeg(n), noise_inner(n), noise_ring(n);
  for (std::size_t i = 0; i < n; ++i) {
    const double t = static_cast<double>(i) / c.fs;
    eeg[i] = background.filter(g(60e-6)) + g(1.5e-6) + alpha.filter(g(12e-6)) + ep[i];
    const double muscle = emg.filter(g(15e-6)) * burst_envelope(c, t);
    noise_inner[i] = to_inner.filter(muscle);
    noise_ring[i] = to_ring.filter(muscle);
  }
  if (c.nonlinear_knee > 0.0) compress_inner_noise(c, c.fs, noise_inner);
  for (std::size_t i = 0; i < n; ++i) {
    r.inner.push_back(eeg[i] + noise_inner[i]);
    r.outer.push_back(noise_ring[i] + c.crosstalk * eeg[i]);
    r.clean.push_back(eeg[i]);
    r.noise.push_back(noise_inner[i]);
  }
  return r;
}

}  // namespace

void SimConfig::validate() const {
  using dsp::format_number;
  if (!std::isfinite(fs) || fs < 100.0) {
    throw std::invalid_argument("sim: fs " + format_number(fs) + " Hz must be at least 100 Hz");
  }
  if (!std::isfinite(seconds) || seconds <= 0.0 || seconds > 24 * 3600.0) {
    throw std::invalid_argument("sim: duration " + format_number(seconds) + " s must be in (0, 86400]");
  }
  if (!std::isfinite(crosstalk) || std::abs(crosstalk) > 10.0) {
    throw std::invalid_argument("sim: crosstalk " + format_number(crosstalk) + " is implausible");
  }
  if (!std::isfinite(published_crosstalk) || std::abs(published_crosstalk) > 10.0) {
    throw std::invalid_argument("sim: published crosstalk " + format_number(published_crosstalk) + " is implausible");
  }
  if (!std::isfinite(nonlinear_knee) || nonlinear_knee < 0.0) {
    throw std::invalid_argument("sim: nonlinear knee " + format_number(nonlinear_knee) + " must be 0 (off) or positive");
  }
  if (!(burst_period > burst_length) || !(burst_length >= 0.0)) {
    throw std::invalid_argument("sim: burst length must be shorter than the burst period");
  }
}

SimRecording simulate(const SimConfig& config) {
  config.validate();
  return config.model == SimModel::published ? published(config) : ring(config);
}

std::vector<double> p300_waveform(double fs, double peak) {
  // 800 ms: a Gaussian peak at 300 ms (sd 50 ms) with a dip of a fifth of
  // the peak at 150 ms (sd 30 ms).
  std::vector<double> evoked(static_cast<std::size_t>(0.8 * fs));
  for (std::size_t i = 0; i < evoked.size(); ++i) {
    const double t = static_cast<double>(i) / fs;
    evoked[i] = peak * (std::exp(-0.5 * std::pow((t - 0.3) / 0.05, 2)) - 0.2 * std::exp(-0.5 * std::pow((t - 0.15) / 0.03, 2)));
  }
  return evoked;
}

SimModel parse_sim_model(const std::string& name) {
  if (name == "ring" || name == "default") return SimModel::ring;
  if (name == "published") return SimModel::published;
  throw std::invalid_argument("unknown simulation model '" + name + "' (expected ring or published)");
}

}  // namespace dnfkit::datasets
