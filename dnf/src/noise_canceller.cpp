#include "dnfkit/dnf/noise_canceller.hpp"

#include <algorithm>
#include <thread>
#include <cmath>
#include <stdexcept>
#include <string>

#include "dnfkit/dsp/butterworth.hpp"
#include "dnfkit/dsp/format.hpp"
#include "dnfkit/dsp/zero_phase.hpp"

namespace dnfkit::dnf {

const std::vector<std::string_view>& compared_columns() {
  static const auto columns = [] {
    std::vector<std::string_view> c{signal_column, dnf_column};
    for (const auto* type : baseline_types()) {
      if (type->reported) c.insert(c.end(), type->columns.begin(), type->columns.end());
    }
    return c;
  }();
  return columns;
}

std::string_view column_title(std::string_view column) {
  if (column == signal_column) return "inner";
  if (column == dnf_column) return "DNF";
  const auto* type = baseline_of_column(column);
  return type && type->columns.size() == 1 ? type->title : column;
}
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

// What differs between two DNF settings that decide its shape and timing,
// as "taps 150 against 50"; empty when they agree.
std::string shape_difference(const DnfConfig& have, const DnfConfig& want) {
  std::string d;
  const auto note = [&](const char* what, std::size_t a, std::size_t b) {
    if (a != b) d += (d.empty() ? "" : ", ") + std::string(what) + " " + std::to_string(a) + " against " + std::to_string(b);
  };
  note("taps", have.taps, want.taps);
  note("references", have.references, want.references);
  note("layers", have.layers, want.layers);
  note("delay", have.delay(), want.delay());
  return d;
}

}  // namespace

std::size_t PrefilterConfig::settling_samples(double fs) const {
  if (!enabled) return 0;
  const double slowest = std::min(signal_highpass, reference_highpass);
  return static_cast<std::size_t>(std::lround(3.0 * fs / slowest));
}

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

CancellerSettings no_baselines() {
  CancellerSettings s;
  for (const auto* t : baseline_types()) s[std::string(t->enabled_key)] = false;
  return s;
}

CancellerSettings only_baselines(std::span<const std::string_view> names) {
  auto s = no_baselines();
  for (const auto name : names) {
    const auto* t = find_baseline(name);
    if (!t) {
      std::string known;
      for (const auto* b : baseline_types()) known += (known.empty() ? "" : ", ") + std::string(b->name);
      throw std::invalid_argument("no baseline '" + std::string(name) + "' (the baselines: " + known + ")");
    }
    s[std::string(t->enabled_key)] = true;
  }
  return s;
}

bool CancellerConfig::operator==(const CancellerConfig& o) const {
  if (!(fs == o.fs && prefilter == o.prefilter && dnf == o.dnf && guard == o.guard)) return false;
  for (const auto* t : baseline_types()) {
    for (const auto& spec : t->settings) {
      if (setting_or_default(baselines, spec) != setting_or_default(o.baselines, spec)) return false;
    }
  }
  return true;
}

ChainShape CancellerConfig::shape() const {
  return {.fs = fs, .taps = dnf.taps, .references = dnf.references, .warmup = dnf.warmup,
          .power_time_constant = dnf.power_time_constant};
}

std::vector<const CancellerType*> CancellerConfig::active_baselines() const {
  std::vector<const CancellerType*> active;
  for (const auto* t : baseline_types()) {
    if (is_enabled(*t, baselines)) active.push_back(t);
  }
  return active;
}

std::vector<std::string> CancellerConfig::columns() const {
  std::vector<std::string> c{std::string(signal_column), std::string(dnf_column), std::string(remover_column)};
  for (const auto* t : active_baselines()) {
    for (const auto col : t->columns) c.emplace_back(col);
  }
  c.emplace_back(trigger_column);
  c.emplace_back(reference_column);
  return c;
}

void CancellerConfig::validate() const {
  if (!std::isfinite(fs) || fs <= 0.0) {
    throw std::invalid_argument("sampling rate " + format_number(fs) + " Hz must be positive");
  }
  if (prefilter.enabled) {
    for (const double f : {prefilter.signal_highpass, prefilter.reference_highpass}) {
      if (!(f > 0.0 && f < fs / 2)) {
        throw std::invalid_argument("high-pass " + format_number(f) + " Hz must lie between 0 and fs/2 = " +
                                    format_number(fs / 2) + " Hz");
      }
    }
    if (prefilter.order < 1 || prefilter.order > 16) {
      throw std::invalid_argument("pre-filter order " + std::to_string(prefilter.order) + " must be 1..16");
    }
  }
  if (prefilter.enabled && prefilter.mains != 0.0 && !(prefilter.mains_width > 0.0)) {
    throw std::invalid_argument("mains band-stop width " + format_number(prefilter.mains_width) +
                                " Hz must be positive");
  }
  if (prefilter.enabled && prefilter.mains > 0.0 && !prefilter.mains_band_fits(fs)) {
    // Caught here, where the settings are read, rather than when the chain is built.
    throw std::invalid_argument("mains band-stop " + format_number(prefilter.mains) + " +- " +
                                format_number(prefilter.mains_width / 2) + " Hz must lie between 0 and fs/2 = " +
                                format_number(fs / 2) + " Hz (set mains = 0 for no band-stop)");
  }
  // The DNF holds it per sample; the chain's key gives it in Hz.
  if (!std::isfinite(dnf.net_highpass) || dnf.net_highpass < 0.0 || dnf.net_highpass >= 0.5) {
    throw std::invalid_argument("dnf.net_highpass " + format_number(dnf.net_highpass * fs) + " Hz must lie in [0, fs/2 = " +
                                format_number(fs / 2) + " Hz) (0: the net learns the whole band)");
  }
  if (!std::isfinite(dnf.wiener_highpass) || dnf.wiener_highpass < 0.0 || dnf.wiener_highpass >= 0.5) {
    throw std::invalid_argument("dnf.wiener_highpass " + format_number(dnf.wiener_highpass * fs) +
                                " Hz must lie in [0, fs/2 = " + format_number(fs / 2) +
                                " Hz) (0: the Wiener stage learns the whole band)");
  }
  dnf.validate();
  guard.validate();
  if (prefilter.enabled && guard.gate_low > 0.0 && !(guard.gate_low < prefilter.reference_highpass)) {
    throw std::invalid_argument("guard.gate_low " + format_number(guard.gate_low) +
                                " Hz must lie below prefilter.reference_highpass = " +
                                format_number(prefilter.reference_highpass) + " Hz: the gate's band runs between them");
  }
  for (const auto& [key, value] : baselines) {
    bool declared = false;
    for (const auto* t : baseline_types()) {
      for (const auto& spec : t->settings) declared = declared || spec.dotted() == key;
    }
    if (!declared) throw std::invalid_argument("no baseline setting " + key);
  }
  for (const auto* t : baseline_types()) t->validate(baselines, shape());
}

CancellerConfig CancellerConfig::defaults_for(double fs) {
  CancellerConfig c;
  c.fs = fs;
  c.dnf.taps = std::max<std::size_t>(2, static_cast<std::size_t>(std::lround(fs / 5.0)));
  c.dnf.warmup = c.default_warmup();
  c.dnf.power_time_constant = 10.0 * fs;
  c.dnf.burst_time_constant = fs;
  c.dnf.burst_exponent = 3.0;
  // The linear stage at the NLMS column's step: the DNF starts from what
  // NLMS gives and the net adds what it can (signal-preservation.md, attempt 11).
  c.dnf.linear_rate = 0.05;
  // The net learns the linear stage's residual above 5 Hz: below it the
  // residual is EEG the net cannot predict, and learning it filled an EEG
  // band with junk (signal-preservation.md, attempt 11: 0, 5, 10, 20, 30, 40 Hz).
  c.dnf.net_highpass = 5.0 / fs;
  // No Wiener stage by default: at its best setting (step 0.03 above 40 Hz)
  // it gained up to +0.75 dB on the families, but put +3.6 dB of its own
  // products into 8-16 Hz of one EEG recording of the report part, against
  // the whole-band rule (signal-preservation.md, attempt 12).
  c.guard.time_constant = 5.0 * fs;
  // A band-stop that does not fit below Nyquist has nothing to stop: the
  // amplifier's anti-alias filter has already removed the mains there.
  if (!c.prefilter.mains_band_fits(fs)) c.prefilter.mains = 0.0;
  return c;
}

std::size_t CancellerConfig::default_warmup() const { return prefilter.settling_samples(fs) + dnf.taps; }

PrecisionAwareDnf::PrecisionAwareDnf(const DnfConfig& config, bool single_precision)
    : f_(single_precision ? std::variant<DeepNeuronalFilter, DeepNeuronalFilterFloat>(std::in_place_index<1>, config)
                          : std::variant<DeepNeuronalFilter, DeepNeuronalFilterFloat>(std::in_place_index<0>, config)) {}

PrecisionAwareDnf PrecisionAwareDnf::load(std::istream& in, bool single_precision) {
  if (single_precision) {
    return PrecisionAwareDnf(std::variant<DeepNeuronalFilter, DeepNeuronalFilterFloat>(std::in_place_index<1>,
                                                                                       DeepNeuronalFilterFloat::load(in)));
  }
  return PrecisionAwareDnf(
      std::variant<DeepNeuronalFilter, DeepNeuronalFilterFloat>(std::in_place_index<0>, DeepNeuronalFilter::load(in)));
}

NoiseCanceller::NoiseCanceller(const CancellerConfig& config, bool single_precision)
    : config_(validated(config)),
      signal_prefilter_(prefilter(config.prefilter, config.fs, config.prefilter.signal_highpass)),
      dnf_(config.dnf, single_precision),
      baseline_types_(config_.active_baselines()),
      columns_(config_.columns()),
      reference_delays_(config.dnf.references, dsp::DelayLine<double>(config.dnf.delay() + 1)),
      trigger_delay_(config.dnf.delay() + 1),
      row_(columns_.size(), 0.0),
      filtered_(config.dnf.references, 0.0),
      delayed_references_(config.dnf.references, 0.0),
      last_references_(config.dnf.references, 0.0) {
  if (auto f = prefilter(config.prefilter, config.fs, config.prefilter.reference_highpass)) {
    reference_prefilters_.assign(config.dnf.references, *f);
  }
  std::size_t first = kRemover + 1;
  for (const auto* t : baseline_types_) {
    baselines_.push_back(t->make(config_.baselines, config_.shape()));
    baseline_first_.push_back(first);
    first += t->columns.size();
  }
  if (config_.prefilter.enabled) guard_.emplace(config_.guard, config_.fs, config_.prefilter.reference_highpass);
  if (guard_ && config_.guard.baselines) {
    baseline_guards_.assign(first - (kRemover + 1), *guard_);
  }
  if (signal_prefilter_) signal_rest_ = dsp::sosfilt_zi(signal_prefilter_->sections());
  if (!reference_prefilters_.empty()) reference_rest_ = dsp::sosfilt_zi(reference_prefilters_.front().sections());
  memory_.resize(std::max(signal_rest_.size(), reference_rest_.size()));
}

std::optional<std::size_t> NoiseCanceller::index_of(std::string_view column) const noexcept {
  for (std::size_t i = 0; i < columns_.size(); ++i) {
    if (columns_[i] == column) return i;
  }
  return std::nullopt;
}

std::size_t NoiseCanceller::nonfinite_events() const noexcept {
  std::size_t n = signal_prefilter_ ? signal_prefilter_->nonfinite_events() : 0;
  for (const auto& f : reference_prefilters_) n += f.nonfinite_events();
  return n;
}

std::vector<double> NoiseCanceller::running_state() const {
  dsp::StateWriter out;
  // Writing only reads each value: one visiting function serves both ways.
  const_cast<NoiseCanceller*>(this)->archive(out);
  return out.saved();
}

void NoiseCanceller::restore_running(std::span<const double> state) {
  // A state that does not fit leaves the chain half restored: callers
  // restore into a fresh chain and drop it on error.
  dsp::StateReader in(state);
  archive(in);
  in.finish();
}

void NoiseCanceller::archive(dsp::StateArchive& a) {
  if (signal_prefilter_) signal_prefilter_->archive(a);
  for (auto& f : reference_prefilters_) f.archive(a);
  dnf_.archive(a);
  for (auto& b : baselines_) b->archive(a);
  for (auto& d : reference_delays_) d.archive(a);
  trigger_delay_.archive(a);
  if (guard_) guard_->archive(a);
  for (auto& g : baseline_guards_) g.archive(a);
  a.value(last_signal_);
  a.values(std::span<double>(last_references_));
  a.value(restart_pending_);
}

double NoiseCanceller::cost() const {
  // float moves half the bytes: about half the time of double per weight.
  double c = (single_precision() ? 0.5 : 1.0) * static_cast<double>(dnf_.connections());
  for (const auto* t : baseline_types_) c += t->cost(config_.shape());
  return c;
}

void NoiseCanceller::restore(PrecisionAwareDnf dnf, std::span<const CancellerState> baseline_states) {
  if (const auto d = shape_difference(dnf.config(), config_.dnf); !d.empty()) {
    throw std::invalid_argument("the saved DNF does not fit this chain: " + d);
  }
  if (baseline_states.size() != baselines_.size()) {
    throw std::invalid_argument("the saved chain has " + std::to_string(baseline_states.size()) +
                                " baseline states, the chain " + std::to_string(baselines_.size()) + " baselines");
  }
  for (std::size_t b = 0; b < baselines_.size(); ++b) {
    try {
      baselines_[b]->restore(baseline_states[b]);
    } catch (const std::invalid_argument& e) {
      throw std::invalid_argument(std::string(baseline_types_[b]->name) + ": " + e.what());
    }
  }
  if (dnf.single_precision() != dnf_.single_precision()) {
    throw std::invalid_argument("the saved DNF's arithmetic differs from this chain's");
  }
  dnf_ = std::move(dnf);
}

std::span<const double> NoiseCanceller::process(double signal, std::span<const double> references, double trigger) {
  if (references.size() != filtered_.size()) {
    throw std::invalid_argument("NoiseCanceller: " + std::to_string(references.size()) + " references, the chain has " +
                                std::to_string(filtered_.size()));
  }
  bool finite = std::isfinite(signal);
  for (const double r : references) finite = finite && std::isfinite(r);
  if (finite) {
    if (restart_pending_) {
      // At rest at this sample's value: a high-pass then starts at 0, not
      // with the electrode's whole DC offset as a step.
      const auto start = [&](dsp::BiquadCascade<double>& filter, const std::vector<double>& rest, double x) {
        const std::span<double> m(memory_.data(), rest.size());
        for (std::size_t k = 0; k < rest.size(); ++k) m[k] = rest[k] * x;
        filter.set_memory(m);
      };
      if (signal_prefilter_) start(*signal_prefilter_, signal_rest_, signal);
      for (std::size_t k = 0; k < reference_prefilters_.size(); ++k) {
        start(reference_prefilters_[k], reference_rest_, references[k]);
      }
      restart_pending_ = false;
    }
    last_signal_ = signal;
    std::copy(references.begin(), references.end(), last_references_.begin());
  }
  return step(signal, references, trigger, true);
}

std::span<const double> NoiseCanceller::bridge(double trigger) { return step(last_signal_, last_references_, trigger, false); }

void NoiseCanceller::restart() {
  dnf_.restart();
  for (auto& d : reference_delays_) d.reset();
  trigger_delay_.reset();
  for (auto& b : baselines_) b->restart();
  if (guard_) guard_->reset();
  for (auto& g : baseline_guards_) g.reset();
  restart_pending_ = true;
}

std::span<const double> NoiseCanceller::step(double signal, std::span<const double> references, double trigger,
                                             bool learn) {
  const double s = signal_prefilter_ ? signal_prefilter_->filter(signal) : signal;
  for (std::size_t k = 0; k < filtered_.size(); ++k) {
    filtered_[k] = reference_prefilters_.empty() ? references[k] : reference_prefilters_[k].filter(references[k]);
  }
  double dnf = dnf_.filter(s, filtered_, learn);
  double remover = dnf_.remover();
  const double delayed = dnf_.delayed_signal();
  if (guard_) {
    // The run's reading counts what was learned and cleaned, from the end of
    // the warm-up on (before it the output is the input).
    const bool past_warmup = dnf_.samples() > config_.dnf.warmup;
    dnf = guard_->apply(delayed, remover, past_warmup, learn && past_warmup);
    remover = guard_->applied_remover();
  }
  trigger_delay_.push(trigger);
  for (std::size_t k = 0; k < filtered_.size(); ++k) {
    reference_delays_[k].push(filtered_[k]);
    delayed_references_[k] = reference_delays_[k][delay()];
  }
  row_[kSignal] = delayed;
  row_[kDnf] = dnf;
  row_[kRemover] = remover;
  const Instant instant{.signal = s, .delayed = delayed, .references = filtered_,
                        .delayed_references = delayed_references_, .learn = learn};
  for (std::size_t b = 0; b < baselines_.size(); ++b) {
    baselines_[b]->process(instant, std::span<double>(row_).subspan(baseline_first_[b], baseline_types_[b]->columns.size()));
  }
  if (!baseline_guards_.empty()) {
    const bool past_warmup = dnf_.samples() > config_.dnf.warmup;
    for (std::size_t c = 0; c < baseline_guards_.size(); ++c) {
      double& out = row_[kRemover + 1 + c];
      out = baseline_guards_[c].apply(delayed, delayed - out, past_warmup, learn && past_warmup);
    }
  }
  row_[trigger_index()] = trigger_delay_[delay()];
  row_[reference_index()] = delayed_references_[0];
  return row_;
}

CancellerBank::CancellerBank(std::vector<BankChannel> channels, std::size_t frame_width,
                             std::optional<std::size_t> trigger, std::size_t threads)
    : frame_width_(frame_width), trigger_(trigger) {
  if (channels.empty()) throw std::invalid_argument("CancellerBank: no channel to clean");
  if (trigger_ && *trigger_ >= frame_width_) {
    throw std::invalid_argument("CancellerBank: trigger channel " + std::to_string(*trigger_) +
                                " outside a frame of " + std::to_string(frame_width_) + " channels");
  }
  for (const auto& c : channels) {
    bool inside = c.route.signal < frame_width_ && !c.route.references.empty();
    for (const auto r : c.route.references) inside = inside && r < frame_width_;
    if (!inside) {
      throw std::invalid_argument("CancellerBank: channel " + std::to_string(c.route.signal) +
                                  " or a reference outside a frame of " + std::to_string(frame_width_) + " channels");
    }
    if (c.route.references.size() != c.config.dnf.references) {
      throw std::invalid_argument("CancellerBank: " + std::to_string(c.route.references.size()) +
                                  " references routed to a chain of " + std::to_string(c.config.dnf.references));
    }
    routes_.push_back(c.route);
    chains_.emplace_back(c.config, c.single_precision);
    references_.emplace_back(c.route.references.size(), 0.0);
  }
  out_.resize(chains_.size());
  std::vector<double> cost;
  double total = 0;
  for (const auto& chain : chains_) {
    cost.push_back(chain.cost());
    total += cost.back();
  }
  if (threads == 0) threads = automatic_threads(total, std::thread::hardware_concurrency());
  group_start_ = cost_groups(cost, threads);
  threads = group_start_.size() - 1;
  if (threads > 1) pool_ = std::make_unique<WorkerPool>(threads);
}

std::size_t CancellerBank::automatic_threads(double cost, std::size_t hardware) {
  const double most = static_cast<double>(std::max<std::size_t>(1, hardware));
  return static_cast<std::size_t>(std::clamp(cost / static_cast<double>(kCostPerThread), 1.0, most));
}

template <class Step>
void CancellerBank::for_each_chain(Step&& step) {
  if (!pool_) {
    for (std::size_t c = 0; c < chains_.size(); ++c) step(c);
    return;
  }
  auto group = [&](std::size_t g) {
    for (std::size_t c = group_start_[g]; c < group_start_[g + 1]; ++c) step(c);
  };
  pool_->run(group);
}

std::span<const std::span<const double>> CancellerBank::process(std::span<const double> frame) {
  if (frame.size() != frame_width_) {
    throw std::invalid_argument("CancellerBank::process: frame of " + std::to_string(frame.size()) +
                                " samples, expected " + std::to_string(frame_width_));
  }
  const double trigger = trigger_ ? frame[*trigger_] : 0.0;
  if (std::isfinite(trigger)) last_trigger_ = trigger;
  for_each_chain([&](std::size_t c) {
    auto& refs = references_[c];
    for (std::size_t k = 0; k < refs.size(); ++k) refs[k] = frame[routes_[c].references[k]];
    out_[c] = chains_[c].process(frame[routes_[c].signal], refs, trigger);
  });
  return out_;
}

std::span<const std::span<const double>> CancellerBank::bridge() {
  for_each_chain([&](std::size_t c) { out_[c] = chains_[c].bridge(last_trigger_); });
  return out_;
}

void CancellerBank::restart() {
  for_each_chain([&](std::size_t c) { chains_[c].restart(); });
}

}  // namespace dnfkit::dnf
