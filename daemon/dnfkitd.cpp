// dnfkitd: acquisition, cleaning, recording and streaming. A thin
// composition: an io source -> per channel the `dnfkit clean` chain -> the
// BDF+ recorder and the TCP stream.

#include <unistd.h>

#include <CLI/CLI.hpp>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <iostream>
#include <mutex>
#include <nlohmann/json.hpp>
#include <optional>
#include <thread>

#include "config.hpp"
#include "dnfkit/io/live_recorder.hpp"
#include "stream_server.hpp"

namespace dnfkit::daemon {
namespace {

std::size_t find_channel(const std::vector<io::ChannelInfo>& channels, const std::string& spec, const std::string& key) {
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
  throw std::runtime_error(key + ": no source channel '" + spec + "' (the source has " + known + ")");
}

// The pipeline, called on the source's thread.
class Pipeline final : public io::SourceListener {
 public:
  Pipeline(const DaemonConfig& config, io::Source& source) : config_(config), source_(source) {
    const auto& channels = source.channels();
    for (std::size_t i = 0; i < config.channels.size(); ++i) {
      const auto& r = config.channels[i];
      const std::string key = "channel[" + std::to_string(i) + "]";
      routes_.push_back({find_channel(channels, r.signal, key + ".signal"), find_channel(channels, r.reference, key + ".reference")});
      chains_.emplace_back(canceller_config(r, source.fs()));
    }
    if (!config.trigger.empty()) trigger_ = find_channel(channels, config.trigger, "stream.trigger");
    raw_.resize(channels.size());
    row_.resize(channels.size() + config.channels.size());
    out_.resize(config.channels.size() + (trigger_ ? 1 : 0));
  }

  /// Opens the recording (after everything else has been checked and bound).
  void start_recording() {
    const auto& channels = source_.channels();
    if (!config_.record.empty()) {
      const auto& config = config_;
      io::RecorderConfig rc{.file = config.record, .fs = static_cast<int>(std::lround(source_.fs()))};
      for (const auto& c : channels) {
        if (c.unit.empty()) {
          // Digital inputs: physical = digital, so integers stay exact.
          rc.channels.push_back({c.label, "", -8388608, 8388607});
          continue;
        }
        // Volts as uV, mV or V: whichever keeps the bound an integer of at
        // most 7 digits (EDF's 8 characters with the sign).
        const double full = (c.full_scale > 0 ? c.full_scale : 1.0) * 1.0001;
        std::string unit = c.unit;
        double scale = 1.0;
        if (c.unit == "V") {
          for (const auto& [u, k] : {std::pair{"uV", 1e6}, std::pair{"mV", 1e3}, std::pair{"V", 1.0}}) {
            unit = u;
            scale = k;
            if (std::ceil(full * k) < 1e7) break;
          }
        }
        const double top = std::ceil(full * scale);
        rc.channels.push_back({c.label, unit, -top, top});
      }
      for (const auto& r : config.channels) rc.channels.push_back({r.label, "uV", -100000, 100000});
      recorder_.emplace(rc);
    }
  }

  void attach(StreamServer* server) { server_ = server; }

  void on_frame(const io::SourceFrame& f) override {
    std::lock_guard lock(mutex_);
    // What is cleaned is what is recorded: the values a reader of the file gets.
    for (std::size_t c = 0; c < raw_.size(); ++c) raw_[c] = recorder_ ? recorder_->quantise(c, f.values[c]) : f.values[c];
    process(f.sample, raw_, false);
  }

  void on_gap(const io::SourceGap& g) override {
    std::lock_guard lock(mutex_);
    gaps_.push_back(g);
    if (gaps_.size() > 100) gaps_.erase(gaps_.begin());
    if (recorder_) recorder_->annotate(g.first, "gap " + std::to_string(g.count) + " samples (" + g.reason + ")");
    // The chains restart their state (NaN input); the recording holds zeros
    // there, annotated. The stream: with sample counters the jump in the
    // counter is the gap; without, every lost instant gets a NaN frame so
    // that readers that count frames stay aligned in time.
    std::fill(raw_.begin(), raw_.end(), std::nan(""));
    for (std::uint64_t k = 0; k < g.count; ++k) process(g.first + k, raw_, true, !config_.counter);
  }

  void on_status(std::string_view message) override {
    std::fprintf(stderr, "dnfkitd: %.*s\n", static_cast<int>(message.size()), message.data());
  }

  void close() {
    std::lock_guard lock(mutex_);
    if (recorder_) recorder_->close();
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
    j["gaps"] = nlohmann::json::array();
    for (const auto& g : gaps_) j["gaps"].push_back({{"first", g.first}, {"count", g.count}, {"reason", g.reason}});
    j["divergence_events"] = nlohmann::json::object();
    for (std::size_t i = 0; i < chains_.size(); ++i) j["divergence_events"][config_.channels[i].label] = chains_[i].dnf().divergence_events();
    if (recorder_) j["recorded_seconds"] = recorder_->records();
    return j;
  }

  [[nodiscard]] const std::vector<dnf::NoiseCanceller>& chains() const { return chains_; }
  [[nodiscard]] std::optional<std::size_t> trigger() const { return trigger_; }

 private:
  void process(std::uint64_t sample, const std::vector<double>& raw, bool gap, bool publish = true) {
    for (std::size_t i = 0; i < chains_.size(); ++i) {
      const double trig = trigger_ ? raw[*trigger_] : 0.0;
      const auto s = chains_[i].process(raw[routes_[i].first], raw[routes_[i].second], trig);
      out_[i] = s.dnf;
      if (i == 0 && trigger_) out_.back() = s.trigger;
    }
    if (recorder_) {
      for (std::size_t c = 0; c < raw.size(); ++c) row_[c] = gap ? 0.0 : raw[c];
      for (std::size_t i = 0; i < chains_.size(); ++i) row_[raw.size() + i] = out_[i];
      recorder_->write(row_);
    }
    last_sample_ = sample;
    if (server_ && publish) server_->publish(sample, out_);
  }

  const DaemonConfig& config_;
  io::Source& source_;
  std::vector<std::pair<std::size_t, std::size_t>> routes_;
  std::vector<dnf::NoiseCanceller> chains_;
  std::optional<std::size_t> trigger_;
  std::optional<io::LiveRecorder> recorder_;
  std::vector<double> raw_, row_, out_;
  std::vector<io::SourceGap> gaps_;
  std::uint64_t last_sample_ = 0;
  StreamServer* server_ = nullptr;
  std::mutex mutex_;
};

nlohmann::json metadata(const DaemonConfig& config, io::Source& source, Pipeline& pipeline, const StreamServer& server) {
  nlohmann::json j;
  j["stream_id"] = config.stream_id;
  j["fs"] = source.fs();
  j["frame"] = {{"counter", config.counter}, {"value_type", "float64 little endian"}, {"preamble_bytes", 32}};
  j["channels"] = nlohmann::json::array();
  for (std::size_t i = 0; i < config.channels.size(); ++i) {
    const auto& r = config.channels[i];
    const auto& c = pipeline.chains()[i].config();
    j["channels"].push_back({{"label", r.label}, {"unit", r.unit}, {"signal", r.signal}, {"reference", r.reference},
                             {"filter", {{"taps", c.dnf.taps}, {"layers", c.dnf.layers}, {"learning_rate", c.dnf.learning_rate},
                                         {"delay_samples", c.dnf.delay()}, {"warmup_samples", c.dnf.warmup},
                                         {"signal_highpass_hz", c.prefilter.signal_highpass},
                                         {"reference_highpass_hz", c.prefilter.reference_highpass},
                                         {"mains_hz", c.prefilter.mains}}}});
  }
  if (pipeline.trigger()) j["channels"].push_back({{"label", config.trigger}, {"unit", ""}, {"trigger", true}});
  j["counters"] = pipeline.status();
  j["clients"] = nlohmann::json::array();
  for (const auto& c : server.clients()) {
    j["clients"].push_back({{"id", c.id}, {"peer", c.peer}, {"sent", c.sent}, {"dropped", c.dropped}, {"queued", c.queued}});
  }
  j["frames_dropped_for_slow_clients"] = server.frames_dropped();
  j["clock"] = "sample counter / fs since the start; frames carry no wall-clock time";
  return j;
}

int run(const std::string& config_file, bool check_only) {
  const auto config = load_config(config_file);
  std::unique_ptr<io::Source> source;
  if (config.source_type == "attys") {
    source = std::make_unique<io::AttysSource>(config.attys);
  } else {
    source = std::make_unique<io::ReplaySource>(config.replay);
  }
  Pipeline pipeline(config, *source);
  if (check_only) {
    std::printf("%s: configuration OK (%zu channel(s), stream id %s)\n", config_file.c_str(), config.channels.size(),
                config.stream_id.c_str());
    return 0;
  }
  StreamServer server(config, source->fs(), config.channels.size() + (pipeline.trigger() ? 1 : 0),
                      [&] { return metadata(config, *source, pipeline, server).dump(); });
  pipeline.attach(&server);
  pipeline.start_recording();

  std::printf("dnfkitd %s: %s source %s at %g Hz; %zu cleaned channel(s)", config.stream_id.c_str(),
              config.source_type.c_str(),
              (config.source_type == "attys" ? config.attys.device : config.replay.file.string()).c_str(), source->fs(),
              config.channels.size());
  for (const auto& c : config.channels) std::printf(" %s = DNF(%s; %s)", c.label.c_str(), c.signal.c_str(), c.reference.c_str());
  std::printf("%s%s; stream on %s:%u (metadata %u)%s; recording %s\n", config.trigger.empty() ? "" : " + trigger ",
              config.trigger.c_str(), config.address.c_str(), config.port, config.metadata_port,
              config.counter ? ", with sample counters" : "", config.record.empty() ? "off" : config.record.c_str());
  std::fflush(stdout);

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
    return dnfkit::daemon::run(config, check);
  } catch (const std::exception& e) {
    std::cerr << "dnfkitd: error: " << e.what() << '\n';
    return 1;
  }
}
