// dnfkitd: acquisition, cleaning, recording and streaming. A thin
// composition: an io source -> per channel the `dnfkit clean` chain -> the
// BDF+ recorder and the TCP stream.

#include <sched.h>
#include <sys/resource.h>
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <cerrno>
#include <chrono>
#include <csignal>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <iostream>
#include <mutex>
#include <nlohmann/json.hpp>
#include <optional>
#include <stdexcept>
#include <string>
#include <thread>

#include "config.hpp"
#include "dnfkit/dnf/kernels.hpp"
#include "dnfkit/dnf/noise_canceller.hpp"
#include "dnfkit/dsp/stats.hpp"
#include "dnfkit/io/live_recorder.hpp"
#include "dnfkit/io/recording_session.hpp"
#include "stream_server.hpp"

namespace dnfkit::daemon {
namespace {

// A source channel by label or 1-based number; `key` names the setting, and
// the message its place in the configuration.
std::size_t find_channel(const std::vector<io::ChannelInfo>& channels, const std::string& spec, const DaemonConfig& config,
                         const std::string& key) {
  for (std::size_t i = 0; i < channels.size(); ++i) {
    if (channels[i].label == spec) return i;
  }
  try {
    const auto n = std::stoul(spec);
    if (n >= 1 && n <= channels.size()) return n - 1;
  } catch (const std::exception&) {
  }
  std::string known;
  for (const auto& c : channels) known += (known.empty() ? "" : ", ") + c.label;
  throw std::runtime_error(config.where(key) + ": no source channel '" + spec + "' (the source has " + known + ", or 1.." +
                           std::to_string(channels.size()) + ")");
}

// Each configured channel as a chain of the bank, with the settings it
// resolves to at the source's rate.
std::vector<dnf::BankChannel> bank_channels(const DaemonConfig& config, const io::Source& source) {
  std::vector<dnf::BankChannel> channels;
  for (std::size_t i = 0; i < config.channels.size(); ++i) {
    const auto& spec = config.channels[i];
    const std::string key = "channel[" + std::to_string(i) + "]";
    pipeline::ChainConfig resolved;
    try {
      resolved = spec.settings.resolve(source.fs());
    } catch (const std::exception& e) {
      throw std::runtime_error(config.where(key) + ": at the source's " + std::to_string(std::lround(source.fs())) +
                               " Hz: " + e.what());
    }
    channels.push_back({{find_channel(source.channels(), spec.signal, config, key + ".signal"),
                         find_channel(source.channels(), spec.reference, config, key + ".reference")},
                        resolved.canceller,
                        resolved.single_precision});
  }
  return channels;
}

// The bank over its threads: as configured, or (0) chosen by the bank
// from the nets' work.
dnf::CancellerBank make_bank(const DaemonConfig& config, const io::Source& source) {
  return dnf::CancellerBank(
      bank_channels(config, source), source.channels().size(),
      config.trigger.empty() ? std::nullopt
                             : std::optional(find_channel(source.channels(), config.trigger, config, "stream.trigger")),
      config.threads);
}

// What a chain streams: the DNF output, then each baseline it computes.
std::vector<dnf::OutputColumn> streamed_columns(const dnf::CancellerConfig& c) {
  std::vector<dnf::OutputColumn> columns{dnf::column_of(dnf::Output::dnf)};
  for (const auto& col : dnf::computed_columns(c.baselines)) {
    if (dnf::is_baseline(col.output)) columns.push_back(col);
  }
  return columns;
}

struct StreamedChannel {
  std::string label, unit;
  std::size_t chain;  ///< index into the bank
  double dnf::CleanedSample::*field;
};

// The stream's cleaned channels, in frame order: per configured channel its
// DNF output ("Cz"), then its baselines ("Cz_lms", ...).
std::vector<StreamedChannel> streamed_channels(const DaemonConfig& config, const dnf::CancellerBank& bank) {
  std::vector<StreamedChannel> out;
  for (std::size_t i = 0; i < bank.size(); ++i) {
    const auto& spec = config.channels[i];
    for (const auto& col : streamed_columns(bank.config(i))) {
      const bool dnf = col.output == dnf::Output::dnf;
      out.push_back({dnf ? spec.label : spec.label + "_" + std::string(col.label), spec.unit, i, col.field});
    }
  }
  return out;
}

// SCHED_FIFO for the calling thread; every thread started after it (the
// chains' workers and the acquisition thread, which also records) inherits
// it. The stream server runs on this thread.
void use_realtime_priority(const std::string& config_file, int priority) {
  sched_param param{};
  param.sched_priority = priority;
  if (sched_setscheduler(0, SCHED_FIFO, &param) != 0) {
    const int error = errno;
    throw std::runtime_error(config_file + ": processing.realtime_priority = " + std::to_string(priority) +
                             ": cannot run under SCHED_FIFO (" + std::strerror(error) +
                             "); it needs CAP_SYS_NICE or an RLIMIT_RTPRIO of at least " + std::to_string(priority) +
                             " (systemd: LimitRTPRIO=, see daemon/dnfkitd.service), or set it to 0");
  }
}

// The SCHED_FIFO priority this thread runs at, 0 under the ordinary
// scheduler (whoever set it: the configuration, chrt or systemd).
int realtime_priority_now() {
  sched_param param{};
  return sched_getscheduler(0) == SCHED_FIFO && sched_getparam(0, &param) == 0 ? param.sched_priority : 0;
}

// The pipeline, called on the source's thread: the bank of chains, then the
// recorder and the stream.
class Pipeline final : public io::SourceListener {
 public:
  Pipeline(const DaemonConfig& config, io::Source& source)
      : config_(config),
        source_(source),
        bank_(make_bank(config, source)),
        streamed_(streamed_channels(config, bank_)) {
    raw_.resize(source.channels().size());
    row_.resize(raw_.size() + streamed_.size());
    out_.resize(streamed_.size() + (bank_.trigger() ? 1 : 0));
    guard_notes_.resize(bank_.size());
    guard_check_interval_ = std::max<std::uint64_t>(1, static_cast<std::uint64_t>(std::lround(source.fs() / 10)));
  }

  /// Opens the recording (after everything else has been checked and bound).
  void start_recording() {
    if (config_.record.empty()) return;
    io::RecordingSessionConfig rc{.file = config_.record, .fs = static_cast<int>(std::lround(source_.fs()))};
    for (const auto& c : source_.channels()) rc.channels.push_back(io::recorder_channel(c));
    for (const auto& c : streamed_) rc.channels.push_back(io::cleaned_recorder_channel(c.label));
    recording_.emplace(std::move(rc), [](const std::string& message) {
      std::fprintf(stderr, "dnfkitd: %s\n", message.c_str());
    });
  }

  void attach(StreamServer* server) { server_ = server; }

  void on_frame(const io::SourceFrame& f) override {
    std::lock_guard lock(mutex_);
    if (!delivered_) {
      // The recording starts with the first valid sample: the instants lost
      // before it are written now, so that no link that never delivered
      // leaves a recording of nothing but zeros, and rows stay counters.
      delivered_ = true;
      std::fill(out_.begin(), out_.end(), std::nan(""));
      for (std::uint64_t k = 0; k < rows_before_first_sample_; ++k) record(out_);
    }
    // What is cleaned is what is recorded: the values a reader of the file gets.
    for (std::size_t c = 0; c < raw_.size(); ++c) raw_[c] = recording_ ? recording_->quantise(c, f.values[c]) : f.values[c];
    emit(f.sample, bank_.process(raw_));
    if (f.sample % guard_check_interval_ == 0) note_guard_changes(f.sample);
    if (server_) server_->publish(f.sample, out_);
    // From the frame's arrival at the source to its hand-over to the stream:
    // what the daemon's own work adds, apart from scheduling and the network.
    handling_ms_.add(std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - f.arrival).count());
  }

  // The gap policy of dnf::BasicNoiseCanceller, applied alike by `dnfkit
  // clean` to the recording (from its gap annotations): a short gap is
  // bridged (the recording's rows hold the last samples, the chains hold
  // them too and do not learn on them), a long one restarts the chains (its
  // rows hold the last samples, the cleaned channels nothing). A gap before
  // the first sample is a restart whatever its length: there is nothing to
  // bridge. The stream gets the bridged frames, or for a restart NaN frames
  // when it has no counters (so that frame counting stays aligned); either
  // way as one burst that no client's queue bound holds against it.
  void on_gap(const io::SourceGap& g) override {
    std::lock_guard lock(mutex_);
    gaps_.push_back(g);
    if (gaps_.size() > kGapsKept) gaps_.erase(gaps_.begin());
    const bool bridged = delivered_ && static_cast<double>(g.count) <= config_.bridge_seconds * source_.fs();
    if (recording_) recording_->annotate(g.first, io::gap_annotation(g.count, g.reason, bridged));
    burst_.clear();
    if (bridged) {
      for (std::uint64_t k = 0; k < g.count; ++k) {
        emit(g.first + k, bank_.bridge());
        burst_.insert(burst_.end(), out_.begin(), out_.end());
      }
    } else {
      bank_.restart();
      std::fill(out_.begin(), out_.end(), std::nan(""));
      for (std::uint64_t k = 0; k < g.count; ++k) {
        if (delivered_) {
          record(out_);
        } else {
          ++rows_before_first_sample_;
        }
        if (!config_.counter) burst_.insert(burst_.end(), out_.begin(), out_.end());
      }
      last_sample_ = g.first + g.count - 1;
    }
    if (server_ && !burst_.empty()) server_->publish_burst(g.first, burst_);
  }

  void on_status(std::string_view message) override {
    std::fprintf(stderr, "dnfkitd: %.*s\n", static_cast<int>(message.size()), message.data());
  }

  void close() {
    std::lock_guard lock(mutex_);
    if (recording_) recording_->close();
  }

  nlohmann::json status() {
    std::lock_guard lock(mutex_);
    nlohmann::json j;
    const auto& c = source_.counters();
    j["samples_received"] = c.received.load();
    j["samples_lost"] = c.lost.load();
    j["lines_malformed"] = c.malformed.load();
    j["reconnects"] = c.reconnects.load();
    j["last_sample"] = last_sample_;
    j["threads"] = bank_.threads();
    j["realtime_priority"] = realtime_priority_;
    j["gaps"] = nlohmann::json::array();
    for (const auto& g : gaps_) j["gaps"].push_back({{"first", g.first}, {"count", g.count}, {"reason", g.reason}});
    j["divergence_events"] = nlohmann::json::object();
    for (std::size_t i = 0; i < bank_.size(); ++i) {
      j["divergence_events"][config_.channels[i].label] = bank_.divergence_events(i);
    }
    // The do-no-harm guard (dnf::SignalGuard), over its last time constant:
    // how much of the remover it applies, the signal band's estimated SNR,
    // and whether the output probably loses signal.
    j["do_no_harm"] = nlohmann::json::object();
    for (std::size_t i = 0; i < bank_.size(); ++i) {
      if (const auto& g = bank_.guard(i)) {
        const auto r = g->recent();
        j["do_no_harm"][config_.channels[i].label] = {{"guard", g->config().enabled},
                                                      {"below_hz", g->reference_highpass()},
                                                      {"applied", r.applied},
                                                      {"signal_band_snr_db", r.snr_db},
                                                      {"loss_db", r.loss_db},
                                                      {"added", r.added},
                                                      {"warning", r.harm()}};
      }
    }
    if (recording_) {
      // The recorder's own state: a failed write stops it, not the stream.
      const auto r = recording_->status();
      j["recorded_seconds"] = r.seconds_recorded;
      nlohmann::json files = nlohmann::json::array();
      for (const auto& f : r.files) files.push_back(f.string());
      j["recording"] = {{"state", r.recording ? "recording" : "stopped"},
                        {"file", r.file.string()},
                        {"files", files},
                        {"failures", r.failures},
                        {"error", r.error},
                        {"samples_not_recorded", r.samples_not_recorded},
                        {"notes_not_recorded", r.notes_not_recorded}};
      if (r.retry_in_seconds) j["recording"]["retry_in_seconds"] = *r.retry_in_seconds;
      if (!delivered_) j["recording"]["waiting_for_first_sample"] = true;
    }
    j["frame_handling_ms"] = {{"frames", handling_ms_.count()},  {"p50", handling_ms_.quantile(0.5)},
                              {"p99", handling_ms_.quantile(0.99)}, {"p999", handling_ms_.quantile(0.999)},
                              {"max", handling_ms_.max()}};
    return j;
  }

  [[nodiscard]] const dnf::CancellerBank& bank() const { return bank_; }
  [[nodiscard]] const std::vector<StreamedChannel>& streamed() const { return streamed_; }
  [[nodiscard]] std::size_t frame_width() const { return out_.size(); }

 private:
  // The cleaned values of one instant into out_ (frame order), and its row
  // into the recording.
  void emit(std::uint64_t sample, std::span<const dnf::CleanedSample> cleaned) {
    for (std::size_t k = 0; k < streamed_.size(); ++k) out_[k] = cleaned[streamed_[k].chain].*streamed_[k].field;
    if (bank_.trigger()) out_.back() = cleaned[0].trigger;
    record(out_);
    last_sample_ = sample;
  }

  // A change of a channel's do-no-harm guard into the recording: applying
  // the remover in full, in part, or holding it back (its 5 s average), at
  // most one note per channel every 5 s.
  void note_guard_changes(std::uint64_t sample) {
    if (!recording_) return;
    const auto spacing = static_cast<std::uint64_t>(5.0 * source_.fs());
    for (std::size_t i = 0; i < bank_.size(); ++i) {
      const auto& g = bank_.guard(i);
      if (!g || !g->config().enabled || g->counted() == 0) continue;
      const auto r = g->recent();
      const int state = r.applied >= 0.9 ? 2 : r.applied > 0.1 ? 1 : 0;
      auto& last = guard_notes_[i];
      if (state == last.state || (last.sample != kNever && sample < last.sample + spacing)) continue;
      char text[96];
      static const char* const names[] = {"holds the remover back", "applies part of the remover", "applies the remover"};
      std::snprintf(text, sizeof text, "%s (%.0f %%, signal-band SNR %+.0f dB)", names[state], 100.0 * r.applied, r.snr_db);
      recording_->annotate(sample, io::guard_annotation(config_.channels[i].label, text));
      last = {state, sample};
    }
  }

  // raw_ (the last samples: held over a gap) and the cleaned values.
  void record(const std::vector<double>& cleaned) {
    if (!recording_) return;
    std::copy(raw_.begin(), raw_.end(), row_.begin());
    std::copy(cleaned.begin(), cleaned.begin() + static_cast<std::ptrdiff_t>(streamed_.size()),
              row_.begin() + static_cast<std::ptrdiff_t>(raw_.size()));
    recording_->write(row_);
  }

  // The metadata lists the latest gaps only (the counters count them all).
  static constexpr std::size_t kGapsKept = 100;

  const DaemonConfig& config_;
  io::Source& source_;
  int realtime_priority_ = realtime_priority_now();  // made on the thread that set it
  dnf::CancellerBank bank_;
  std::vector<StreamedChannel> streamed_;
  std::optional<io::RecordingSession> recording_;
  static constexpr std::uint64_t kNever = ~std::uint64_t{0};
  struct GuardNote {
    int state = 2;  // the guard starts by applying nothing new: note the first change from "full"
    std::uint64_t sample = kNever;
  };
  std::vector<GuardNote> guard_notes_;
  std::uint64_t guard_check_interval_ = 1;  // frames between looks at the guards (0.1 s)
  bool delivered_ = false;  // a valid sample has arrived
  std::uint64_t rows_before_first_sample_ = 0;  // lost instants not yet recorded
  std::vector<double> raw_, row_, out_, burst_;
  std::vector<io::SourceGap> gaps_;
  std::uint64_t last_sample_ = 0;
  // 0-20 ms in 10 us bins (longer ones: the maximum is exact).
  dsp::StreamingHistogram handling_ms_{0.01, 2000};
  StreamServer* server_ = nullptr;
  std::mutex mutex_;
};

nlohmann::json filter_metadata(const dnf::CancellerConfig& c, bool single_precision) {
  nlohmann::json baselines = nlohmann::json::array();
  for (const auto& col : streamed_columns(c)) {
    if (col.output != dnf::Output::dnf) baselines.push_back(col.label);
  }
  return {{"taps", c.dnf.taps}, {"layers", c.dnf.layers}, {"learning_rate", c.dnf.learning_rate},
          {"delay_samples", c.dnf.delay()}, {"warmup_samples", c.dnf.warmup},
          {"signal_highpass_hz", c.prefilter.signal_highpass}, {"reference_highpass_hz", c.prefilter.reference_highpass},
          {"mains_hz", c.prefilter.mains}, {"baselines", baselines},
          {"arithmetic", single_precision ? "float" : "double"}};
}

nlohmann::json metadata(const DaemonConfig& config, io::Source& source, Pipeline& pipeline, const StreamServer& server) {
  nlohmann::json j;
  j["stream_id"] = config.stream_id;
  j["fs"] = source.fs();
  j["frame"] = {{"counter", config.counter}, {"value_type", "float64 little endian"}, {"preamble_bytes", 32}};
  j["channels"] = nlohmann::json::array();
  for (const auto& s : pipeline.streamed()) {
    const auto& spec = config.channels[s.chain];
    j["channels"].push_back({{"label", s.label}, {"unit", s.unit}, {"signal", spec.signal}, {"reference", spec.reference},
                             {"filter", filter_metadata(pipeline.bank().config(s.chain), pipeline.bank().chain(s.chain).index() == 1)}});
  }
  if (pipeline.bank().trigger()) j["channels"].push_back({{"label", config.trigger}, {"unit", ""}, {"trigger", true}});
  j["counters"] = pipeline.status();
  j["clients"] = nlohmann::json::array();
  for (const auto& c : server.clients()) {
    j["clients"].push_back({{"id", c.id}, {"peer", c.peer}, {"sent", c.sent}, {"dropped", c.dropped}, {"queued", c.queued}});
  }
  j["frames_dropped_for_slow_clients"] = server.frames_dropped();
  j["connections"] = server.connections();
  j["clock"] = "sample counter / fs since the start; frames carry no wall-clock time";
  return j;
}

void print_summary(const DaemonConfig& config, const io::Source& source, const Pipeline& pipeline) {
  std::printf("dnfkitd %s: %s source %s at %g Hz; %zu cleaned channel(s)", config.stream_id.c_str(),
              std::string(config.source_type->name).c_str(), config.source->origin().c_str(), source.fs(),
              config.channels.size());
  for (const auto& c : config.channels) std::printf(" %s = DNF(%s; %s)", c.label.c_str(), c.signal.c_str(), c.reference.c_str());
  std::printf("%s%s; %zu streamed value(s) per frame; stream on %s:%u (metadata %u)%s; recording %s\n",
              config.trigger.empty() ? "" : " + trigger ", config.trigger.c_str(), pipeline.frame_width(),
              config.address.c_str(), config.port, config.metadata_port,
              config.counter ? ", with sample counters" : "", config.record.empty() ? "off" : config.record.c_str());
  std::fflush(stdout);
}

// A failed write past a file-size limit (RLIMIT_FSIZE) is an error the
// recorder handles, not a signal that kills the daemon; and the waiting
// rooms of the ports need file descriptors beyond the 1024 of a default
// soft limit.
void prepare_process() {
  std::signal(SIGXFSZ, SIG_IGN);
  rlimit files{};
  if (::getrlimit(RLIMIT_NOFILE, &files) == 0 && files.rlim_cur < files.rlim_max) {
    files.rlim_cur = std::min<rlim_t>(files.rlim_max, 65536);
    (void)::setrlimit(RLIMIT_NOFILE, &files);
  }
}

int run(const std::string& config_file, bool check_only) {
  const auto config = load_config(config_file);
  if (config.realtime_priority > 0 && !check_only) use_realtime_priority(config_file, config.realtime_priority);
  const auto source = config.source->open(config, check_only);
  Pipeline pipeline(config, *source);
  if (check_only) {
    std::printf("%s: configuration OK (%zu channel(s), stream id %s)\n", config_file.c_str(), config.channels.size(),
                config.stream_id.c_str());
    return 0;
  }
  StreamServer server(config, source->fs(), pipeline.frame_width(),
                      [&] { return metadata(config, *source, pipeline, server).dump(); });
  pipeline.attach(&server);
  pipeline.start_recording();
  print_summary(config, *source, pipeline);

  std::jthread acquisition([&](std::stop_token stop) {
    try {
      source->run(pipeline, stop);
    } catch (const std::exception& e) {
      std::fprintf(stderr, "dnfkitd: source failed: %s\n", e.what());
    }
    if (!stop.stop_requested()) {
      std::fprintf(stderr, "dnfkitd: the source ended\n");
      server.stop();
    }
  });
  server.run([&] {
    std::fprintf(stderr, "dnfkitd: stopping\n");
    acquisition.request_stop();
    server.stop();
  });
  acquisition.request_stop();
  acquisition.join();
  pipeline.close();
  std::fprintf(stderr, "dnfkitd: stopped\n");
  return 0;
}

}  // namespace
}  // namespace dnfkit::daemon

int main(int argc, char** argv) {
  CLI::App app{"dnfkitd: real-time EEG noise cancellation daemon (Attys or a replayed file -> DNF -> TCP + BDF+)"};
  std::string config;
  bool check = false;
  app.add_option("--config", config, "TOML configuration (see daemon/example.toml)")->required()->check(CLI::ExistingFile);
  app.add_flag("--check", check, "Check the configuration and exit");
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  }
  try {
    dnfkit::daemon::prepare_process();
    // A bad DNFKIT_ISA is an error now, not at the first frame.
    (void)dnfkit::dnf::kernels::active_isa();
    return dnfkit::daemon::run(config, check);
  } catch (const std::exception& e) {
    std::cerr << "dnfkitd: error: " << e.what() << '\n';
    return 1;
  }
}
