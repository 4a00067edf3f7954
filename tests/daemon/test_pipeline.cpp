// The daemon's composition (daemon/pipeline.hpp) driven by a scripted
// source, with sinks that keep what they get: frames in order to every
// sink, one gap decision for all, a failing sink that stops no other; and
// the recording sink's file (rows before the first sample, held rows,
// annotations, the values cleaned being the values stored).

#include <gtest/gtest.h>

#include <limits>

#include <unistd.h>

#include <cmath>
#include <condition_variable>
#include <filesystem>
#include <memory>
#include <mutex>
#include <numbers>
#include <optional>
#include <stdexcept>
#include <string>
#include <thread>
#include <variant>
#include <vector>

#include "dnfkit/io/recording.hpp"
#include "dnfkit/io/source.hpp"
#include "pipeline.hpp"
#include "sinks/recording_sink.hpp"
#include "support/reference.hpp"

using namespace dnfkit;
using namespace dnfkit::daemon;

namespace {

constexpr double kFs = 250.0;

// Frames and gaps in a given order, at once (no clock): frame k carries
// ch1 = a slow sine plus a faster "noise" that ch2 sees too, and din.
class ScriptedSource final : public io::Source {
 public:
  explicit ScriptedSource(double fs = kFs, std::size_t extra_channels = 0)
      : fs_(fs), channels_{{"ch1", "V", 1e-3}, {"ch2", "V", 1e-3}, {"din", "", 0.0}} {
    for (std::size_t k = 0; k < extra_channels; ++k) channels_.push_back({"x" + std::to_string(k), "V", 1e-3});
  }
  void frames(std::uint64_t first, std::uint64_t end) {
    for (auto k = first; k < end; ++k) script_.emplace_back(k);
  }
  void gap(std::uint64_t first, std::uint64_t count, std::string reason, bool bridgeable = true) {
    script_.emplace_back(io::SourceGap{first, count, std::move(reason), bridgeable});
  }
  static std::vector<double> values(std::uint64_t k) {
    using std::numbers::pi;
    const double t = static_cast<double>(k) / kFs, noise = 2e-5 * std::sin(2 * pi * 60.3 * t);
    return {1e-5 * std::sin(2 * pi * 3 * t) + noise, 0.8 * noise + 1e-6 * std::cos(2 * pi * 97 * t),
            k % 100 == 0 ? 1.0 : 0.0};
  }
  [[nodiscard]] double fs() const override { return fs_; }
  [[nodiscard]] const std::vector<io::ChannelInfo>& channels() const override { return channels_; }
  void run(io::SourceListener& listener, std::stop_token) override {
    for (const auto& step : script_) {
      if (const auto* k = std::get_if<std::uint64_t>(&step)) {
        const auto v = values(*k);
        listener.on_frame({*k, std::chrono::steady_clock::now(), v});
      } else {
        listener.on_gap(std::get<io::SourceGap>(step));
      }
    }
  }

 private:
  double fs_;
  std::vector<io::ChannelInfo> channels_;
  std::vector<std::variant<std::uint64_t, io::SourceGap>> script_;
};

// What a sink got.
struct Kept {
  std::optional<StreamDescription> started;
  std::vector<std::uint64_t> samples;
  std::vector<std::vector<double>> raw, cleaned;
  struct Gap {
    std::uint64_t first, count;
    std::string reason;
    bool bridged;
    std::vector<double> held_raw, frames;
    bool operator==(const Gap&) const = default;
  };
  std::vector<Gap> gaps;
  bool stopped = false;
};

class KeepingSink final : public FrameSink {
 public:
  KeepingSink(Kept& kept, std::string name, std::optional<std::uint64_t> fail_at = std::nullopt)
      : kept_(kept), name_(std::move(name)), fail_at_(fail_at) {}
  [[nodiscard]] std::string_view name() const override { return name_; }
  void start(const StreamDescription& s) override { kept_.started = s; }
  void frame(const SinkFrame& f) override {
    if (fail_at_ && f.sample == *fail_at_) throw std::runtime_error("disk on fire");
    kept_.samples.push_back(f.sample);
    kept_.raw.emplace_back(f.raw.begin(), f.raw.end());
    kept_.cleaned.emplace_back(f.cleaned.begin(), f.cleaned.end());
  }
  void gap(const SinkGap& g) override {
    kept_.gaps.push_back({g.first, g.count, std::string(g.reason), g.bridged, {g.held_raw.begin(), g.held_raw.end()},
                          {g.frames.begin(), g.frames.end()}});
  }
  void stop() override { kept_.stopped = true; }

 private:
  Kept& kept_;
  std::string name_;
  std::optional<std::uint64_t> fail_at_;
};

// One channel Cz = DNF(ch1; ch2) with its LMS baseline, and din streamed.
DaemonConfig config() {
  DaemonConfig c;
  c.file = "test.toml";
  ChannelSpec cz{.label = "Cz", .signal = "ch1", .references = {"ch2"}};
  cz.settings.set("dnf.taps", std::uint64_t{10}, "the test");
  cz.settings.set("baselines.lms", true, "the test");
  for (const char* key : {"baselines.nlms", "baselines.laplace"}) cz.settings.set(key, false, "the test");
  c.channels = {cz};
  c.trigger = "din";
  c.threads = 1;
  c.stream_id = "test-stream";
  return c;
}

// The same chain as the pipeline's, run by hand.
dnf::CancellerBank reference_bank(const DaemonConfig& c) {
  const auto resolved = c.channels[0].settings.resolve(kFs);
  std::vector<dnf::BankChannel> channels;
  channels.push_back({dnf::ChannelRoute{.signal = 0, .references = {1}}, resolved.canceller, resolved.single_precision});
  return dnf::CancellerBank(std::move(channels), 3, 2, 1);
}

// A chain's row as the stream carries it: the DNF output, the LMS baseline, the trigger.
std::vector<double> frame_of(std::span<const double> row) {
  return {row[dnf::NoiseCanceller::kDnf], row[dnf::NoiseCanceller::kRemover + 1], row[row.size() - 2]};
}

std::vector<std::string> logged;
void keep_log(const std::string& m) { logged.push_back(m); }

}  // namespace

// Issue 37: a declared rate or channel count nothing can serve is refused
// when the pipeline is made (at --check and at the start alike), naming it,
// before a buffer is sized from it.
TEST(Pipeline, AbsurdDeclaredShapesAreRefused) {
  const auto message = [](double fs, std::size_t extra) {
    ScriptedSource source(fs, extra);
    try {
      Pipeline pipeline(config(), source, keep_log);
    } catch (const std::runtime_error& e) {
      return std::string(e.what());
    }
    return std::string("accepted");
  };
  EXPECT_NE(message(1e6, 0).find("the source declares 1000000 Hz; dnfkitd takes rates above 0 and up to 100000 Hz"),
            std::string::npos)
      << message(1e6, 0);
  EXPECT_NE(message(std::numeric_limits<double>::infinity(), 0).find("declares inf Hz"), std::string::npos);
  EXPECT_NE(message(kFs, 2000).find("the source declares 2003 channels; dnfkitd takes up to 1024"), std::string::npos)
      << message(kFs, 2000);
  EXPECT_EQ(message(kFs, 0), "accepted");
}

// A bridged gap's frames are made at once for every sink: at most 32 MiB of
// them, whatever the declared rate and width. One channel (3 values a
// frame: 24 bytes here, 32 + 96 + 16 in the stream, 24 in each of the 16
// clients' queues: 552 bytes) at 100 kHz bridges at most 32 MiB / 55.2 MB/s
// = 0.6079 s, floored to 0.607 s as the log says.
TEST(Pipeline, ABridgedGapsMemoryIsBounded) {
  auto c = config();
  c.bridge_seconds = 20;  // the default's place: no position, so shortened and logged
  ScriptedSource source(1e5);
  source.frames(0, 10);
  source.gap(10, 60700, "drop");  // 0.607 s: the most bridged
  source.frames(60710, 60720);
  source.gap(60720, 60701, "drop");  // one more: restarted
  source.frames(121421, 121430);
  logged.clear();
  Pipeline pipeline(c, source, keep_log);
  EXPECT_NE(std::find(logged.begin(), logged.end(),
                      "gaps up to 0.607 s are bridged, not 20 s: bridging 20 s of 3 values at 100000 Hz takes 1053 MiB, "
                      "more than the 32 MiB a gap may take ([source] bridge_seconds)"),
            logged.end())
      << (logged.empty() ? "" : logged.back());
  Kept kept;
  pipeline.add_sink(std::make_unique<KeepingSink>(kept, "kept"));
  pipeline.start();
  source.run(pipeline, {});
  pipeline.stop();
  ASSERT_EQ(kept.gaps.size(), 2u);
  EXPECT_TRUE(kept.gaps[0].bridged);
  EXPECT_EQ(kept.gaps[0].frames.size(), 3u * 60700u);
  EXPECT_FALSE(kept.gaps[1].bridged);
  EXPECT_TRUE(kept.gaps[1].frames.empty());
  // Given in the configuration, the same is refused, naming the key: --check says it too.
  c.positions["source.bridge_seconds"] = "test.toml:3";
  try {
    Pipeline refused(c, source, keep_log);
    ADD_FAILURE() << "accepted";
  } catch (const std::runtime_error& e) {
    EXPECT_STREQ(e.what(),
                 "test.toml:3: source.bridge_seconds: bridging 20 s of 3 values at 100000 Hz takes 1053 MiB, more than "
                 "the 32 MiB a gap may take (at most 0.607 s here)");
  }
}

// A sink whose start fails after one that runs a thread of its own (the web
// view's server): the error reaches the caller and the pipeline ends, the
// started sink stopped. (dnfkitd once hung there, silent, in ~Pipeline's join.)
TEST(Pipeline, ASinkThatFailsToStartStopsTheStartedOnes) {
  class ThreadedSink final : public FrameSink {
   public:
    [[nodiscard]] std::string_view name() const override { return "threaded"; }
    void start(const StreamDescription&) override {
      worker_ = std::thread([this] {
        std::unique_lock lock(mutex_);
        stopped_.wait(lock, [this] { return stop_; });
      });
    }
    void frame(const SinkFrame&) override {}
    void gap(const SinkGap&) override {}
    void stop() override {
      std::lock_guard lock(mutex_);
      stop_ = true;
      stopped_.notify_all();
    }
    void join() override {
      if (worker_.joinable()) worker_.join();
    }

   private:
    std::mutex mutex_;
    std::condition_variable stopped_;
    bool stop_ = false;
    std::thread worker_;
  };
  class FailingSink final : public FrameSink {
   public:
    [[nodiscard]] std::string_view name() const override { return "failing"; }
    void start(const StreamDescription&) override { throw std::runtime_error("cannot start"); }
    void frame(const SinkFrame&) override {}
    void gap(const SinkGap&) override {}
  };
  ScriptedSource source;
  auto pipeline = std::make_unique<Pipeline>(config(), source, keep_log);
  pipeline->add_sink(std::make_unique<ThreadedSink>());
  pipeline->add_sink(std::make_unique<FailingSink>());
  EXPECT_THROW(pipeline->start(), std::runtime_error);
  pipeline.reset();  // joins the threaded sink: returns only if it was stopped
}

TEST(Pipeline, EverySinkGetsTheFramesInOrder) {
  const auto c = config();
  ScriptedSource source;
  source.frames(0, 300);
  Pipeline pipeline(c, source, keep_log);
  Kept a, b;
  pipeline.add_sink(std::make_unique<KeepingSink>(a, "a"));
  pipeline.add_sink(std::make_unique<KeepingSink>(b, "b"));
  pipeline.start();
  source.run(pipeline, {});
  pipeline.stop();

  ASSERT_TRUE(a.started);
  EXPECT_EQ(a.started->id, "test-stream");
  EXPECT_EQ(a.started->fs, kFs);
  ASSERT_EQ(a.started->raw.size(), 3u);
  EXPECT_EQ(a.started->raw[2].label, "din");
  ASSERT_EQ(a.started->cleaned.size(), 2u);
  EXPECT_EQ(a.started->cleaned[0].label, "Cz");
  EXPECT_EQ(a.started->cleaned[1].label, "Cz_lms");
  ASSERT_TRUE(a.started->trigger);
  EXPECT_EQ(a.started->trigger->label, "din");
  EXPECT_EQ(a.started->frame_width(), 3u);

  ASSERT_EQ(a.samples.size(), 300u);
  for (std::uint64_t k = 0; k < 300; ++k) EXPECT_EQ(a.samples[k], k);
  EXPECT_EQ(a.samples, b.samples);
  EXPECT_EQ(a.raw, b.raw);
  EXPECT_EQ(a.cleaned, b.cleaned);
  // Without a recording the raw values are the source's, and the frames
  // the chain's: its DNF output, its LMS baseline, the (delayed) trigger.
  auto bank = reference_bank(c);
  for (std::uint64_t k = 0; k < 300; ++k) {
    const auto v = ScriptedSource::values(k);
    EXPECT_EQ(a.raw[k], v);
    ASSERT_EQ(a.cleaned[k], frame_of(bank.process(v)[0])) << "frame " << k;
  }
  EXPECT_TRUE(a.stopped && b.stopped);
  EXPECT_EQ(pipeline.status()["last_sample"], 299);
}

TEST(Pipeline, AGapReachesEverySinkOnceAndAlike) {
  auto c = config();
  c.bridge_seconds = 0.5;  // 125 samples
  ScriptedSource source;
  source.frames(0, 100);
  source.gap(100, 10, "drop");  // bridged
  source.frames(110, 200);
  source.gap(200, 500, "stall");  // restarted
  source.frames(700, 750);
  Pipeline pipeline(c, source, keep_log);
  Kept a, b;
  pipeline.add_sink(std::make_unique<KeepingSink>(a, "a"));
  pipeline.add_sink(std::make_unique<KeepingSink>(b, "b"));
  pipeline.start();
  source.run(pipeline, {});

  ASSERT_EQ(a.gaps.size(), 2u);
  EXPECT_EQ(a.gaps, b.gaps);
  EXPECT_EQ(a.samples, b.samples);
  EXPECT_EQ(a.cleaned, b.cleaned);
  const auto& bridged = a.gaps[0];
  EXPECT_TRUE(bridged.bridged);
  EXPECT_EQ(bridged.first, 100u);
  EXPECT_EQ(bridged.count, 10u);
  EXPECT_EQ(bridged.reason, "drop");
  EXPECT_EQ(bridged.held_raw, ScriptedSource::values(99));
  const auto& restarted = a.gaps[1];
  EXPECT_FALSE(restarted.bridged);
  EXPECT_EQ(restarted.first, 200u);
  EXPECT_EQ(restarted.count, 500u);
  EXPECT_TRUE(restarted.frames.empty());  // every lost instant stands for a NaN frame
  EXPECT_EQ(restarted.held_raw, ScriptedSource::values(199));

  // The frames made for the bridge are the chain's bridge(), and the chain
  // restarts at the long gap, as dnf::CancellerBank run by hand.
  auto bank = reference_bank(c);
  std::vector<std::vector<double>> expected;
  for (std::uint64_t k = 0; k < 100; ++k) expected.push_back(frame_of(bank.process(ScriptedSource::values(k))[0]));
  std::vector<double> bridge_frames;
  for (int k = 0; k < 10; ++k) {
    const auto f = frame_of(bank.bridge()[0]);
    bridge_frames.insert(bridge_frames.end(), f.begin(), f.end());
  }
  EXPECT_EQ(bridged.frames, bridge_frames);
  for (std::uint64_t k = 110; k < 200; ++k) expected.push_back(frame_of(bank.process(ScriptedSource::values(k))[0]));
  bank.restart();
  for (std::uint64_t k = 700; k < 750; ++k) expected.push_back(frame_of(bank.process(ScriptedSource::values(k))[0]));
  EXPECT_EQ(a.cleaned, expected);

  const auto status = pipeline.status();
  EXPECT_EQ(status["last_sample"], 749);
  ASSERT_EQ(status["gaps"].size(), 2u);
  EXPECT_EQ(status["gaps"][1]["reason"], "stall");
}

// What one sink kept of a scripted run.
Kept run_with_one_sink(const DaemonConfig& c, ScriptedSource& source) {
  Kept kept;
  {
    Pipeline pipeline(c, source, keep_log);
    pipeline.add_sink(std::make_unique<KeepingSink>(kept, "a"));
    pipeline.start();
    source.run(pipeline, {});
  }
  return kept;
}

// A source whose data keeps breaking (an LSL outlet's framing) says its gaps
// are not to be bridged: however short, the chain restarts and no frame is
// made up for them.
TEST(Pipeline, AnUnbridgeableGapRestartsHoweverShort) {
  auto c = config();
  c.bridge_seconds = 0.5;
  ScriptedSource source;
  source.frames(0, 100);
  source.gap(100, 10, "framing broken", false);
  source.frames(110, 150);
  const auto a = run_with_one_sink(c, source);
  ASSERT_EQ(a.gaps.size(), 1u);
  EXPECT_FALSE(a.gaps[0].bridged);
  EXPECT_TRUE(a.gaps[0].frames.empty());
}

TEST(Pipeline, AGapBeforeTheFirstSampleRestarts) {
  ScriptedSource source;
  source.gap(0, 5, "connect");  // short, but there is nothing to bridge
  source.frames(5, 20);
  const auto a = run_with_one_sink(config(), source);
  ASSERT_EQ(a.gaps.size(), 1u);
  EXPECT_FALSE(a.gaps[0].bridged);
  EXPECT_EQ(a.gaps[0].held_raw, std::vector<double>(3, 0.0));
}

TEST(Pipeline, AFailingSinkStopsNoOther) {
  logged.clear();
  ScriptedSource source;
  source.frames(0, 100);
  source.gap(100, 5, "drop");
  source.frames(105, 150);
  const auto c = config();
  Pipeline pipeline(c, source, keep_log);
  Kept a, failing, b;
  pipeline.add_sink(std::make_unique<KeepingSink>(a, "a"));
  pipeline.add_sink(std::make_unique<KeepingSink>(failing, "lsl-outlet", 50));
  pipeline.add_sink(std::make_unique<KeepingSink>(b, "b"));
  pipeline.start();
  source.run(pipeline, {});
  pipeline.stop();

  EXPECT_EQ(a.samples.size(), 145u);
  EXPECT_EQ(a.samples, b.samples);
  EXPECT_EQ(a.cleaned, b.cleaned);
  EXPECT_EQ(a.gaps, b.gaps);
  EXPECT_EQ(a.gaps.size(), 1u);
  EXPECT_TRUE(a.stopped && b.stopped);
  // The failing sink got what came before its failure, and nothing after.
  EXPECT_EQ(failing.samples.size(), 50u);
  EXPECT_TRUE(failing.gaps.empty());
  EXPECT_FALSE(failing.stopped);
  ASSERT_EQ(logged.size(), 1u);
  EXPECT_EQ(logged[0], "sink lsl-outlet failed in frame: disk on fire; it gets nothing more, the other sinks go on");
  EXPECT_EQ(pipeline.status()["sinks_failed"], nlohmann::json::array({"lsl-outlet"}));
}

// The recording as a sink: rows are sample counters from the first lost
// instant on, the chains clean the values the file stores, gaps are noted.
// [record] chains: what a daemon saved at shutdown, a daemon started from
// it continues bit for bit as if it had not stopped (a bridged gap and the
// LMS baseline in the first part; the cut well past the warm-up).
TEST(Pipeline, SavedChainsContinueBitForBit) {
  auto c = config();
  c.chains = test::scratch_file("saved-chains.toml");
  std::filesystem::remove(c.chains);
  constexpr std::uint64_t cut = 1003, end = 2000;

  Kept whole;
  {
    auto plain = config();
    ScriptedSource source;
    source.frames(0, 500);
    source.gap(500, 10, "drop");
    source.frames(510, end);
    Pipeline pipeline(plain, source, keep_log);
    pipeline.add_sink(std::make_unique<KeepingSink>(whole, "whole"));
    pipeline.start();
    source.run(pipeline, {});
    pipeline.stop();
  }
  Kept first, second;
  {
    ScriptedSource source;
    source.frames(0, 500);
    source.gap(500, 10, "drop");
    source.frames(510, cut);
    Pipeline pipeline(c, source, keep_log);
    pipeline.add_sink(std::make_unique<KeepingSink>(first, "first"));
    pipeline.start();
    source.run(pipeline, {});
    pipeline.stop();  // saves
  }
  ASSERT_TRUE(std::filesystem::exists(c.chains));
  {
    ScriptedSource source;
    source.frames(cut, end);
    Pipeline pipeline(c, source, keep_log);
    pipeline.add_sink(std::make_unique<KeepingSink>(second, "second"));
    pipeline.start();
    source.run(pipeline, {});
    pipeline.stop();
  }
  ASSERT_EQ(whole.cleaned.size(), end - 10);
  ASSERT_EQ(first.cleaned.size() + second.cleaned.size(), whole.cleaned.size());
  for (std::size_t k = 0; k < first.cleaned.size(); ++k) ASSERT_EQ(first.cleaned[k], whole.cleaned[k]) << "frame " << k;
  for (std::size_t k = 0; k < second.cleaned.size(); ++k) {
    ASSERT_EQ(second.cleaned[k], whole.cleaned[first.cleaned.size() + k]) << "frame " << cut + k << " after the restart";
  }
  // The chain had learnt: an untrained one gives other values after the cut.
  Kept fresh;
  {
    ScriptedSource source;
    source.frames(cut, end);
    Pipeline pipeline(config(), source, keep_log);
    pipeline.add_sink(std::make_unique<KeepingSink>(fresh, "fresh"));
    pipeline.start();
    source.run(pipeline, {});
  }
  EXPECT_NE(fresh.cleaned, second.cleaned);
}

// A chains file that does not fit the configuration is an error at start
// naming the key, the file, the channel and what differs.
TEST(Pipeline, SavedChainsThatDoNotFitAreRefused) {
  auto c = config();
  c.chains = test::scratch_file("unfit-chains.toml");
  std::filesystem::remove(c.chains);
  c.positions["record.chains"] = "test.toml:9";
  {
    ScriptedSource source;
    source.frames(0, 100);
    Pipeline pipeline(c, source, keep_log);
    pipeline.start();
    source.run(pipeline, {});
    pipeline.stop();
  }
  ScriptedSource source;
  auto other_taps = c;
  other_taps.channels[0].settings = {};  // set() keeps the first value given
  other_taps.channels[0].settings.set("dnf.taps", std::uint64_t{12}, "the test");
  try {
    Pipeline pipeline(other_taps, source, keep_log);
    ADD_FAILURE() << "a chain of 10 taps continued with 12";
  } catch (const std::runtime_error& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("test.toml:9: record.chains"), std::string::npos) << what;
    EXPECT_NE(what.find("[Cz]"), std::string::npos) << what;
    EXPECT_NE(what.find("taps"), std::string::npos) << what;
  }
  auto renamed = c;
  renamed.channels[0].label = "Pz";
  try {
    Pipeline pipeline(renamed, source, keep_log);
    ADD_FAILURE() << "a chain found for a channel it was not saved for";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("no chain for the channel 'Pz'"), std::string::npos) << e.what();
  }
}

TEST(RecordingSink, RowsNotesAndStoredValues) {
  const auto dir = std::filesystem::temp_directory_path() / ("dnfkit-recording-sink-" + std::to_string(::getpid()));
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  ScriptedSource source;
  source.gap(0, 50, "connect");
  source.frames(50, 550);
  source.gap(550, 20, "drop");
  source.frames(570, 800);
  const auto c = config();
  Pipeline pipeline(c, source, keep_log);
  Kept kept;
  pipeline.add_sink(std::make_unique<RecordingSink>(dir / "rec.bdf", keep_log));
  pipeline.add_sink(std::make_unique<KeepingSink>(kept, "kept"));
  EXPECT_FALSE(pipeline.status().contains("recording"));  // not started
  pipeline.start();
  EXPECT_EQ(pipeline.status()["recording"]["waiting_for_first_sample"], true);
  source.run(pipeline, {});
  EXPECT_EQ(pipeline.status()["recording"]["state"], "recording");
  EXPECT_FALSE(pipeline.status()["recording"].contains("waiting_for_first_sample"));
  pipeline.stop();

  const auto rec = io::read_recording(dir / "rec.bdf");
  // The one digital input is recorded as BDF's Status channel.
  ASSERT_EQ(rec.labels, (std::vector<std::string>{"ch1", "ch2", "Status", "Cz", "Cz_lms"}));
  ASSERT_EQ(rec.samples(), 1000u);  // 800 samples, the last second padded
  for (std::size_t i = 0; i < 50; ++i) {
    for (std::size_t ch = 0; ch < 5; ++ch) ASSERT_EQ(rec.channels[ch][i], 0.0) << "row " << i << " channel " << ch;
  }
  // Every sink got the values the file stores (raw_quantiser), not the
  // source's; the cleaned ones are stored to 24 bits of +-0.1 V.
  std::size_t quantised = 0;
  for (std::size_t k = 0; k < kept.samples.size(); ++k) {
    const auto row = kept.samples[k];
    for (std::size_t ch = 0; ch < 3; ++ch) ASSERT_EQ(rec.channels[ch][row], kept.raw[k][ch]) << "row " << row;
    quantised += kept.raw[k][0] != ScriptedSource::values(row)[0];
    for (std::size_t ch = 0; ch < 2; ++ch) ASSERT_NEAR(rec.channels[3 + ch][row], kept.cleaned[k][ch], 1e-8);
  }
  EXPECT_GT(quantised, kept.samples.size() / 2);
  // The bridged rows hold the last raw samples and the bridge's frames.
  ASSERT_EQ(kept.gaps.size(), 2u);
  const auto& bridged = kept.gaps[1];
  for (std::size_t k = 0; k < 20; ++k) {
    for (std::size_t ch = 0; ch < 3; ++ch) ASSERT_EQ(rec.channels[ch][550 + k], bridged.held_raw[ch]);
    ASSERT_NEAR(rec.channels[3][550 + k], bridged.frames[3 * k], 1e-8);
  }
  std::vector<std::string> gap_notes;
  for (const auto& e : rec.events) {
    if (e.text.starts_with("gap ")) gap_notes.push_back(std::to_string(e.sample) + " " + e.text);
  }
  EXPECT_EQ(gap_notes, (std::vector<std::string>{"0 gap 50 samples (connect), restarted", "550 gap 20 samples (drop), bridged"}));
  std::filesystem::remove_all(dir);
}
