#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>

#include "dnfkit/datasets/glasgow.hpp"
#include "dnfkit/datasets/simulator.hpp"

using namespace dnfkit::datasets;
namespace fs = std::filesystem;

namespace {
double rms(const std::vector<double>& x, std::size_t from, std::size_t to) {
  double s = 0.0;
  for (std::size_t i = from; i < to; ++i) s += x[i] * x[i];
  return std::sqrt(s / static_cast<double>(to - from));
}
}  // namespace

// The published model: fs 500, inner = noise + signal, ring = noise + 0.4
// signal, noise 5x during 1.5 s every 15 s.
TEST(Simulator, PublishedModel) {
  const auto r = simulate({.model = SimModel::published, .seconds = 40.0, .seed = 2});
  ASSERT_EQ(r.fs, 500.0);
  ASSERT_EQ(r.inner.size(), 20000u);
  for (std::size_t i = 0; i < r.inner.size(); ++i) {
    ASSERT_DOUBLE_EQ(r.inner[i], r.noise[i] + r.clean[i]);
    ASSERT_NEAR(r.outer[i], r.noise[i] + 0.4 * r.clean[i], 1e-18);
  }
  // Burst 15.0-16.5 s against the quiet second before it: amplitude ratio 5
  // (within 25 %: 1.5 s of band-limited noise).
  const double ratio = rms(r.noise, 7500, 8250) / rms(r.noise, 6500, 7250);
  EXPECT_NEAR(ratio, 5.0, 1.25);
  // A band-pass of N(0, 15 uV) white noise keeps about sqrt(70 / 250) of it.
  EXPECT_NEAR(rms(r.noise, 0, 7000), 15e-6 * std::sqrt(70.0 / 250.0), 3e-6);
}

TEST(Simulator, RingModelHasTriggeredEvokedPotentials) {
  const auto r = simulate({.seconds = 120.0, .seed = 3});
  std::vector<std::size_t> events;
  for (std::size_t i = 0; i < r.trigger.size(); ++i) {
    if (r.trigger[i] > 0.5) events.push_back(i);
  }
  ASSERT_GE(events.size(), 8u);  // 7-13 s apart over ~119 s
  for (std::size_t k = 1; k < events.size(); ++k) {
    const double gap = static_cast<double>(events[k] - events[k - 1]) / r.fs;
    EXPECT_GE(gap, 7.0 - 1e-9);
    EXPECT_LE(gap, 13.0 + 1e-9);
  }
  // Averaged, the clean signal shows the ~10 uV peak at 300 ms.
  double peak = 0.0;
  const auto at = static_cast<std::size_t>(0.3 * r.fs);
  for (auto e : events) peak += r.clean[e + at] / static_cast<double>(events.size());
  EXPECT_NEAR(peak, 10e-6, 6e-6);  // background EEG (~20 uV RMS) averaged over ~10 epochs
  EXPECT_THROW(simulate({.fs = 10.0}), std::invalid_argument);
}

TEST(Glasgow, LoadsWhatTheSimulatorWritesInThatLayout) {
  const auto dir = fs::temp_directory_path() / ("dnfkit-glasgow-" + std::to_string(::getpid()));
  fs::create_directories(dir);
  const auto p300 = simulate({.seconds = 20.0, .seed = 4});
  const auto jaw = simulate({.model = SimModel::published, .seconds = 20.0, .seed = 5});
  write_glasgow(dir, "p300", p300);
  write_glasgow(dir, "jawclench", jaw);
  EXPECT_EQ(glasgow_tasks(dir), (std::vector<std::string>{"jawclench", "p300"}));
  const auto a = load_glasgow(dir, "p300");
  EXPECT_EQ(a.fs, 250.0);
  EXPECT_EQ(a.inner, p300.inner);  // shortest round-trip text: exact
  EXPECT_EQ(a.outer, p300.outer);
  EXPECT_EQ(a.trigger, p300.trigger);
  const auto b = load_glasgow(dir, "jawclench");
  EXPECT_EQ(b.fs, 500.0);
  EXPECT_EQ(b.inner, jaw.inner);
  EXPECT_EQ(b.outer, jaw.outer);
  EXPECT_THROW(write_glasgow(dir, "jawclench", p300), std::invalid_argument);  // 250 Hz is not the task rate
  fs::remove_all(dir);
}

#include "dnfkit/datasets/semi_synthetic.hpp"

TEST(SemiSynthetic, AddsTheWaveformAtRandomIntervalsWithATrigger) {
  using namespace dnfkit::datasets;
  const double fs = 250;
  std::vector<double> inner(250 * 120, 1e-6), outer(250 * 120, -2e-6);
  const auto r = add_evoked_potentials(inner, outer, {.fs = fs, .alpha = 0.25, .first_onset = 7.0, .seed = 3});
  ASSERT_GE(r.onsets.size(), 8u);
  EXPECT_GE(r.onsets.front(), static_cast<std::size_t>((7.0 + 7.0) * fs));
  for (std::size_t k = 1; k < r.onsets.size(); ++k) {
    const double gap = static_cast<double>(r.onsets[k] - r.onsets[k - 1]) / fs;
    EXPECT_GE(gap, 7.0 - 1.0 / fs);
    EXPECT_LE(gap, 13.0 + 1.0 / fs);
  }
  EXPECT_LE(r.onsets.back() + static_cast<std::size_t>(fs), inner.size());
  const auto wave = p300_waveform(fs);
  double triggers = 0;
  for (const double t : r.trigger) triggers += t;
  EXPECT_EQ(triggers, static_cast<double>(r.onsets.size()));
  const std::size_t at = r.onsets[2];
  for (std::size_t i = 0; i < wave.size(); ++i) {
    EXPECT_DOUBLE_EQ(r.inner[at + i], 1e-6 + wave[i]);
    EXPECT_DOUBLE_EQ(r.outer[at + i], -2e-6 + 0.25 * wave[i]);
  }
  // The peak: about 10 uV at 300 ms.
  const auto top = std::max_element(wave.begin(), wave.end());
  EXPECT_NEAR(*top, 10e-6, 0.1e-6);
  EXPECT_EQ(top - wave.begin(), 75);
  // Same seed, same recording; another seed, other times.
  EXPECT_EQ(add_evoked_potentials(inner, outer, {.fs = fs, .seed = 3}).onsets,
            add_evoked_potentials(inner, outer, {.fs = fs, .seed = 3}).onsets);
  EXPECT_NE(add_evoked_potentials(inner, outer, {.fs = fs, .seed = 4}).onsets,
            add_evoked_potentials(inner, outer, {.fs = fs, .seed = 3}).onsets);
}
