#include "dnfkit/dnf/noise_canceller.hpp"

#include <cmath>
#include <stdexcept>
#include <string>

#include "dnfkit/dsp/butterworth.hpp"
#include "dnfkit/dsp/format.hpp"

namespace dnfkit::dnf {
namespace {

using dsp::format_number;

std::optional<dsp::BiquadCascade<double>> prefilter(const PrefilterConfig& p, double fs, double highpass) {
  if (!p.enabled) return std::nullopt;
  return dsp::BiquadCascade<double>(prefilter_sections(p, fs, highpass));
}

const CancellerConfig& validated(const CancellerConfig& c) {
  c.validate();
  return c;
}


}  // namespace

std::vector<dsp::SecondOrderSection> prefilter_sections(const PrefilterConfig& p, double fs, double highpass) {
  if (!p.enabled) return {};
  auto sections = dsp::butterworth_highpass(p.order, fs, highpass);
  if (p.mains > 0.0) {
    const auto notch = dsp::butterworth_bandstop(p.order, fs, p.mains - p.mains_width / 2, p.mains + p.mains_width / 2);
    sections.insert(sections.end(), notch.begin(), notch.end());
  }
  return sections;
}

std::vector<double> clean_as_output(std::span<const double> clean, const CancellerConfig& c) {
  auto f = prefilter(c.prefilter, c.fs, c.prefilter.signal_highpass);
  dsp::DelayLine<double> delay(c.dnf.delay() + 1);
  std::vector<double> out;
  out.reserve(clean.size());
  for (double v : clean) {
    delay.push(f ? f->filter(v) : v);
    out.push_back(delay[c.dnf.delay()]);
  }
  return out;
}

void CancellerConfig::validate() const {
  if (!std::isfinite(fs) || fs <= 0.0) {
    throw std::invalid_argument("sampling rate " + format_number(fs) + " Hz must be positive");
  }
  if (prefilter.enabled && prefilter.mains != 0.0 && !(prefilter.mains_width > 0.0)) {
    throw std::invalid_argument("mains band-stop width " + format_number(prefilter.mains_width) +
                                " Hz must be positive");
  }
  dnf.validate();
  dsp::LmsConfig{.taps = dnf.taps, .step = lms_step}.validate();
  dsp::LmsConfig{.taps = dnf.taps, .step = nlms_step, .normalised = true}.validate();
}

CancellerConfig CancellerConfig::defaults_for(double fs) {
  CancellerConfig c;
  c.fs = fs;
  c.set_taps(std::max<std::size_t>(2, static_cast<std::size_t>(std::lround(fs / 5.0))));
  c.dnf.power_time_constant = 10.0 * fs;
  return c;
}

void CancellerConfig::set_taps(std::size_t taps) {
  dnf.taps = taps;
  dnf.warmup = static_cast<std::size_t>(std::lround(3.0 * fs / 0.5)) + taps;
}

template <class T>
BasicNoiseCanceller<T>::BasicNoiseCanceller(const CancellerConfig& config)
    : config_(validated(config)),
      signal_prefilter_(prefilter(config.prefilter, config.fs, config.prefilter.signal_highpass)),
      reference_prefilter_(prefilter(config.prefilter, config.fs, config.prefilter.reference_highpass)),
      dnf_(config.dnf),
      reference_delay_(config.dnf.delay() + 1),
      trigger_delay_(config.dnf.delay() + 1),
      lms_({.taps = config.dnf.taps, .step = config.lms_step}),
      nlms_({.taps = config.dnf.taps, .step = config.nlms_step, .normalised = true}) {}

template <class T>
std::size_t BasicNoiseCanceller<T>::nonfinite_events() const noexcept {
  return (signal_prefilter_ ? signal_prefilter_->nonfinite_events() : 0) +
         (reference_prefilter_ ? reference_prefilter_->nonfinite_events() : 0);
}

template <class T>
CleanedSample BasicNoiseCanceller<T>::process(double signal, double reference, double trigger) {
  const double s = signal_prefilter_ ? signal_prefilter_->filter(signal) : signal;
  const double r = reference_prefilter_ ? reference_prefilter_->filter(reference) : reference;
  CleanedSample out;
  out.dnf = dnf_.filter(s, r);
  out.remover = dnf_.remover();
  out.signal = dnf_.delayed_signal();
  trigger_delay_.push(trigger);
  out.trigger = trigger_delay_[delay()];
  reference_delay_.push(r);
  out.reference = reference_delay_[delay()];
  if (!config_.baselines) return out;

  out.laplace = out.signal - out.reference;
  if (!std::isfinite(s) || !std::isfinite(r)) {
    // The DNF has already reset itself; the baselines restart their windows.
    lms_.reset();
    nlms_.reset();
    out.lms = out.nlms = out.laplace;
    return out;
  }
  // The same unit-RMS scaling as the DNF's, from the DNF's running powers.
  const double in_scale = dsp::inverse_rms(dnf_.reference_power());
  const double out_scale = std::sqrt(dnf_.signal_power());
  const double learn_scale = out_scale > 0.0 ? 1.0 / out_scale : 0.0;
  const bool learn = dnf_.samples() > config_.dnf.warmup;
  const auto run = [&](dsp::LmsFilter<double>& f) {
    const double y = f.filter(r * in_scale) * out_scale;
    const double e = out.signal - y;
    if (learn) f.update(e * learn_scale);
    return e;
  };
  out.lms = run(lms_);
  out.nlms = run(nlms_);
  return out;
}

template class BasicNoiseCanceller<double>;
template class BasicNoiseCanceller<float>;

CancellerBank::CancellerBank(const CancellerConfig& config, std::vector<ChannelRoute> routes, std::size_t frame_width)
    : routes_(std::move(routes)), frame_width_(frame_width) {
  if (routes_.empty()) throw std::invalid_argument("CancellerBank: no channel to clean");
  for (const auto& r : routes_) {
    if (r.signal >= frame_width_ || r.reference >= frame_width_) {
      throw std::invalid_argument("CancellerBank: channel " + std::to_string(r.signal) + " or reference " +
                                  std::to_string(r.reference) + " outside a frame of " +
                                  std::to_string(frame_width_) + " channels");
    }
    chains_.emplace_back(config);
  }
}

void CancellerBank::process(std::span<const double> frame, std::span<double> out) {
  if (frame.size() != frame_width_ || out.size() != chains_.size()) {
    throw std::invalid_argument("CancellerBank::process: frame of " + std::to_string(frame.size()) +
                                " and output of " + std::to_string(out.size()) + " samples, expected " +
                                std::to_string(frame_width_) + " and " + std::to_string(chains_.size()));
  }
  for (std::size_t c = 0; c < chains_.size(); ++c) {
    out[c] = chains_[c].process(frame[routes_[c].signal], frame[routes_[c].reference]).dnf;
  }
}

}  // namespace dnfkit::dnf
