// The daemon's LSL outlet ([lsl], daemon/sinks/lsl_sink.hpp) and source ([source] type =
// "lsl", daemon/sources/lsl.cpp). The outlet: its configuration
// (defaults, errors naming FILE:LINE: lsl.KEY), the outlet's description
// built from the pipeline's stream, and the sink read back by dnfkit's own
// inlet on loopback (ports of their own, 28571..): every frame and a
// bridged gap's frames, bit for bit, stamped from the arrivals (never
// decreasing) and at 1/fs steps across the gap; the markers counted. The
// source: its keys, and a stream resolved from dnfkit's own outlet (ports
// 28581..). Against the real liblsl: tests/lsl/interop.py, scenarios
// daemon_outlet, daemon_inlet, daemon_gaps and daemon_restart.

#include <gtest/gtest.h>

#include <limits>

#include <functional>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <mutex>
#include <optional>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "config.hpp"
#include "dnfkit/lsl/inlet_source.hpp"
#include "dnfkit/lsl/protocol.hpp"
#include "sinks/lsl_sink.hpp"
#include "pipeline.hpp"
#include "stream_server.hpp"
#include "support/reference.hpp"

using namespace dnfkit;
using namespace dnfkit::daemon;
namespace fs = std::filesystem;

namespace {

// A replay of a small table (inner, outer, trigger) with Cz = DNF(inner; outer).
std::string replay_config() {
  static const bool written = [] {
    std::string text = "inner\touter\ttrigger\n";
    for (int k = 0; k < 50; ++k) text += std::to_string(1e-5 * (k % 7)) + "\t" + std::to_string(1e-5 * (k % 5)) + "\t0\n";
    test::write_scratch_file("table.tsv", text);
    return true;
  }();
  (void)written;
  return "[source]\ntype = \"replay\"\nfile = \"table.tsv\"\nfs = 250\n"
         "[[channel]]\nlabel = \"Cz\"\nsignal = \"inner\"\nreference = \"outer\"\n"
         "[stream]\ntrigger = \"trigger\"\n";
}

std::string message_of(const fs::path& config) {
  try {
    (void)load_config(config);
  } catch (const std::exception& e) {
    return e.what();
  }
  return "";
}

void no_log(const std::string&) {}

const LslSinkSettings& lsl_of(const DaemonConfig& c) { return c.sink<LslSinkSettings>("lsl"); }

// Whether the [lsl] row's factory makes a sink from `c`, as dnfkitd makes it.
bool makes_a_sink(const DaemonConfig& c) {
  const auto source = c.source->open(c, false);
  Pipeline pipeline(c, *source, no_log);
  auto any_port = c;  // ports the system picks: this test's own
  any_port.port = any_port.metadata_port = 0;
  StreamServer server(any_port, source->fs(), pipeline.description().frame_width(), [] { return std::string("{}"); });
  return lsl_of(c).make({.config = c, .pipeline = pipeline, .server = server, .log = no_log}) != nullptr;
}

}  // namespace

TEST(LslSinkConfig, DefaultsWithoutTheTableAndWithIt) {
  const auto none = load_config(test::write_scratch_file("none.toml", replay_config()));
  EXPECT_FALSE(lsl_of(none).enabled);
  EXPECT_EQ(lsl_of(none).name, "dnfkit");
  EXPECT_EQ(lsl_of(none).type, "EEG");
  EXPECT_EQ(lsl_of(none).source_id, none.stream_id);  // stable across restarts, as the id
  EXPECT_EQ(lsl_of(none).channel_format, lsl::ChannelFormat::double64);
  EXPECT_TRUE(lsl_of(none).loopback_only);
  EXPECT_TRUE(lsl_of(none).api_file.empty());
  EXPECT_EQ(lsl_of(none).api.multicast_port, 16571);
  EXPECT_EQ(lsl_of(none).api.session_id, "default");
  EXPECT_EQ(lsl_of(none).summary(), "off");
  EXPECT_FALSE(makes_a_sink(none));  // no outlet: [lsl] enabled is false

  const auto on = load_config(test::write_scratch_file("on.toml", replay_config() + "[lsl]\nenabled = true\n"));
  EXPECT_TRUE(lsl_of(on).enabled);
  EXPECT_EQ(lsl_of(on).source_id, on.stream_id);
  EXPECT_TRUE(on.stream_id.starts_with("dnfkit-"));
  EXPECT_TRUE(lsl_of(on).summary().starts_with("outlets \"dnfkit\" and \"dnfkit-markers\""));
  EXPECT_TRUE(makes_a_sink(on));
  // A given stream id is the source_id too.
  const auto named = load_config(test::write_scratch_file("named.toml", replay_config() + "id = \"lab-amp-1\"\n[lsl]\nenabled = true\n"));
  EXPECT_EQ(lsl_of(named).source_id, "lab-amp-1");
}

TEST(LslSinkConfig, EveryKeyIsRead) {
  test::write_scratch_file("lab_api.cfg", "[ports]\nBasePort = 17000\n[lab]\nSessionID = lab7\n");
  const auto c = load_config(test::write_scratch_file("all.toml", replay_config() +
                                                   "[lsl]\nenabled = true\nname = \"clean\"\ntype = \"ExG\"\n"
                                                   "source_id = \"bench-3\"\nchannel_format = \"float32\"\n"
                                                   "loopback_only = false\ndejitter = false\nconfig = \"lab_api.cfg\"\n"));
  EXPECT_TRUE(lsl_of(c).enabled);
  EXPECT_EQ(lsl_of(c).name, "clean");
  EXPECT_EQ(lsl_of(c).type, "ExG");
  EXPECT_EQ(lsl_of(c).source_id, "bench-3");
  EXPECT_EQ(lsl_of(c).channel_format, lsl::ChannelFormat::float32);
  EXPECT_FALSE(lsl_of(c).loopback_only);
  EXPECT_FALSE(lsl_of(c).dejitter);
  EXPECT_EQ(lsl_of(c).api_file, test::scratch_file("lab_api.cfg"));  // beside the configuration
  EXPECT_EQ(lsl_of(c).api.base_port, 17000);
  EXPECT_EQ(lsl_of(c).api.session_id, "lab7");
}

// Without a config key, the lsl_api.cfg every liblsl program reads, in
// liblsl's order: $LSLAPICFG, ./lsl_api.cfg, ~/lsl_api/lsl_api.cfg,
// /etc/lsl_api/lsl_api.cfg (issue 35); the key still wins.
TEST(LslSinkConfig, ReadsLiblslsFilesWithoutTheKey) {
  struct Env {  // restores a variable at the end of the test
    std::string name;
    std::optional<std::string> was;
    explicit Env(std::string n) : name(std::move(n)) {
      if (const char* v = std::getenv(name.c_str())) was = v;
    }
    ~Env() { was ? setenv(name.c_str(), was->c_str(), 1) : unsetenv(name.c_str()); }
  } lslapicfg("LSLAPICFG"), home("HOME");
  const auto toml = test::write_scratch_file("liblsl-order.toml", replay_config() + "[lsl]\nenabled = true\n");
  // ~/lsl_api/lsl_api.cfg, with HOME a scratch folder and no LSLAPICFG.
  const auto home_dir = test::scratch_file("liblsl-home");
  fs::create_directories(home_dir / "lsl_api");
  std::ofstream(home_dir / "lsl_api" / "lsl_api.cfg") << "[lab]\nSessionID = from-home\n";
  unsetenv("LSLAPICFG");
  setenv("HOME", home_dir.c_str(), 1);
  if (!fs::exists("lsl_api.cfg") && !fs::exists("/etc/lsl_api/lsl_api.cfg")) {
    EXPECT_EQ(lsl_of(load_config(toml)).api.session_id, "from-home");
  }
  // $LSLAPICFG comes first.
  const auto env_file = test::write_scratch_file("env_api.cfg", "[lab]\nSessionID = from-env\n");
  setenv("LSLAPICFG", env_file.c_str(), 1);
  const auto c = load_config(toml);
  EXPECT_EQ(lsl_of(c).api.session_id, "from-env");
  EXPECT_EQ(lsl_of(c).api.origin, env_file.string());
  // The TOML's key wins over both.
  test::write_scratch_file("key_api.cfg", "[lab]\nSessionID = from-key\n");
  const auto keyed = test::write_scratch_file("liblsl-key.toml", replay_config() + "[lsl]\nenabled = true\nconfig = \"key_api.cfg\"\n");
  EXPECT_EQ(lsl_of(load_config(keyed)).api.session_id, "from-key");
  // A $LSLAPICFG naming nothing is an error, for the outlet and for an LSL source.
  setenv("LSLAPICFG", test::scratch_file("missing_api.cfg").c_str(), 1);
  EXPECT_TRUE(message_of(toml).find("lsl.config: liblsl's configuration: LSLAPICFG=") != std::string::npos) << message_of(toml);
  const auto source = test::write_scratch_file(
      "liblsl-source.toml", "[source]\ntype = \"lsl\"\nquery = \"name='a'\"\n[[channel]]\nlabel = \"Cz\"\nsignal = \"inner\"\nreference = \"outer\"\n");
  EXPECT_TRUE(message_of(source).find("source.config: liblsl's configuration: LSLAPICFG=") != std::string::npos)
      << message_of(source);
}

TEST(LslSinkConfig, ErrorsNameFileLineAndKey) {
  const auto head = replay_config() + "[lsl]\nenabled = true\n";
  const int line = static_cast<int>(std::count(head.begin(), head.end(), '\n')) + 1;  // of the next key
  const auto at = [&](const fs::path& file, const std::string& key) {
    return file.string() + ":" + std::to_string(line) + ": lsl." + key + ": ";
  };
  const auto unknown = test::write_scratch_file("unknown.toml", head + "colour = \"blue\"\n");
  EXPECT_EQ(message_of(unknown), at(unknown, "colour") + "unknown key");
  const auto format = test::write_scratch_file("format.toml", head + "channel_format = \"int16\"\n");
  EXPECT_EQ(message_of(format), at(format, "channel_format") + "'int16': expected \"double64\" or \"float32\"");
  for (const std::string key : {"name", "type", "source_id"}) {
    const auto empty = test::write_scratch_file("empty-" + key + ".toml", head + key + " = \"\"\n");
    EXPECT_EQ(message_of(empty), at(empty, key) + "must not be empty");
  }
  const auto enabled = test::write_scratch_file("enabled.toml", replay_config() + "[lsl]\nenabled = \"yes\"\n");
  EXPECT_TRUE(message_of(enabled).starts_with(enabled.string() + ":" + std::to_string(line - 1) +
                                              ": lsl.enabled: expected true or false"))
      << message_of(enabled);
  const auto loopback = test::write_scratch_file("loopback.toml", head + "loopback_only = 1\n");
  EXPECT_TRUE(message_of(loopback).starts_with(at(loopback, "loopback_only") + "expected true or false")) << message_of(loopback);
  const auto missing = test::write_scratch_file("missing.toml", head + "config = \"nowhere.cfg\"\n");
  EXPECT_EQ(message_of(missing), at(missing, "config") + (test::scratch_file("nowhere.cfg")).string() + " does not exist");
  // A bad lsl_api.cfg: its own file and line after the key's.
  const auto cfg = test::write_scratch_file("bad_api.cfg", "[ports]\nBasePort = many\n");
  const auto bad = test::write_scratch_file("bad-api.toml", head + "config = \"bad_api.cfg\"\n");
  const auto message = message_of(bad);
  EXPECT_TRUE(message.starts_with(at(bad, "config") + cfg.string() + ":2: ports.BasePort: expected a whole number")) << message;
  // Wrong types are the reader's errors, with the key.
  const auto number = test::write_scratch_file("number.toml", head + "name = 5\n");
  EXPECT_TRUE(message_of(number).starts_with(at(number, "name"))) << message_of(number);
}

// The outlet's description from a pipeline's stream: the TCP frame's
// channels in its order, LSL's units, the trigger typed, the chain's
// settings under <dnf>.
TEST(LslSink, OutletDescribesTheStreamedChannels) {
  auto c = load_config(test::write_scratch_file("desc.toml", "[baselines]\nlms = true\n[dnf]\ntaps = 12\n" + replay_config() +
                                              "[lsl]\nenabled = true\nchannel_format = \"float32\"\n"));
  const auto source = c.source->open(c, false);
  Pipeline pipeline(c, *source, no_log);
  const auto& stream = pipeline.description();
  const auto outlet = lsl_outlet_config(lsl_of(c), stream);
  EXPECT_EQ(outlet.name, "dnfkit");
  EXPECT_EQ(outlet.type, "EEG");
  EXPECT_EQ(outlet.source_id, c.stream_id);
  EXPECT_EQ(outlet.channel_format, lsl::ChannelFormat::float32);
  EXPECT_EQ(outlet.nominal_srate, 250.0);
  EXPECT_TRUE(outlet.loopback_only);
  ASSERT_EQ(outlet.channels.size(), stream.frame_width());
  ASSERT_EQ(outlet.channels.size(), 3u);
  const std::vector<std::string> labels{"Cz", "Cz_lms", "trigger"}, types{"EEG", "EEG", "Trigger"},
      units{"volts", "volts", ""}, outputs{"dnf", "lms"};
  for (std::size_t k = 0; k < 3; ++k) {
    EXPECT_EQ(outlet.channels[k].label, labels[k]);
    EXPECT_EQ(outlet.channels[k].type, types[k]);
    EXPECT_EQ(outlet.channels[k].unit, units[k]);
  }
  for (std::size_t k = 0; k < 2; ++k) {
    ASSERT_EQ(outlet.channels[k].extra.size(), 1u);
    const auto& dnf = outlet.channels[k].extra[0];
    EXPECT_EQ(dnf.name, "dnf");
    EXPECT_EQ(dnf.child_text("signal"), "inner");
    EXPECT_EQ(dnf.child_text("reference"), "outer");
    EXPECT_EQ(dnf.child_text("output"), outputs[k]);
    EXPECT_EQ(dnf.child_text("taps"), "12");
    EXPECT_EQ(dnf.child_text("baselines"), "lms");
    EXPECT_EQ(dnf.child_text("arithmetic"), "double");
  }
  EXPECT_TRUE(outlet.channels[2].extra.empty());
  EXPECT_EQ(lsl_unit("uV"), "microvolts");
  EXPECT_EQ(lsl_unit("m/s^2"), "m/s^2");
  EXPECT_NO_THROW(outlet.validate());
}

namespace {

constexpr double kFs = 250.0;

// Frames at exact 4 ms arrivals, a bridged gap, more frames; the trigger
// goes to 1 every 100 samples.
class PacedSource final : public io::Source {
 public:
  /// stamps: the source's own stamp of sample k (an LSL inlet's); none: 0, the arrival counts.
  explicit PacedSource(std::chrono::steady_clock::time_point t0, std::function<double(std::uint64_t)> stamps = {})
      : t0_(t0), stamps_(std::move(stamps)), channels_{{"inner", "V", 0}, {"outer", "V", 0}, {"trigger", "", 0}} {}
  [[nodiscard]] double fs() const override { return kFs; }
  [[nodiscard]] const std::vector<io::ChannelInfo>& channels() const override { return channels_; }
  static std::vector<double> values(std::uint64_t k) {
    const double t = static_cast<double>(k) / kFs, noise = 2e-5 * std::sin(2 * 3.14159 * 50 * t);
    return {1e-5 * std::sin(2 * 3.14159 * 3 * t) + noise, 0.9 * noise, k % 100 == 0 ? 1.0 : 0.0};
  }
  // Every 4 ms, but frame 300 arrives before 299 (as if read with it, late).
  [[nodiscard]] std::chrono::steady_clock::time_point arrival(std::uint64_t k) const {
    return t0_ + std::chrono::microseconds(k == 300 ? 4000 * 299 - 1000 : 4000 * k);
  }
  void run(io::SourceListener& listener, std::stop_token) override {
    for (std::uint64_t k = 0; k < 400; ++k) {
      if (k == 250) {
        listener.on_gap({250, 10, "drop"});
        k = 259;
        continue;
      }
      const auto v = values(k);
      listener.on_frame({k, arrival(k), v, stamps_ ? stamps_(k) : 0.0});
    }
  }

 private:
  std::chrono::steady_clock::time_point t0_;
  std::function<double(std::uint64_t)> stamps_;
  std::vector<io::ChannelInfo> channels_;
};

// What the TCP stream carries, frame by frame (bridged frames included).
class StreamedFrames final : public FrameSink {
 public:
  explicit StreamedFrames(std::vector<std::vector<double>>& frames) : frames_(frames) {}
  [[nodiscard]] std::string_view name() const override { return "kept"; }
  void start(const StreamDescription& s) override { width_ = s.frame_width(); }
  void frame(const SinkFrame& f) override { frames_.emplace_back(f.cleaned.begin(), f.cleaned.end()); }
  void gap(const SinkGap& g) override {
    for (std::size_t k = 0; k < g.count && g.bridged; ++k) {
      frames_.emplace_back(g.frames.begin() + static_cast<std::ptrdiff_t>(k * width_),
                           g.frames.begin() + static_cast<std::ptrdiff_t>((k + 1) * width_));
    }
  }

 private:
  std::vector<std::vector<double>>& frames_;
  std::size_t width_ = 0;
};

// What dnfkit's inlet gets, with the outlet's own timestamps.
struct Received final : io::SourceListener {
  lsl::LslInletSource* source = nullptr;
  std::mutex mutex;
  std::vector<std::vector<double>> frames;
  std::vector<double> stamps;
  std::size_t gaps = 0;
  void on_frame(const io::SourceFrame& f) override {
    std::lock_guard lock(mutex);
    frames.emplace_back(f.values.begin(), f.values.end());
    stamps.push_back(source->last_source_timestamp());
  }
  void on_gap(const io::SourceGap&) override { ++gaps; }
  std::size_t count() {
    std::lock_guard lock(mutex);
    return frames.size();
  }
};

bool same_bits(double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; }

}  // namespace

// The source's 400 instants through the pipeline and an LslSink (this
// test's own ports) into dnfkit's inlet: what the stream carried, what the
// inlet got, and the pipeline's status.
struct ThroughInlet {
  std::vector<std::vector<double>> streamed;
  Received received;
  nlohmann::json status;
};

void run_through_inlet(DaemonConfig& c, PacedSource& source, ThroughInlet& out, std::uint16_t base_port) {
  c.bridge_seconds = 0.1;
  // Ports of this test's own, and KnownPeers on loopback (as interop.py's configuration).
  auto settings = lsl_of(c);
  settings.api = lsl::loopback_lsl_config();
  settings.api.multicast_port = static_cast<std::uint16_t>(base_port - 1);
  settings.api.base_port = base_port;
  Pipeline pipeline(c, source, no_log);
  pipeline.add_sink(std::make_unique<StreamedFrames>(out.streamed));
  auto owned = std::make_unique<LslSink>(settings);
  const auto& sink = *owned;
  pipeline.add_sink(std::move(owned));
  pipeline.start();
  EXPECT_EQ(sink.data().info().name, settings.name);
  EXPECT_EQ(sink.markers().info().name, settings.name + "-markers");
  EXPECT_EQ(sink.markers().info().type, "Markers");
  EXPECT_EQ(sink.markers().info().source_id, c.stream_id + "-markers");

  lsl::LslInletConfig inlet_config{.query = "name='" + settings.name + "'", .lsl = settings.api, .resolve_timeout_seconds = 10};
  lsl::LslInletSource inlet(inlet_config);
  ASSERT_EQ(inlet.channels().size(), 2u);  // Cz, trigger
  EXPECT_EQ(inlet.channels()[0].label, "Cz");
  EXPECT_EQ(inlet.channels()[1].label, "trigger");
  EXPECT_EQ(inlet.fs(), kFs);
  auto& received = out.received;
  received.source = &inlet;
  std::jthread reader([&](std::stop_token stop) { inlet.run(received, stop); });
  // No history in LSL: push once the inlet is connected.
  for (int k = 0; k < 500 && sink.data().inlets().empty(); ++k) std::this_thread::sleep_for(std::chrono::milliseconds(10));
  ASSERT_EQ(sink.data().inlets().size(), 1u);
  source.run(pipeline, {});
  for (int k = 0; k < 500 && received.count() < 400; ++k) std::this_thread::sleep_for(std::chrono::milliseconds(10));
  reader.request_stop();
  reader.join();
  out.status = pipeline.status();
  pipeline.stop();
}

// The trigger's rises in what the stream carried (bridged frames included).
std::size_t trigger_rises(const std::vector<std::vector<double>>& streamed) {
  std::size_t rises = 0;
  for (std::size_t k = 0; k < streamed.size(); ++k) {
    if (streamed[k][1] != 0.0 && (k == 0 || streamed[k - 1][1] == 0.0)) ++rises;
  }
  return rises;
}

TEST(LslSink, AnInletGetsEveryStreamedFrameWithItsArrivalStamp) {
  auto c = load_config(test::write_scratch_file("sink.toml", replay_config() + "[lsl]\nenabled = true\nname = \"dnfkit-sink-test\"\n"
                                                "dejitter = false\n"));
  const auto t0 = std::chrono::steady_clock::now();
  PacedSource source(t0);
  ThroughInlet run;
  run_through_inlet(c, source, run, 28572);
  const auto& streamed = run.streamed;
  const auto& received = run.received;
  ASSERT_EQ(streamed.size(), 400u);  // 390 frames and 10 bridged ones
  ASSERT_EQ(received.frames.size(), 400u);
  for (std::size_t k = 0; k < 400; ++k) {
    for (std::size_t v = 0; v < 2; ++v) {
      ASSERT_TRUE(same_bits(received.frames[k][v], streamed[k][v])) << "sample " << k << " value " << v;
    }
    // Real frames: their arrival, but never before the stamp of the frame
    // before; bridged ones: 1/fs after the frame before the gap.
    const double expected = k >= 250 && k < 260 ? lsl::to_local_clock(source.arrival(249)) + static_cast<double>(k - 249) / kFs
                            : k == 300          ? lsl::to_local_clock(source.arrival(299))
                                                : lsl::to_local_clock(source.arrival(k));
    ASSERT_TRUE(same_bits(received.stamps[k], expected)) << "sample " << k << ": " << received.stamps[k] << " vs " << expected;
  }
  // Markers: each rise of the streamed (delayed) trigger, bridged frames
  // included, and the gap.
  const auto rises = trigger_rises(streamed);
  EXPECT_GE(rises, 3u);
  const auto& status = run.status;
  ASSERT_TRUE(status.contains("lsl"));
  EXPECT_EQ(status["lsl"]["name"], "dnfkit-sink-test");
  EXPECT_EQ(status["lsl"]["pushed"], 400);
  EXPECT_EQ(status["lsl"]["dropped"], 0);
  EXPECT_EQ(status["lsl"]["stamps_replaced"], 0);
  EXPECT_EQ(status["lsl"]["markers"]["pushed"], rises + 1);
  EXPECT_EQ(received.gaps, 0u);
}

// Issue 37: a source whose stamps glitch (sample 100 stamped +1e6 s, 200
// +inf, 300 10 s back): the outlet's stamps stay on the sample clock, each
// glitch costs its own sample only, replaced and counted, a marker each.
TEST(LslSink, AGlitchInTheSourcesStampsCostsOnlyThatSample) {
  auto c = load_config(test::write_scratch_file("glitch.toml", replay_config() +
                                                "[lsl]\nenabled = true\nname = \"dnfkit-glitch-test\"\n"));
  const auto stamp = [](std::uint64_t k) { return 5000.0 + static_cast<double>(k) / kFs; };
  PacedSource source(std::chrono::steady_clock::now(), [&](std::uint64_t k) {
    return k == 100 ? stamp(k) + 1e6 : k == 200 ? std::numeric_limits<double>::infinity() : k == 300 ? stamp(k) - 10 : stamp(k);
  });
  ThroughInlet run;
  run_through_inlet(c, source, run, 28582);
  ASSERT_EQ(run.received.stamps.size(), 400u);
  for (std::size_t k = 0; k < 400; ++k) {
    // The bridged frames' stamps are counted on from the one before: the
    // rounding of a few additions.
    ASSERT_NEAR(run.received.stamps[k], stamp(k), 1e-9) << "sample " << k;
  }
  const auto& lsl = run.status["lsl"];
  EXPECT_EQ(lsl["stamps_replaced"], 3);
  EXPECT_EQ(lsl["clock_reanchored"], 0);
  EXPECT_EQ(lsl["markers"]["pushed"], trigger_rises(run.streamed) + 1 + 3);
}

// [source] type = "lsl" (daemon/sources/lsl.cpp): its keys read and checked
// with the configuration; opening it resolves the stream, whose rate and
// labels the source then has.
TEST(LslSource, KeysAreCheckedWithTheConfiguration) {
  const std::string channel = "[[channel]]\nlabel = \"Cz\"\nsignal = \"inner\"\nreference = \"outer\"\n";
  const auto missing = test::write_scratch_file("lsl-no-query.toml", "[source]\ntype = \"lsl\"\n" + channel);
  EXPECT_TRUE(message_of(missing).starts_with(missing.string() + ":1: source.query: missing")) << message_of(missing);
  const auto bad = test::write_scratch_file("lsl-bad-query.toml", "[source]\ntype = \"lsl\"\nquery = \"name=\"\n" + channel);
  EXPECT_TRUE(message_of(bad).starts_with(bad.string() + ":3: source.query: ")) << message_of(bad);
  const auto timeout = test::write_scratch_file("lsl-timeout.toml", "[source]\ntype = \"lsl\"\nquery = \"name='a'\"\ntimeout = 0\n" + channel);
  EXPECT_EQ(message_of(timeout), timeout.string() + ":4: source.timeout: must be in (0, 600] s");
  const auto cfg = test::write_scratch_file("lsl-cfg.toml", "[source]\ntype = \"lsl\"\nquery = \"name='a'\"\nconfig = \"none.cfg\"\n" + channel);
  EXPECT_EQ(message_of(cfg), cfg.string() + ":4: source.config: '" + (test::scratch_file("none.cfg")).string() + "': no such lsl_api.cfg");
  const auto other = test::write_scratch_file("lsl-other.toml", "[source]\ntype = \"lsl\"\nquery = \"name='a'\"\nfile = \"x.tsv\"\n" + channel);
  EXPECT_TRUE(message_of(other).starts_with(other.string() + ":4: source.file: a key of the \"replay\" source, not of type = \"lsl\""))
      << message_of(other);
  const auto c = load_config(test::write_scratch_file("lsl-ok.toml", "[source]\ntype = \"lsl\"\nquery = \"name='a'\"\n" + channel));
  EXPECT_EQ(c.source_type->name, "lsl");
  EXPECT_FALSE(c.source->nominal_fs());  // only the stream tells
  EXPECT_EQ(c.source->origin(), "name='a'");
}

TEST(LslSource, TheResolvedStreamGivesRateAndChannels) {
  // An amplifier: dnfkit's own outlet, on ports of this test's own.
  test::write_scratch_file("amp_api.cfg", "[ports]\nMulticastPort = 28581\nBasePort = 28582\n[multicast]\nResolveScope = machine\n"
                       "AddressesOverride = {127.0.0.1}\n[lab]\nKnownPeers = {127.0.0.1}\n");
  lsl::LslOutletConfig amp;
  amp.name = "amp-test";
  amp.nominal_srate = 500;
  amp.source_id = "amp-test-1";
  amp.lsl = lsl::load_lsl_config(test::scratch_file("amp_api.cfg"));
  amp.channels = {{.label = "inner", .unit = "microvolts", .type = "EEG"}, {.label = "outer", .unit = "microvolts", .type = "EEG"}};
  lsl::LslOutlet outlet(amp);
  const std::string channel = "[[channel]]\nlabel = \"Cz\"\nsignal = \"inner\"\nreference = \"outer\"\n";
  const auto c = load_config(test::write_scratch_file("lsl-amp.toml", "[source]\ntype = \"lsl\"\nquery = \"name='amp-test'\"\ntimeout = 5\n"
                                                   "config = \"amp_api.cfg\"\n" + channel));
  const auto source = c.source->open(c, false);
  EXPECT_EQ(source->fs(), 500.0);
  ASSERT_EQ(source->channels().size(), 2u);
  EXPECT_EQ(source->channels()[0].label, "inner");
  EXPECT_EQ(source->channels()[1].label, "outer");
  EXPECT_EQ(source->channels()[0].unit, "V");  // microvolts delivered in volts
  const Pipeline pipeline(c, *source, no_log);  // the channels found by label, the chains built at 500 Hz
  EXPECT_EQ(pipeline.description().fs, 500.0);
  // No stream of that name: the message names the key and the query.
  const auto none = load_config(test::write_scratch_file("lsl-none.toml", "[source]\ntype = \"lsl\"\nquery = \"name='nobody'\"\ntimeout = 0.3\n"
                                                       "config = \"amp_api.cfg\"\n" + channel));
  try {
    (void)none.source->open(none, false);
    ADD_FAILURE() << "a stream that is not there was opened";
  } catch (const std::runtime_error& e) {
    EXPECT_TRUE(std::string(e.what()).starts_with(none.where("source.query") + ": LSL: no stream matches name='nobody'")) << e.what();
  }
}
