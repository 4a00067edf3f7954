#include "dnfkit/dsp/stamp_clock.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>
#include <stdexcept>

using dnfkit::dsp::StampClock;

namespace {

constexpr double kFs = 250.0;

// Stamps as a link gives them: chunks of 10 frames stamped with their
// arrival, 2-12 ms after the chunk's last sample (USB/Bluetooth latency),
// on a host clock that runs `drift` fast.
double arrival_stamp(std::uint64_t n, std::mt19937& rng, double drift = 0.0) {
  static std::uniform_real_distribution<double> latency(0.002, 0.012);
  const std::uint64_t chunk_end = (n / 10) * 10 + 9;
  return 1000.0 + static_cast<double>(chunk_end) / kFs * (1.0 + drift) + latency(rng);
}

}  // namespace

// Issue 37: one stamp of +1e6 s, +inf or 10 s back is that sample's only:
// replaced by the fitted clock, counted, nothing else moves.
TEST(StampClock, AGlitchAffectsOnlyItsOwnSample) {
  StampClock clock({.fs = kFs});
  std::mt19937 rng(7);
  const std::uint64_t bad[] = {1000, 2000, 3000};
  double last = -std::numeric_limits<double>::infinity();
  double worst = 0;
  for (std::uint64_t n = 0; n < 5000; ++n) {
    double given = arrival_stamp(n, rng);
    const double truth = 1000.0 + static_cast<double>(n) / kFs;
    if (n == bad[0]) given += 1e6;
    if (n == bad[1]) given = std::numeric_limits<double>::infinity();
    if (n == bad[2]) given -= 10.0;
    const auto s = clock.stamp(n, given);
    const bool glitch = n == bad[0] || n == bad[1] || n == bad[2];
    EXPECT_EQ(s.replaced, glitch) << n;
    EXPECT_FALSE(s.reanchored);
    if (glitch) {
      EXPECT_EQ(s.checked, s.fitted);
    }
    // The fitted clock keeps increasing and, once a second of stamps is in,
    // stays within the latency's spread of the line the samples follow
    // (latency mean 7 ms plus up to 9 samples of chunking: 25 ms at most).
    EXPECT_GT(s.fitted, last) << n;
    last = s.fitted;
    if (n > 250) worst = std::max(worst, std::abs(s.fitted - truth));
  }
  EXPECT_EQ(clock.replaced(), 3u);
  EXPECT_EQ(clock.reanchored(), 0u);
  EXPECT_LT(worst, 0.030);
}

// A real step of the source's clock (an amplifier restarted, 10 s back):
// replaced for the stated 2 s, then the line re-anchors once, and from
// there the stamps are the source's again.
TEST(StampClock, AClockStepReanchorsAfterTheStatedTime) {
  StampClock clock({.fs = kFs, .reanchor_s = 2.0});
  std::mt19937 rng(3);
  std::uint64_t replaced_after_step = 0, reanchored_at = 0;
  for (std::uint64_t n = 0; n < 5000; ++n) {
    const double given = arrival_stamp(n, rng) - (n >= 2500 ? 10.0 : 0.0);
    const auto s = clock.stamp(n, given);
    if (n >= 2500 && s.replaced) ++replaced_after_step;
    if (s.reanchored) reanchored_at = n;
    if (n > reanchored_at + 250 && reanchored_at > 0) {
      ASSERT_FALSE(s.replaced) << n;
      ASSERT_NEAR(s.fitted, given, 0.030) << n;
    }
  }
  EXPECT_EQ(clock.reanchored(), 1u);
  EXPECT_EQ(reanchored_at, 2500u + 500u);
  EXPECT_EQ(replaced_after_step, 500u);
}

// A first stamp that is itself off anchors the line there, and the stamps
// that follow, agreeing among themselves, move it after the stated time.
TEST(StampClock, ABadFirstStampIsLeftBehind) {
  StampClock clock({.fs = kFs});
  std::mt19937 rng(5);
  for (std::uint64_t n = 0; n < 2000; ++n) {
    const double given = arrival_stamp(n, rng) + (n == 0 ? 1e6 : 0.0);
    (void)clock.stamp(n, given);
  }
  EXPECT_EQ(clock.reanchored(), 1u);
  EXPECT_NEAR(clock.fitted(2000), 1000.0 + 2000.0 / kFs, 0.030);
}

// A host clock 100 ppm fast over ten minutes: the fit follows the drift
// (lag drift x time constant, 1 ms) and replaces nothing.
TEST(StampClock, FollowsADriftingClock) {
  StampClock clock({.fs = kFs});
  std::mt19937 rng(11);
  constexpr double drift = 1e-4;
  double worst = 0;
  for (std::uint64_t n = 0; n < 150000; ++n) {
    const auto s = clock.stamp(n, arrival_stamp(n, rng, drift));
    const double line = 1000.0 + static_cast<double>(n) / kFs * (1.0 + drift) + 0.007 + 4.5 / kFs;
    if (n > 2500) worst = std::max(worst, std::abs(s.fitted - line));
  }
  EXPECT_EQ(clock.replaced(), 0u);
  // The line's offset: mean latency 7 ms and half a chunk (4.5 samples).
  EXPECT_LT(worst, 0.004);
}

TEST(StampClock, NonFiniteStampsBeforeTheFirstAnchorNothing) {
  StampClock clock({.fs = kFs});
  EXPECT_TRUE(clock.stamp(0, std::nan("")).replaced);
  EXPECT_FALSE(clock.anchored());
  EXPECT_TRUE(std::isnan(clock.fitted(0)));
  EXPECT_FALSE(clock.stamp(1, 5.0).replaced);
  EXPECT_DOUBLE_EQ(clock.fitted(251), 6.0);
  EXPECT_THROW(StampClock({.fs = 0}), std::invalid_argument);
  EXPECT_THROW(StampClock({.fs = kFs, .tolerance_s = 20, .time_constant_s = 10}), std::invalid_argument);
}
