#include "pipeline.hpp"

#include <sched.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <limits>
#include <stdexcept>

#include "dnfkit/dsp/format.hpp"
#include "dnfkit/io/live_recorder.hpp"

namespace dnfkit::daemon {
namespace {

// A source channel by label or 1-based number; `key` names the setting, and
// the message its place in the configuration.
std::size_t find_channel(const std::vector<io::ChannelInfo>& channels, const std::string& spec, const DaemonConfig& config,
                         const std::string& key) {
  std::vector<std::string> labels;
  for (const auto& c : channels) labels.push_back(c.label);
  return pipeline::find_channel(labels, spec, config.where(key));
}

// The source, once its declared shape is one dnfkitd serves
// (max_source_rate): checked before anything is sized from it.
const io::Source& served_shape(const DaemonConfig& config, const io::Source& source) {
  const double fs = source.fs();
  if (!(fs > 0.0 && fs <= max_source_rate)) {
    throw std::runtime_error(config.where("source") + ": the source declares " + dsp::format_number(fs) +
                             " Hz; dnfkitd takes rates above 0 and up to " + dsp::format_number(max_source_rate) +
                             " Hz (the fastest EEG amplifiers)");
  }
  if (source.channels().size() > max_source_channels) {
    throw std::runtime_error(config.where("source") + ": the source declares " +
                             std::to_string(source.channels().size()) + " channels; dnfkitd takes up to " +
                             std::to_string(max_source_channels));
  }
  return source;
}

// The chains saved in [record] chains, one per configured channel, when
// that file exists (a first run starts untrained and creates it).
std::vector<pipeline::LabelledChain> saved_chains(const DaemonConfig& config, const io::Source& source) {
  if (config.chains.empty() || !std::filesystem::exists(config.chains)) return {};
  try {
    return pipeline::load_chains_for(config.chains, config.channels, source.fs(), "the source");
  } catch (const std::exception& e) {
    throw std::runtime_error(config.where("record.chains") + ": " + e.what() +
                             " (move the file away to start untrained)");
  }
}

// Each configured channel as a chain of the bank: a saved chain's settings,
// or those the channel resolves to at the source's rate.
std::vector<dnf::BankChannel> bank_channels(const DaemonConfig& config, const io::Source& source,
                                            std::span<const pipeline::LabelledChain> saved) {
  std::vector<dnf::BankChannel> channels;
  for (std::size_t i = 0; i < config.channels.size(); ++i) {
    const auto& spec = config.channels[i];
    const std::string key = "channel[" + std::to_string(i) + "]";
    pipeline::ChainConfig resolved;
    try {
      resolved = saved.empty() ? spec.settings.resolve(source.fs(), spec.references.size()) : saved[i].chain.config();
    } catch (const std::exception& e) {
      throw std::runtime_error(config.where(key) + ": at the source's " + dsp::format_number(source.fs()) + " Hz: " +
                               e.what());
    }
    dnf::ChannelRoute route{.signal = find_channel(source.channels(), spec.signal, config, key + ".signal"), .references = {}};
    for (const auto& r : spec.references) route.references.push_back(find_channel(source.channels(), r, config, key + ".reference"));
    channels.push_back({std::move(route), resolved.canceller, resolved.single_precision});
  }
  return channels;
}

// The bank over its threads: as configured, or (0) chosen by the bank
// from the nets' work.
dnf::CancellerBank make_bank(const DaemonConfig& config, const io::Source& source,
                             std::span<const pipeline::LabelledChain> saved) {
  return dnf::CancellerBank(
      bank_channels(config, source, saved), source.channels().size(),
      config.trigger.empty() ? std::nullopt
                             : std::optional(find_channel(source.channels(), config.trigger, config, "stream.trigger")),
      config.threads);
}

nlohmann::json filter_metadata(const dnf::NoiseCanceller& chain) {
  const auto& c = chain.config();
  nlohmann::json baselines = nlohmann::json::array();
  for (std::size_t col = dnf::NoiseCanceller::kRemover + 1; col < chain.trigger_index(); ++col) {
    baselines.push_back(chain.columns()[col]);
  }
  return {{"taps", c.dnf.taps}, {"layers", c.dnf.layers}, {"learning_rate", c.dnf.learning_rate},
          {"delay_samples", c.dnf.delay()}, {"warmup_samples", c.dnf.warmup},
          {"signal_highpass_hz", c.prefilter.signal_highpass}, {"reference_highpass_hz", c.prefilter.reference_highpass},
          {"mains_hz", c.prefilter.mains}, {"baselines", baselines},
          {"arithmetic", chain.single_precision() ? "float" : "double"}};
}

// One reference as a name, as it always was; several as a list.
nlohmann::json references_metadata(const ChannelSpec& spec) {
  return spec.references.size() == 1 ? nlohmann::json(spec.references[0]) : nlohmann::json(spec.references);
}

// The SCHED_FIFO priority this thread runs at, 0 under the ordinary
// scheduler (whoever set it: the configuration, chrt or systemd).
int realtime_priority_now() {
  sched_param param{};
  return sched_getscheduler(0) == SCHED_FIFO && sched_getparam(0, &param) == 0 ? param.sched_priority : 0;
}

// The longest gap bridged, in samples. Every sink gets a bridged gap's
// frames at once, so what they take is bounded (kMaxBridgedBytes): no
// declared rate and no channel count makes a short outage take the host's
// memory. A bridge_seconds the configuration gives that needs more is
// refused (at --check too); the default is shortened, and the log says so.
std::uint64_t bridged_samples(const DaemonConfig& config, double fs, std::size_t width, const Pipeline::Log& log) {
  constexpr double kMaxBridgedBytes = 32.0 * 1024 * 1024;
  // A bridged instant's cost: its values here, the stream's frame of them
  // (its bytes, the counter, a shared string's own ~96 bytes, its place in
  // the burst's list) and its entry in every client's queue (24 bytes),
  // held until the clients have it.
  const double bytes_per_frame = 8.0 * static_cast<double>(width) + 8.0 * static_cast<double>(width + 1) + 96.0 + 16.0 +
                                 24.0 * static_cast<double>(config.max_clients);
  const double bytes_per_second = fs * bytes_per_frame;
  const double most = kMaxBridgedBytes / bytes_per_second;
  if (config.bridge_seconds <= most) return static_cast<std::uint64_t>(config.bridge_seconds * fs);
  char why[200];
  std::snprintf(why, sizeof why, "bridging %s s of %zu values at %s Hz takes %.0f MiB, more than the %.0f MiB a gap may take",
                dsp::format_number(config.bridge_seconds).c_str(), width, dsp::format_number(fs).c_str(),
                config.bridge_seconds * bytes_per_second / (1024 * 1024), kMaxBridgedBytes / (1024 * 1024));
  // The most, floored to 3 significant digits: what the message says is
  // what is bridged.
  const double step = std::pow(10.0, std::floor(std::log10(most)) - 2);
  const double seconds = std::floor(most / step) * step;
  char shorter[32];
  std::snprintf(shorter, sizeof shorter, "%.3g", seconds);
  if (config.positions.contains("source.bridge_seconds")) {
    throw std::runtime_error(config.where("source.bridge_seconds") + ": " + why + " (at most " + shorter + " s here)");
  }
  log(std::string("gaps up to ") + shorter + " s are bridged, not " + dsp::format_number(config.bridge_seconds) +
      " s: " + why + " ([source] bridge_seconds)");
  // seconds * fs is a whole number but for rounding: floored past it.
  return static_cast<std::uint64_t>(std::floor(seconds * fs * (1 + 1e-12)));
}

}  // namespace

Pipeline::Pipeline(const DaemonConfig& config, io::Source& source, Log log)
    : config_(config),
      source_(source),
      log_(std::move(log)),
      realtime_priority_(realtime_priority_now()),
      saved_(saved_chains(config, served_shape(config, source))),
      bank_(make_bank(config, source, saved_)) {
  // A chain saved by dnfkitd goes on where it stopped; one saved by
  // `dnfkit clean --save-chain` brings its trained weights.
  for (std::size_t i = 0; i < saved_.size(); ++i) {
    auto& chain = bank_.chain(i);
    const auto& loaded = saved_[i].chain.canceller();
    std::vector<dnf::CancellerState> states;
    for (std::size_t b = 0; b < loaded.baselines().size(); ++b) states.push_back(loaded.baseline_state(b));
    chain.restore(loaded.dnf(), states);
    if (!saved_[i].running.empty()) chain.restore_running(saved_[i].running);
  }
  // The status reports the worst octave band of every channel, live.
  for (std::size_t i = 0; i < bank_.size(); ++i) bank_.chain(i).watch_bands();
  if (!saved_.empty()) {
    log_("the chains continue from " + config.chains.string() +
         (saved_[0].running.empty() ? " (trained weights, filters at rest)" : " (where they stopped)"));
  } else if (!config.chains.empty()) {
    log_("the chains start untrained; they are saved to " + config.chains.string() + " on SIGHUP and at shutdown");
  }
  saved_.clear();
  description_.id = config.stream_id;
  description_.fs = source.fs();
  description_.raw = source.channels();
  // The stream's cleaned values, in frame order: per configured channel its
  // DNF output ("Cz"), then its baselines ("Cz_lms", ...).
  for (std::size_t i = 0; i < bank_.size(); ++i) {
    const auto& spec = config.channels[i];
    const auto& chain = bank_.chain(i);
    const auto settings = [&](const std::string& output) {
      return nlohmann::json{{"signal", spec.signal}, {"reference", references_metadata(spec)}, {"output", output},
                            {"filter", filter_metadata(chain)}};
    };
    description_.cleaned.push_back({spec.label, spec.unit, 0.0});
    description_.cleaned_settings.push_back(settings("dnf"));
    streamed_.push_back({i, dnf::NoiseCanceller::kDnf});
    for (std::size_t c = dnf::NoiseCanceller::kRemover + 1; c < chain.trigger_index(); ++c) {
      description_.cleaned.push_back({spec.label + "_" + chain.columns()[c], spec.unit, 0.0});
      description_.cleaned_settings.push_back(settings(chain.columns()[c]));
      streamed_.push_back({i, c});
    }
  }
  if (bank_.trigger()) description_.trigger = io::ChannelInfo{config.trigger, "", 0.0};
  raw_.resize(description_.raw.size());
  frame_.resize(description_.frame_width());
  removers_.resize(bank_.size());
  guard_notes_.resize(bank_.size());
  guard_check_interval_ = std::max<std::uint64_t>(1, static_cast<std::uint64_t>(std::lround(source.fs() / 10)));
  bridged_samples_ = bridged_samples(config, source.fs(), description_.frame_width(), log_);
}

template <class F>
void Pipeline::each_sink(const char* call, F&& f) {
  for (auto& s : sinks_) {
    if (s.failed) continue;
    try {
      f(*s.sink);
    } catch (const std::exception& e) {
      s.failed = true;
      log_("sink " + std::string(s.sink->name()) + " failed in " + call + ": " + e.what() +
           "; it gets nothing more, the other sinks go on");
    }
  }
}

Pipeline::~Pipeline() {
  for (auto& s : sinks_) s.sink->join();
}

void Pipeline::add_sink(std::unique_ptr<FrameSink> sink) { sinks_.push_back({std::move(sink)}); }

void Pipeline::start() {
  std::lock_guard lock(mutex_);
  for (std::size_t i = 0; i < sinks_.size(); ++i) {
    try {
      sinks_[i].sink->start(description_);
      if (const auto* q = sinks_[i].sink->raw_quantiser()) {
        if (quantiser_) throw std::logic_error("two sinks quantise the raw values: " + std::string(sinks_[i].sink->name()));
        quantiser_ = q;
      }
    } catch (...) {
      // The sinks already started stop, so that their threads end (the
      // destructor joins them) and the error reaches the user: a recording
      // that failed after the web view started once hung dnfkitd silently.
      for (std::size_t j = 0; j < i; ++j) {
        try {
          sinks_[j].sink->stop();
        } catch (const std::exception& e) {
          log_(std::string(sinks_[j].sink->name()) + ": stop failed: " + e.what());
        }
      }
      throw;
    }
  }
  started_ = true;
}

void Pipeline::stop() {
  {
    std::lock_guard lock(mutex_);
    each_sink("stop", [](FrameSink& s) { s.stop(); });
  }
  for (auto& s : sinks_) s.sink->join();
  if (!config_.chains.empty()) save_chains("at shutdown");
}

bool Pipeline::save_chains(std::string_view why) {
  if (config_.chains.empty()) {
    log_(std::string(why) + ": no chains to save ([record] chains is not set)");
    return false;
  }
  std::lock_guard lock(mutex_);
  std::vector<std::string> labels;
  std::vector<const dnf::NoiseCanceller*> chains;
  for (std::size_t i = 0; i < bank_.size(); ++i) {
    labels.push_back(config_.channels[i].label);
    chains.push_back(&bank_.chain(i));
  }
  try {
    pipeline::save_chains(config_.chains, labels, chains, true);
  } catch (const std::exception& e) {
    log_(std::string(why) + ": the chains were not saved: " + e.what());
    return false;
  }
  log_(std::string(why) + ": the chains saved to " + config_.chains.string());
  return true;
}

// The cleaned values of one instant into frame_, in the stream's order.
void Pipeline::fill_frame(std::span<const std::span<const double>> rows) {
  for (std::size_t k = 0; k < streamed_.size(); ++k) frame_[k] = rows[streamed_[k].chain][streamed_[k].column];
  if (bank_.trigger()) frame_.back() = rows[0][bank_.chain(0).trigger_index()];
  for (std::size_t i = 0; i < removers_.size(); ++i) removers_[i] = rows[i][dnf::NoiseCanceller::kRemover];
}

void Pipeline::on_frame(const io::SourceFrame& f) {
  std::lock_guard lock(mutex_);
  delivered_ = true;
  // What is cleaned is what is recorded: the values a reader of the file gets.
  for (std::size_t c = 0; c < raw_.size(); ++c) raw_[c] = quantiser_ ? quantiser_->quantise(c, f.values[c]) : f.values[c];
  fill_frame(bank_.process(raw_));
  last_sample_ = f.sample;
  const SinkFrame frame{f.sample, f.arrival, f.timestamp, raw_, frame_, removers_};
  each_sink("frame", [&](FrameSink& s) { s.frame(frame); });
  if (f.sample % guard_check_interval_ == 0) note_guard_changes(f.sample);
  // From the frame's arrival at the source to its hand-over to the sinks:
  // what the daemon's own work adds, apart from scheduling and the network.
  handling_ms_.add(std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - f.arrival).count());
}

void Pipeline::on_gap(const io::SourceGap& g) {
  std::lock_guard lock(mutex_);
  gaps_.push_back(g);
  if (gaps_.size() > kGapsKept) gaps_.erase(gaps_.begin());
  // Before the first sample there is nothing to bridge.
  const bool bridged = delivered_ && g.bridgeable && g.count <= bridged_samples_;
  burst_.clear();
  if (bridged) {
    burst_.reserve(g.count * frame_.size());
    for (std::uint64_t k = 0; k < g.count; ++k) {
      fill_frame(bank_.bridge());
      burst_.insert(burst_.end(), frame_.begin(), frame_.end());
    }
  } else {
    bank_.restart();
  }
  if (g.count > 0) last_sample_ = g.first + g.count - 1;
  const SinkGap gap{g.first, g.count, g.reason, bridged, raw_, burst_};
  each_sink("gap", [&](FrameSink& s) { s.gap(gap); });
  // A long bridged gap's frames are not kept for the next (rare) one.
  if (burst_.capacity() > (std::size_t{1} << 17)) std::vector<double>().swap(burst_);
}

void Pipeline::on_status(std::string_view message) { log_(std::string(message)); }

// A change of a channel's do-no-harm guard, as a note to the sinks (the
// recording's annotation): applying the remover in full, in part, or
// holding it back (its 5 s average), at most one note per channel every 5 s.
void Pipeline::note_guard_changes(std::uint64_t sample) {
  const auto spacing = static_cast<std::uint64_t>(5.0 * source_.fs());
  for (std::size_t i = 0; i < bank_.size(); ++i) {
    const auto& g = bank_.guard(i);
    if (!g || !g->config().enabled || g->counted() == 0) continue;
    const auto r = g->recent();
    const int state = r.applied >= 0.9 ? 2 : r.applied > 0.1 ? 1 : 0;
    auto& last = guard_notes_[i];
    if (state == last.state || (last.sample != kNever && sample < last.sample + spacing)) continue;
    char text[120];
    static const char* const names[] = {"holds the remover back", "applies part of the remover", "applies the remover"};
    std::snprintf(text, sizeof text, "%s (%.0f %%, signal-band SNR %s)", names[state], 100.0 * r.applied,
                  r.snr_text(0).c_str());
    const auto note = io::guard_annotation(config_.channels[i].label, text);
    each_sink("note", [&](FrameSink& s) { s.note(sample, note); });
    last = {state, sample};
  }
}

nlohmann::json Pipeline::status(const std::function<bool(std::string_view label)>& distances_of) {
  // The numbers under the lock, the JSON after it: the frames wait for the
  // copy only (the reply for 64 channels built under it held the chains
  // 1.4-2 ms, once a second with the web view).
  struct Channel {
    std::size_t divergences = 0;
    std::vector<double> distances;
    bool has_guard = false, guard_enabled = false;
    double below_hz = 0;
    dnf::GuardReading reading{};
    std::optional<dsp::BandChange> worst_band;
  };
  std::vector<Channel> channels(bank_.size());
  for (std::size_t i = 0; i < channels.size(); ++i) {
    if (!distances_of || distances_of(config_.channels[i].label)) channels[i].distances.resize(bank_.chain(i).dnf().layers());
  }
  std::vector<io::SourceGap> gaps;
  gaps.reserve(kGapsKept + 1);
  nlohmann::json j = nlohmann::json::object();
  std::uint64_t last_sample = 0, frames = 0;
  double p50 = 0, p99 = 0, p999 = 0, max = 0;
  {
    std::lock_guard lock(mutex_);
    last_sample = last_sample_;
    gaps = gaps_;
    for (std::size_t i = 0; i < channels.size(); ++i) {
      auto& c = channels[i];
      c.divergences = bank_.divergence_events(i);
      if (const auto& g = bank_.guard(i)) {
        c.has_guard = true;
        c.guard_enabled = g->config().enabled;
        c.below_hz = g->reference_highpass();
        c.reading = g->recent();
        c.worst_band = g->worst_band_recent();
      }
    }
    for (const auto& s : sinks_) {
      if (!started_) continue;  // a sink has nothing to say before its start
      if (s.failed) {
        j["sinks_failed"].push_back(std::string(s.sink->name()));
      } else {
        s.sink->status(j);
      }
    }
    frames = handling_ms_.count();
    p50 = handling_ms_.quantile(0.5);
    p99 = handling_ms_.quantile(0.99);
    p999 = handling_ms_.quantile(0.999);
    max = handling_ms_.max();
  }
  // A net's distance reads all its weights (43 000 at 1 kHz: 30 us): one
  // chain at a time, so that a frame waits for one at most.
  for (std::size_t i = 0; i < channels.size(); ++i) {
    if (channels[i].distances.empty()) continue;
    std::lock_guard lock(mutex_);
    const auto& dnf = bank_.chain(i).dnf();
    for (std::size_t l = 0; l < channels[i].distances.size(); ++l) channels[i].distances[l] = dnf.weight_distance(l);
  }
  const auto& c = source_.counters();
  j["samples_received"] = c.received.load();
  j["samples_lost"] = c.lost.load();
  j["lines_malformed"] = c.malformed.load();
  j["reconnects"] = c.reconnects.load();
  j["broken"] = c.broken.load();
  j["last_sample"] = last_sample;
  j["threads"] = bank_.threads();
  j["realtime_priority"] = realtime_priority_;
  j["gaps"] = nlohmann::json::array();
  for (const auto& g : gaps) j["gaps"].push_back({{"first", g.first}, {"count", g.count}, {"reason", g.reason}});
  j["divergence_events"] = nlohmann::json::object();
  // How far each net has moved from its first weights, per layer: still
  // moving is still learning.
  j["weight_distance"] = nlohmann::json::object();
  // The do-no-harm guard (dnf::SignalGuard), over its last time constant:
  // how much of the remover it applies, the signal band's estimated SNR,
  // and whether the output probably loses signal.
  j["do_no_harm"] = nlohmann::json::object();
  for (std::size_t i = 0; i < channels.size(); ++i) {
    const auto& label = config_.channels[i].label;
    const auto& ch = channels[i];
    j["divergence_events"][label] = ch.divergences;
    if (!ch.distances.empty()) j["weight_distance"][label] = ch.distances;
    if (ch.has_guard) {
      const auto& r = ch.reading;
      j["do_no_harm"][label] = {{"guard", ch.guard_enabled},   {"below_hz", ch.below_hz},
                                {"applied", r.applied},        {"signal_band_snr_db", r.snr_db},
                                {"signal_band_snr", r.snr_text(0)},
                                {"loss_db", r.loss_db},        {"added", r.added},
                                {"warning", r.harm()}};
      // The whole-band rule, live: the octave where the output gains most
      // over the input (dsp::OctaveBandMonitor), over the guard's time constant.
      if (ch.worst_band) {
        j["do_no_harm"][label]["worst_band"] = {{"low_hz", ch.worst_band->low},
                                                {"high_hz", ch.worst_band->high},
                                                {"change_db", ch.worst_band->change_db()}};
      }
    }
  }
  j["frame_handling_ms"] = {{"frames", frames}, {"p50", p50}, {"p99", p99}, {"p999", p999}, {"max", max}};
  return j;
}

nlohmann::json Pipeline::metadata() {
  nlohmann::json j;
  j["stream_id"] = description_.id;
  j["fs"] = description_.fs;
  j["channels"] = nlohmann::json::array();
  for (std::size_t k = 0; k < streamed_.size(); ++k) {
    const auto chain = streamed_[k].chain;
    const auto& spec = config_.channels[chain];
    j["channels"].push_back({{"label", description_.cleaned[k].label},
                             {"unit", description_.cleaned[k].unit},
                             {"signal", spec.signal},
                             {"reference", references_metadata(spec)},
                             {"filter", filter_metadata(bank_.chain(chain))}});
  }
  if (description_.trigger) j["channels"].push_back({{"label", description_.trigger->label}, {"unit", ""}, {"trigger", true}});
  j["counters"] = status();
  j["clock"] = "sample counter / fs since the start; frames carry no wall-clock time";
  return j;
}

}  // namespace dnfkit::daemon
