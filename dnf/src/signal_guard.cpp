#include "dnfkit/dnf/signal_guard.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <stdexcept>

#include "dnfkit/dsp/butterworth.hpp"
#include "dnfkit/dsp/format.hpp"

namespace dnfkit::dnf {
namespace {

const GuardConfig& validated(const GuardConfig& c) {
  c.validate();
  return c;
}

// The SNR figure of a reading: +-99 dB stand for "no noise" and "all noise"
// (GuardReading::snr_words).
constexpr double kSnrCapDb = GuardReading::kSnrCapDb;

}  // namespace

void GuardConfig::validate() const {
  if (!std::isfinite(gate_low) || gate_low < 0.0) {
    throw std::invalid_argument("guard: gate_low " + dsp::format_number(gate_low) + " Hz must be 0 or positive");
  }
  if (!std::isfinite(matched_removal) || matched_removal < 0.0 || matched_removal > 1.0) {
    // Above 1 the remover would take out more than the noise there: signal.
    throw std::invalid_argument("guard: matched_removal " + dsp::format_number(matched_removal) +
                                " must be between 0 and 1");
  }
  if (!std::isfinite(noise_share) || !(noise_share > 0.0)) {
    throw std::invalid_argument("guard: noise share " + dsp::format_number(noise_share) + " must be positive");
  }
  if (!std::isfinite(noisy_db) || !std::isfinite(quiet_db) || !(quiet_db > noisy_db)) {
    throw std::invalid_argument("guard: quiet_db " + dsp::format_number(quiet_db) + " must exceed noisy_db " +
                                dsp::format_number(noisy_db));
  }
  if (!std::isfinite(time_constant) || time_constant < 1.0) {
    throw std::invalid_argument("guard: time constant " + dsp::format_number(time_constant) + " samples must be at least 1");
  }
}

SignalGuard::SignalGuard(const GuardConfig& config, double fs, double reference_highpass)
    : config_(validated(config)),
      reference_highpass_(reference_highpass),
      d_low_(dsp::butterworth_lowpass(2, fs, reference_highpass)),
      y_low_(dsp::butterworth_lowpass(2, fs, reference_highpass)),
      noise_cross_(config.time_constant),
      noise_remover_(config.time_constant),
      signal_input_(config.time_constant),
      applied_cross_(config.time_constant),
      applied_power_(config.time_constant),
      applied_(config.time_constant),
      gate_signal_(config.time_constant),
      fs_(fs) {
  if (config_.gate_low > 0.0) gate_highpass_.emplace(dsp::butterworth_highpass(2, fs, config_.gate_low));
  if (config_.matched_removal > 0.0) {
    remover_low_.emplace(config.time_constant);
    cross_low_.emplace(config.time_constant);
  }
  if (!config_.bands || !config_.enabled) return;
  // The whole-band rule's octave edges, while a 2nd-order low-pass there is well below Nyquist.
  for (const auto& band : dsp::octave_bands(fs)) {
    if (band.second < 0.4 * fs) band_edges_.push_back(band.second);
  }
  for (const double edge : band_edges_) {
    band_d_.emplace_back(dsp::butterworth_lowpass(2, fs, edge));
    band_y_.emplace_back(dsp::butterworth_lowpass(2, fs, edge));
  }
  band_cross_.assign(band_edges_.size() + 1, dsp::RunningMean(config.time_constant));
  band_power_.assign(band_edges_.size() + 1, dsp::RunningMean(config.time_constant));
  band_gain_.assign(band_edges_.size() + 1, 1.0);
}

double SignalGuard::scaled_by_band(double d, double y) noexcept {
  double scaled = 0.0, d_rest = d, y_rest = y;
  for (std::size_t b = 0; b < band_gain_.size(); ++b) {
    double d_band = d_rest, y_band = y_rest;
    if (b < band_edges_.size()) {
      d_band = band_d_[b].filter(d_rest);
      y_band = band_y_[b].filter(y_rest);
      d_rest -= d_band;
      y_rest -= y_band;
    }
    scaled += band_gain_[b] * y_band;
    const double cross = band_cross_[b].push(d_band * y_band), power = band_power_[b].push(y_band * y_band);
    band_gain_[b] = power > 0.0 ? std::clamp(cross / power, 0.0, 1.0) : 1.0;
  }
  return scaled;
}

double SignalGuard::fraction_for(double snr_db) const noexcept {
  if (!config_.enabled) return 1.0;
  return std::clamp((config_.quiet_db - snr_db) / (config_.quiet_db - config_.noisy_db), 0.0, 1.0);
}

double SignalGuard::apply(double d, double y, bool active, bool counted) noexcept {
  if (!std::isfinite(d) || !std::isfinite(y)) {
    // Nothing to learn from; the averages keep what they had.
    applied_remover_ = y;
    return d - y;
  }
  if (!active) {
    const double d_low = d_low_.filter(d);
    if (gate_highpass_) (void)gate_highpass_->filter(d_low);
    (void)y_low_.filter(y);
    applied_remover_ = y;
    return d - y;
  }
  if (!band_gain_.empty()) y = scaled_by_band(d, y);
  const double d_low = d_low_.filter(d), y_low = y_low_.filter(y);
  const double d_high = d - d_low, y_high = y - y_low;
  noise_cross_.push(d_high * y_high);
  noise_remover_.push(y_high * y_high);
  signal_input_.push(d_low * d_low);
  // Without a gate band the gate's signal is the whole band's (one average, not two).
  const double d_gate = gate_highpass_ ? gate_highpass_->filter(d_low) : d_low;
  if (gate_highpass_) gate_signal_.push(d_gate * d_gate);
  Moments now{.noise_cross = noise_cross_.value(), .noise_remover = noise_remover_.value(),
              .signal_input = signal_input_.value(), .gate_signal = gate_signal()};
  fraction_ = fraction_for(reading(now).snr_db);
  if (remover_low_) {
    remover_low_->push(y_low * y_low);
    cross_low_->push(d_low * y_low);
    fraction_ = std::max(fraction_, matched_fraction(noise_in_signal_band(now)));
  }
  const double applied_low = fraction_ * y_low;
  applied_cross_.push(d_low * applied_low);
  applied_power_.push(applied_low * applied_low);
  applied_.push(fraction_);
  if (counted) {
    ++counted_;
    held_ += fraction_ < 0.5;
    total_.noise_cross += d_high * y_high;
    total_.noise_remover += y_high * y_high;
    total_.signal_input += d_low * d_low;
    total_.applied_cross += d_low * applied_low;
    total_.applied_power += applied_low * applied_low;
    total_.applied += fraction_;
    total_.gate_signal += d_gate * d_gate;
  }
  applied_remover_ = fraction_ * y;
  if (octaves_) octaves_->push(d, d - applied_remover_, counted);
  return d - applied_remover_;
}

namespace {

std::optional<dsp::BandChange> worst_of(const std::vector<dsp::BandChange>& bands) {
  const auto* w = dsp::worst_band(bands);
  return w ? std::optional(*w) : std::nullopt;
}

}  // namespace

void SignalGuard::watch_bands() {
  if (!octaves_) octaves_.emplace(fs_, config_.time_constant);
}

std::optional<dsp::BandChange> SignalGuard::worst_band_recent() const {
  return octaves_ && counted_ ? worst_of(octaves_->recent()) : std::nullopt;
}

std::optional<dsp::BandChange> SignalGuard::worst_band_overall() const {
  return octaves_ ? worst_of(octaves_->overall()) : std::nullopt;
}

double SignalGuard::noise_in_signal_band(const Moments& m) const noexcept {
  return config_.noise_share * std::max(0.0, 2.0 * m.noise_cross - m.noise_remover);
}

double SignalGuard::matched_fraction(double noise) const noexcept {
  const double power = remover_low_->value(), cross = cross_low_->value();
  if (!config_.enabled || !(power > 0.0)) return 0.0;
  double a = std::min(1.0, noise / power);
  // 2 a C - a^2 P <= m N holds for every a up to the smaller root of its
  // equality; with C <= 0, or no real root, for every a.
  const double discriminant = cross * cross - power * config_.matched_removal * noise;
  if (cross > 0.0 && discriminant > 0.0) a = std::min(a, (cross - std::sqrt(discriminant)) / power);
  return a;
}

GuardReading SignalGuard::reading(const Moments& m) const noexcept {
  GuardReading r;
  const double noise = noise_in_signal_band(m);
  const double signal = std::max(0.0, m.signal_input - noise);
  // The gate's SNR, in its band (the whole signal band without gate_low).
  const double gate_signal = std::max(0.0, m.gate_signal - noise);
  if (noise > 0.0) {
    r.snr_db = gate_signal > 0.0 ? std::clamp(10.0 * std::log10(gate_signal / noise), -kSnrCapDb, kSnrCapDb) : -kSnrCapDb;
  } else {
    r.snr_db = kSnrCapDb;
  }
  r.applied = m.applied;
  if (signal > 0.0) {
    const double taken_beyond = 2.0 * m.applied_cross - m.applied_power - noise;
    r.loss_db = taken_beyond > 0.0 ? 10.0 * std::log10(std::max(1e-12, 1.0 - taken_beyond / signal)) : 0.0;
    r.added = std::max(0.0, m.applied_power - noise) / signal;
  }
  return r;
}

double SignalGuard::gate_signal() const noexcept {
  return gate_highpass_ ? gate_signal_.value() : signal_input_.value();
}

GuardReading SignalGuard::recent() const noexcept {
  return reading({noise_cross_.value(), noise_remover_.value(), signal_input_.value(), applied_cross_.value(),
                  applied_power_.value(), applied_.value(), gate_signal()});
}

GuardReading SignalGuard::overall() const noexcept {
  if (counted_ == 0) return {};
  const double n = static_cast<double>(counted_);
  return reading({total_.noise_cross / n, total_.noise_remover / n, total_.signal_input / n, total_.applied_cross / n,
                  total_.applied_power / n, total_.applied / n, total_.gate_signal / n});
}

double SignalGuard::held_back_share() const noexcept {
  return counted_ ? static_cast<double>(held_) / static_cast<double>(counted_) : 0.0;
}

void SignalGuard::reset() noexcept {
  d_low_.reset();
  y_low_.reset();
  if (gate_highpass_) gate_highpass_->reset();
  gate_signal_.reset();
  if (remover_low_) {
    remover_low_->reset();
    cross_low_->reset();
  }
  for (auto& f : band_d_) f.reset();
  for (auto& f : band_y_) f.reset();
  for (auto& m : band_cross_) m.reset();
  for (auto& m : band_power_) m.reset();
  std::fill(band_gain_.begin(), band_gain_.end(), 1.0);
  if (octaves_) octaves_->reset();
  for (auto* m : {&noise_cross_, &noise_remover_, &signal_input_, &applied_cross_, &applied_power_, &applied_}) m->reset();
  fraction_ = 0.0;
  applied_remover_ = 0.0;
}

void SignalGuard::archive(dsp::StateArchive& a) {
  d_low_.archive(a);
  y_low_.archive(a);
  if (gate_highpass_) gate_highpass_->archive(a);
  gate_signal_.archive(a);
  if (remover_low_) {
    remover_low_->archive(a);
    cross_low_->archive(a);
  }
  for (auto& f : band_d_) f.archive(a);
  for (auto& f : band_y_) f.archive(a);
  for (auto& m : band_cross_) m.archive(a);
  for (auto& m : band_power_) m.archive(a);
  a.values(std::span<double>(band_gain_));
  for (auto* m : {&noise_cross_, &noise_remover_, &signal_input_, &applied_cross_, &applied_power_, &applied_}) {
    m->archive(a);
  }
  for (double* x : {&total_.noise_cross, &total_.noise_remover, &total_.signal_input, &total_.applied_cross,
                    &total_.applied_power, &total_.applied, &total_.gate_signal, &fraction_, &applied_remover_}) {
    a.value(*x);
  }
  a.value(counted_);
  a.value(held_);
}

std::string GuardReading::snr_text(int decimals) const {
  if (const char* words = snr_words()) return words;
  char text[32];
  std::snprintf(text, sizeof text, "%+.*f dB", decimals, snr_db);
  return text;
}

std::string guard_summary(const SignalGuard& guard) {
  const auto r = guard.overall();
  char text[600];
  const double fr = guard.reference_highpass();
  if (guard.counted() == 0) return "Do-no-harm guard: no sample after the warm-up.";
  const char* mode = guard.config().enabled ? "" : " (off: watching only, the remover applied in full)";
  const int held = static_cast<int>(std::lround(100.0 * guard.held_back_share()));
  // A capped reading in words: "signal-band SNR below 40 Hz: no noise found yet".
  const bool capped = r.snr_words() != nullptr;
  std::snprintf(text, sizeof text,
                "Do-no-harm guard%s: signal-band SNR %s%g Hz%s%s (estimated from the noise the DNF finds "
                "above it); %.0f %% of the remover applied on average, less than half of it %d %% of the time "
                "(stretches with little noise).",
                mode, capped ? "below " : (r.snr_text() + " below ").c_str(), fr, capped ? ": " : "",
                capped ? r.snr_words() : "", 100.0 * r.applied, held);
  std::string out = text;
  if (r.harm()) {
    std::snprintf(text, sizeof text,
                  " WARNING: the output probably lost signal: below %g Hz it took %.1f dB more power out than the "
                  "noise there explains, and added %.1f %% of the signal's power beyond it (see docs/troubleshooting.md "
                  "and docs/design/guard.md).",
                  fr, -r.loss_db, 100.0 * r.added);
  } else {
    std::snprintf(text, sizeof text, " No sign of signal loss (%.1f dB beyond the noise, %.1f %% added): ok.", r.loss_db,
                  100.0 * r.added);
  }
  return out + text;
}

}  // namespace dnfkit::dnf
