#include "dnfkit/dsp/trigger_onsets.hpp"

#include <gtest/gtest.h>

#include <limits>
#include <vector>

namespace {

std::vector<std::size_t> onsets_of(const std::vector<double>& trigger) {
  dnfkit::dsp::TriggerOnsets events;
  std::vector<std::size_t> at;
  for (std::size_t i = 0; i < trigger.size(); ++i) {
    if (events.onset(trigger[i])) at.push_back(i);
  }
  return at;
}

}  // namespace

TEST(TriggerOnsets, APulseIsOneEventAtItsFirstSample) {
  EXPECT_EQ(onsets_of({0, 0, 1, 1, 1, 0, 0, 1, 0}), (std::vector<std::size_t>{2, 7}));
}

TEST(TriggerOnsets, EachNewDigitalCodeIsAnEventAReturnToZeroIsNone) {
  // A DIN going 1 -> 2 -> 3 -> 0 -> 3: four events, the last code remembered.
  dnfkit::dsp::TriggerOnsets events;
  std::vector<std::size_t> at;
  const std::vector<double> din{1, 1, 2, 3, 3, 0, 3};
  for (std::size_t i = 0; i < din.size(); ++i) {
    if (events.onset(din[i])) at.push_back(i);
  }
  EXPECT_EQ(at, (std::vector<std::size_t>{0, 2, 3, 6}));
  EXPECT_EQ(events.code(), 3.0);
}

TEST(TriggerOnsets, NoiseWithinHalfAStepOfALevelIsNoEvent) {
  // An analog 0/1 trigger read from a table: 0.98, 1.03, ... stays code 1.
  EXPECT_EQ(onsets_of({0.02, -0.3, 0.97, 1.03, 1.2, 0.8, 0.1, 0.49}), (std::vector<std::size_t>{2}));
}

TEST(TriggerOnsets, ANonFiniteValueChangesNothing) {
  const double nan = std::numeric_limits<double>::quiet_NaN(), inf = std::numeric_limits<double>::infinity();
  // A bridged gap inside a pulse: still one event; after it, the pulse's end and a new one.
  EXPECT_EQ(onsets_of({0, 1, nan, inf, 1, 0, nan, 1}), (std::vector<std::size_t>{1, 7}));
}
