// dnfkit's side of the liblsl interoperability tests (tests/lsl/interop.py):
// an lsl::LslOutlet or an lsl::LslInletSource driven from the command line,
// configured from $LSLAPICFG as liblsl is, checking what it receives
// against interop_values.hpp. Lines it prints for the driver start with a
// word: "ready", "ok", "fail", "status", "gap", "info".
//
//   dnfkit_lsl_peer outlet --name N [--type EEG] --channels C --rate R
//       [--format double64|float32] [--source-id S] [--run K] [--samples N (0: until killed)]
//       [--wait-inlets K] [--t0 T (default: the clock)] [--pace 0|1] [--stuck S] [--linger S]
//       [--markers 1: also NAME-markers, "sample N" every 100 samples] [--lan 1: not loopback only]
//   dnfkit_lsl_peer inlet --query Q --samples N [--rate R] [--channels C]
//       [--t0 T --chunk K: check the timestamps, K-sample chunks deduced] [--gaps G] [--timeout S]
//   dnfkit_lsl_peer latency --query Q --samples N   (push-to-arrival latency p50/p99/max)

#include <algorithm>
#include <chrono>
#include <cinttypes>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <map>
#include <mutex>
#include <optional>
#include <stdexcept>
#include <string>
#include <thread>

#include "dnfkit/lsl/inlet_source.hpp"
#include "dnfkit/lsl/outlet.hpp"
#include "dnfkit/lsl/protocol.hpp"
#include "interop_values.hpp"

using namespace dnfkit;
using Clock = std::chrono::steady_clock;

namespace {

struct Options {
  std::map<std::string, std::string> values;
  std::string get(const std::string& key, const std::string& fallback) const {
    const auto found = values.find(key);
    return found == values.end() ? fallback : found->second;
  }
  double number(const std::string& key, double fallback) const {
    const auto found = values.find(key);
    return found == values.end() ? fallback : std::stod(found->second);
  }
};

Options parse(int argc, char** argv) {
  Options o;
  for (int i = 2; i + 1 < argc; i += 2) {
    if (std::strncmp(argv[i], "--", 2) != 0) throw std::invalid_argument(std::string("expected --key, got ") + argv[i]);
    o.values[argv[i] + 2] = argv[i + 1];
  }
  return o;
}

void say(const std::string& line) {
  std::printf("%s\n", line.c_str());
  std::fflush(stdout);
}

bool same_bits(double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; }

int run_outlet(const Options& o) {
  lsl::LslOutletConfig c;
  c.name = o.get("name", "dnfkit-interop");
  c.type = o.get("type", "EEG");
  c.source_id = o.get("source-id", "");
  c.nominal_srate = o.number("rate", 1000);
  c.channel_format = o.get("format", "double64") == "float32" ? lsl::ChannelFormat::float32 : lsl::ChannelFormat::double64;
  c.lsl = lsl::load_lsl_config();
  c.stuck_inlet_seconds = o.number("stuck", 5);
  c.loopback_only = o.number("lan", 0) == 0;
  const auto channels = static_cast<std::uint32_t>(o.number("channels", 8));
  for (std::uint32_t k = 0; k < channels; ++k) {
    lsl::LslChannel ch{.label = "ch" + std::to_string(k + 1), .unit = k < 2 ? "counts" : "microvolts", .type = k < 2 ? "Misc" : "EEG"};
    lsl::XmlNode dnf{.name = "dnf"};
    dnf.add("taps", "50");
    dnf.add("learning_rate", "0.01");
    ch.extra.push_back(std::move(dnf));
    c.channels.push_back(std::move(ch));
  }
  c.desc.push_back(lsl::XmlNode{.name = "manufacturer", .children = {lsl::XmlNode{.text = "dnfkit"}}});
  lsl::LslOutlet outlet(c);
  // A second outlet in the same process, as dnfkitd's markers: a marker
  // "sample N" every 100 samples, stamped as that sample.
  std::optional<lsl::LslOutlet> markers;
  if (o.number("markers", 0) != 0) {
    auto m = lsl::LslOutletConfig::markers(c.name + "-markers", c.source_id + "-markers");
    m.lsl = c.lsl;
    markers.emplace(m);
  }
  say("ready uid=" + outlet.info().uid + " data_port=" + std::to_string(outlet.data_port()) +
      " service_port=" + std::to_string(outlet.service_port()));

  const auto wait_inlets = static_cast<std::size_t>(o.number("wait-inlets", 1));
  const auto wait_end = Clock::now() + std::chrono::seconds(30);
  while (outlet.inlets().size() < wait_inlets || (markers && wait_inlets > 0 && markers->inlets().empty())) {
    if (Clock::now() > wait_end) {
      say("fail only " + std::to_string(outlet.inlets().size()) + " inlets connected within 30 s");
      return 1;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  const auto samples = static_cast<std::uint64_t>(o.number("samples", 1000));
  const auto run = static_cast<std::uint64_t>(o.number("run", 0));
  const bool pace = o.number("pace", 1) != 0;
  const double rate = c.nominal_srate;
  const bool fixed_t0 = o.values.count("t0") != 0;
  const double t0 = o.number("t0", 0);
  std::vector<double> frame(channels);
  const auto start = Clock::now();
  double longest_push = 0;
  for (std::uint64_t i = 0; samples == 0 || i < samples; ++i) {
    if (pace) std::this_thread::sleep_until(start + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(static_cast<double>(i) / rate)));
    for (std::uint32_t k = 0; k < channels; ++k) frame[k] = lsl_interop::value(run, i, k);
    const auto before = Clock::now();
    const double stamp = fixed_t0 ? lsl_interop::timestamp(t0, i, rate) : lsl::local_clock();
    outlet.push(frame, stamp);
    if (markers && i % 100 == 0) markers->push_marker("sample " + std::to_string(i), stamp);
    longest_push = std::max(longest_push, std::chrono::duration<double>(Clock::now() - before).count());
  }
  // Every inlet still connected gets every sample; a stalled one is closed.
  const auto drain_end = Clock::now() + std::chrono::seconds(30);
  for (;;) {
    const auto inlets = outlet.inlets();
    bool all = true;
    for (const auto& i : inlets) all = all && i.sent + i.dropped >= samples;
    if (all) break;
    if (Clock::now() > drain_end) {
      say("fail inlets did not take every sample within 30 s");
      return 1;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  std::this_thread::sleep_for(std::chrono::duration<double>(o.number("linger", 1)));
  const auto k = outlet.counters();
  char line[400];
  std::snprintf(line, sizeof line,
                "ok pushed=%" PRIu64 " inlets_connected=%" PRIu64 " inlets_disconnected=%" PRIu64 " samples_dropped=%" PRIu64
                " queries_answered=%" PRIu64 " time_probes=%" PRIu64 " requests_rejected=%" PRIu64 " longest_push_ms=%.3f",
                k.pushed, k.inlets_connected, k.inlets_disconnected, k.samples_dropped, k.queries_answered, k.time_probes_answered,
                k.requests_rejected, longest_push * 1e3);
  say(line);
  for (const auto& i : outlet.inlets()) {
    say("info inlet " + i.peer + " sent=" + std::to_string(i.sent) + " dropped=" + std::to_string(i.dropped));
  }
  return 0;
}

// Checks each frame as it arrives (on the source's thread).
struct Checker final : io::SourceListener {
  lsl::LslInletSource& source;
  std::uint32_t channels;
  double rate, t0;
  bool check_timestamps;
  std::uint64_t chunk;
  std::mutex lock;
  std::uint64_t frames = 0, expected_sample = 0;
  std::int64_t run = -1;
  std::uint64_t next_index = 0;
  double previous_timestamp = 0;
  std::vector<io::SourceGap> gaps;
  std::string failure;

  Checker(lsl::LslInletSource& s, std::uint32_t c, double r, double t, bool check, std::uint64_t k)
      : source(s), channels(c), rate(r), t0(t), check_timestamps(check), chunk(k) {}

  void fail(const std::string& what) {
    if (failure.empty()) failure = what + " (frame " + std::to_string(frames) + ")";
  }

  void on_frame(const io::SourceFrame& f) override {
    std::lock_guard g(lock);
    if (f.sample != expected_sample) fail("sample counter " + std::to_string(f.sample) + ", expected " + std::to_string(expected_sample));
    expected_sample = f.sample + 1;
    const auto frame_run = static_cast<std::int64_t>(f.values[0]);
    const auto index = static_cast<std::uint64_t>(f.values[1]);
    if (frame_run != run) {
      // A new run starts at its first sample (the outlet waits for us).
      if (index != 0) fail("run " + std::to_string(frame_run) + " starts at index " + std::to_string(index));
      run = frame_run;
      next_index = 0;
    }
    if (index != next_index) fail("index " + std::to_string(index) + ", expected " + std::to_string(next_index));
    next_index = index + 1;
    for (std::uint32_t k = 2; k < channels; ++k) {
      // Channel 2 on is in microvolts: delivered in volts.
      const double expected = lsl_interop::value(static_cast<std::uint64_t>(frame_run), index, k) * 1e-6;
      if (!same_bits(f.values[k], expected)) fail("channel " + std::to_string(k) + " differs at index " + std::to_string(index));
    }
    const double stamp = source.last_source_timestamp();
    if (check_timestamps) {
      // One by one (the first 1000): t0 + i / rate exactly. In chunks
      // liblsl sends the first timestamp (the chunk's last one minus
      // (n - 1) / rate) and the inlet deduces the rest by adding 1 / rate:
      // within 1e-9 s (a few roundings of numbers near t0).
      const double expected = lsl_interop::timestamp(t0, index, rate);
      const bool exact = chunk == 0 || index < 1000;
      if (exact ? !same_bits(stamp, expected) : !(std::abs(stamp - expected) <= 1e-9)) {
        char text[160];
        std::snprintf(text, sizeof text, "timestamp %.17g at index %" PRIu64 ", expected %.17g", stamp, index, expected);
        fail(text);
      }
      if (!exact && index % chunk != 0 && !same_bits(stamp, previous_timestamp + 1.0 / rate)) fail("a deduced timestamp");
    }
    if (!same_bits(f.timestamp, source.last_timestamp())) fail("SourceFrame::timestamp is not last_timestamp()");
    previous_timestamp = stamp;
    ++frames;
  }
  void on_gap(const io::SourceGap& g) override {
    std::lock_guard l(lock);
    gaps.push_back(g);
    expected_sample = g.first + g.count;
    say("gap first=" + std::to_string(g.first) + " count=" + std::to_string(g.count) + " reason=" + g.reason);
  }
  void on_status(std::string_view m) override { say("status " + std::string(m)); }
};

int run_inlet(const Options& o) {
  lsl::LslInletConfig c{.query = o.get("query", ""), .lsl = lsl::load_lsl_config(), .resolve_timeout_seconds = 20,
                       .watchdog_seconds = o.number("watchdog", 2)};
  lsl::LslInletSource source(c);
  const auto channels = static_cast<std::uint32_t>(o.number("channels", 4));
  const double rate = o.number("rate", 500);
  if (source.fs() != rate) {
    say("fail fs " + std::to_string(source.fs()) + ", expected " + std::to_string(rate));
    return 1;
  }
  if (source.channels().size() != channels) {
    say("fail " + std::to_string(source.channels().size()) + " channels");
    return 1;
  }
  for (std::uint32_t k = 0; k < channels; ++k) {
    const auto& ch = source.channels()[k];
    if (ch.label != "A" + std::to_string(k + 1) || ch.unit != (k < 2 ? "" : "V")) {
      say("fail channel " + std::to_string(k) + " is '" + ch.label + "' in '" + ch.unit + "'");
      return 1;
    }
  }
  say("ready fs=" + std::to_string(source.fs()) + " uid=" + source.info().uid);
  Checker check(source, channels, rate, o.number("t0", 0), o.values.count("t0") != 0, static_cast<std::uint64_t>(o.number("chunk", 0)));
  const auto samples = static_cast<std::uint64_t>(o.number("samples", 1000));
  const auto expected_gaps = static_cast<std::size_t>(o.number("gaps", 0));
  {
    std::jthread runner([&](std::stop_token stop) { source.run(check, stop); });
    const auto end = Clock::now() + std::chrono::duration<double>(o.number("timeout", 60));
    for (;;) {
      {
        std::lock_guard g(check.lock);
        if (!check.failure.empty() || check.frames >= samples) break;
      }
      if (Clock::now() > end) break;
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
  }
  std::lock_guard g(check.lock);
  char line[300];
  std::snprintf(line, sizeof line, "frames=%" PRIu64 " gaps=%zu lost=%" PRIu64 " reconnects=%" PRIu64 " correction=%.9f uncertainty=%.9f",
                check.frames, check.gaps.size(), source.counters().lost.load(), source.counters().reconnects.load(),
                source.time_correction(), source.time_uncertainty());
  if (!check.failure.empty()) {
    say("fail " + check.failure + " " + line);
    return 1;
  }
  if (check.frames < samples) {
    say("fail only " + std::string(line));
    return 1;
  }
  if (check.gaps.size() != expected_gaps) {
    say("fail expected " + std::to_string(expected_gaps) + " gaps: " + line);
    return 1;
  }
  if (!std::isfinite(source.time_correction()) || std::abs(source.time_correction()) > 0.01) {
    say(std::string("fail time correction on one host: ") + line);
    return 1;
  }
  say(std::string("ok ") + line);
  return 0;
}

// Latency: from a sample's push (its timestamp, the outlet's
// lsl_local_clock() on this host) to its arrival at the source.
struct LatencyMeter final : io::SourceListener {
  lsl::LslInletSource& source;
  std::mutex lock;
  std::vector<double> latency;
  explicit LatencyMeter(lsl::LslInletSource& s) : source(s) {}
  void on_frame(const io::SourceFrame& f) override {
    std::lock_guard g(lock);
    latency.push_back(lsl::to_local_clock(f.arrival) - source.last_source_timestamp());
  }
  void on_gap(const io::SourceGap&) override {}
};

int run_latency(const Options& o) {
  lsl::LslInletSource source({.query = o.get("query", ""), .lsl = lsl::load_lsl_config(), .resolve_timeout_seconds = 20});
  say("ready");
  LatencyMeter meter(source);
  const auto samples = static_cast<std::size_t>(o.number("samples", 5000));
  {
    std::jthread runner([&](std::stop_token stop) { source.run(meter, stop); });
    const auto end = Clock::now() + std::chrono::seconds(120);
    for (;;) {
      {
        std::lock_guard g(meter.lock);
        if (meter.latency.size() >= samples) break;
      }
      if (Clock::now() > end) break;
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
  }
  auto l = meter.latency;
  if (l.size() < samples) {
    say("fail only " + std::to_string(l.size()) + " samples");
    return 1;
  }
  std::sort(l.begin(), l.end());
  char text[160];
  std::snprintf(text, sizeof text, "ok samples=%zu p50_ms=%.3f p99_ms=%.3f max_ms=%.3f", l.size(), l[l.size() / 2] * 1e3,
                l[l.size() * 99 / 100] * 1e3, l.back() * 1e3);
  say(text);
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2) {
    std::fprintf(stderr, "usage: %s outlet|inlet --key value ...\n", argv[0]);
    return 2;
  }
  try {
    const auto options = parse(argc, argv);
    const std::string mode = argv[1];
    if (mode == "outlet") return run_outlet(options);
    if (mode == "inlet") return run_inlet(options);
    if (mode == "latency") return run_latency(options);
    std::fprintf(stderr, "unknown mode %s\n", argv[1]);
    return 2;
  } catch (const std::exception& e) {
    say(std::string("fail ") + e.what());
    return 1;
  }
}
