// The Attys source against the emulator over a pty: the start-up sequence,
// real-time frames, and each fault producing the right counters and gaps.
// These run in real time (a few seconds each).

#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <memory>
#include <mutex>
#include <thread>

#include "dnfkit/io/attys_emulator.hpp"
#include "dnfkit/io/attys_source.hpp"

using namespace dnfkit::io;

namespace {

std::pair<double, double> test_signal(std::uint64_t n) {
  return {1e-3 * std::sin(0.01 * static_cast<double>(n)), -0.5e-3 * std::cos(0.013 * static_cast<double>(n))};
}

struct Collector : SourceListener {
  std::mutex lock;
  std::vector<std::uint64_t> samples;
  std::vector<double> ch1;
  std::vector<SourceGap> gaps;
  void on_frame(const SourceFrame& f) override {
    std::lock_guard g(lock);
    samples.push_back(f.sample);
    ch1.push_back(f.values[0]);
  }
  void on_gap(const SourceGap& g) override {
    std::lock_guard l(lock);
    gaps.push_back(g);
  }
};

struct Run {
  Collector got;
  AttysEmulatorCounters emulated;
  std::uint64_t malformed = 0, lost = 0, reconnects = 0;
};

std::unique_ptr<Run> run_for(double seconds, AttysFaults faults, attys::Rate rate = attys::Rate::hz250) {
  const auto link = std::filesystem::temp_directory_path() / ("dnfkit-attys-" + std::to_string(::getpid()));
  AttysEmulator emulator({.signal = test_signal, .link = link, .faults = faults});
  emulator.open();
  std::jthread device([&](std::stop_token s) { emulator.run(s); });
  AttysSource source({.device = link.string(), .settings = {.rate = rate}});
  auto run = std::make_unique<Run>();
  Run& r = *run;
  {
    std::jthread host([&](std::stop_token s) { source.run(r.got, s); });
    std::this_thread::sleep_for(std::chrono::duration<double>(seconds));
  }
  device.request_stop();
  device.join();
  r.emulated = emulator.counters();
  r.malformed = source.counters().malformed;
  r.lost = source.counters().lost;
  r.reconnects = source.counters().reconnects;
  return run;
}

}  // namespace

TEST(AttysLink, StartsUpAndStreamsTheSignal) {
  const auto run = run_for(1.5, {});
  auto& r = *run;
  ASSERT_GT(r.got.samples.size(), 250u);  // > 1 s at 250 Hz
  EXPECT_TRUE(r.got.gaps.empty());
  EXPECT_EQ(r.malformed, 0u);
  for (std::size_t i = 1; i < r.got.samples.size(); ++i) ASSERT_EQ(r.got.samples[i], r.got.samples[i - 1] + 1);
  // The values are the emulator's signal through the 24-bit codes: the
  // stream began somewhere, so find the offset and compare exactly.
  const double first = r.got.ch1.front();
  std::uint64_t offset = 0;
  while (offset < 100000 && attys::code_to_volts(attys::volts_to_code(test_signal(offset).first, 1), 1) != first) ++offset;
  ASSERT_LT(offset, 100000u);
  for (std::size_t i = 0; i < 50; ++i) {
    EXPECT_EQ(r.got.ch1[i], attys::code_to_volts(attys::volts_to_code(test_signal(offset + i).first, 1), 1));
  }
}

TEST(AttysLink, DroppedLinesBecomeGapsAndBadLinesAreCounted) {
  const auto run = run_for(2.0, {.drop = 0.02, .truncate = 0.02, .lf_only = 0.02, .garbage = 0.02, .seed = 5});
  auto& r = *run;
  ASSERT_GT(r.got.samples.size(), 300u);
  // Dropped lines and lines made unreadable both go missing: each is a gap
  // of one sample found from the timestamp.
  const auto bad = r.emulated.truncated + r.emulated.lf_only + r.emulated.garbage;
  EXPECT_GT(r.emulated.dropped, 0u);
  EXPECT_GT(bad, 0u);
  EXPECT_GE(r.malformed, bad / 2);
  EXPECT_GE(r.lost + 2, r.emulated.dropped);
  EXPECT_FALSE(r.got.gaps.empty());
  // No silent holes: delivered + lost covers the counter range.
  const auto span = r.got.samples.back() - r.got.samples.front() + 1;
  std::uint64_t in_gaps = 0;
  for (const auto& g : r.got.gaps) in_gaps += g.first > r.got.samples.front() ? g.count : 0;
  EXPECT_EQ(r.got.samples.size() + in_gaps, span);
}

TEST(AttysLink, StallAndDisconnectReconnectWithAGap) {
  for (const bool disconnect : {false, true}) {
    AttysFaults f;
    if (disconnect) {
      f.disconnect_at = 1.0;
    } else {
      f.stall_at = 1.0;
      f.stall_seconds = 2.5;
    }
    const auto run = run_for(6.0, f);
  auto& r = *run;
    SCOPED_TRACE(disconnect ? "disconnect" : "stall");
    EXPECT_GE(r.reconnects, 1u);
    ASSERT_FALSE(r.got.gaps.empty());
    std::uint64_t lost = 0;
    for (const auto& g : r.got.gaps) lost += g.count;
    EXPECT_GT(lost, disconnect ? 100u : 500u);  // >= 0.4 s (disconnect) / 2 s (stall) at 250 Hz
    // Streaming resumed after the reconnect.
    EXPECT_GT(r.got.samples.back(), r.got.gaps.back().first + r.got.gaps.back().count);
  }
}

TEST(AttysLink, HighSpeedDropsFoundFromArrivalTiming) {
  const auto run = run_for(3.0, {.stall_at = 1.0, .stall_seconds = 0.6}, attys::Rate::hz500);
  auto& r = *run;
  ASSERT_GT(r.got.samples.size(), 800u);
  EXPECT_EQ(r.reconnects, 0u);  // 0.6 s is below the watchdog
  std::uint64_t lost = 0;
  for (const auto& g : r.got.gaps) lost += g.count;
  EXPECT_GT(lost, 200u);  // about 300 samples stalled at 500 Hz
  EXPECT_LT(lost, 400u);
}

// Issue 12: a stall longer than the timestamp's 256 samples ends in the
// watchdog and counts in full by arrival time; a backlog that arrives late
// (a busy host, within the watchdog) is no loss at all.
TEST(AttysLink, SilencesCountByArrivalTimeAndLateLinesAreNoLoss) {
  {
    const auto run = run_for(4.0, {.stall_at = 1.0, .stall_seconds = 1.5});
    std::uint64_t lost = 0;
    for (const auto& g : run->got.gaps) lost += g.count;
    // 1.5 s at 250 Hz = 375 samples (the 8-bit timestamp alone says 119),
    // plus what the device sent while the host reconnected (1 s pause and
    // start-up): more than the stall, less than stall + 1.3 s.
    EXPECT_GE(lost, 375u - 13u);
    EXPECT_LE(lost, 375u + 325u);
    EXPECT_EQ(run->reconnects, 1u);
    // No silent hole: what came and what was reported lost cover the span.
    std::uint64_t in_gaps = 0;
    for (const auto& g : run->got.gaps) in_gaps += g.first > run->got.samples.front() ? g.count : 0;
    EXPECT_EQ(run->got.samples.size() + in_gaps, run->got.samples.back() - run->got.samples.front() + 1);
  }
  {
    const auto run = run_for(4.0, {.late_at = 1.0, .late_seconds = 0.8});
    EXPECT_TRUE(run->got.gaps.empty()) << run->got.gaps.size() << " gaps, the first of "
                                       << (run->got.gaps.empty() ? 0 : run->got.gaps[0].count);
    for (std::size_t i = 1; i < run->got.samples.size(); ++i) ASSERT_EQ(run->got.samples[i], run->got.samples[i - 1] + 1);
  }
}
