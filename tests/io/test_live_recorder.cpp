// The BDF channel descriptions of raw and cleaned channels, and that each
// fits the header the recorder writes.

#include <gtest/gtest.h>

#include <string>
#include <vector>

#include <cmath>
#include <filesystem>

#include "dnfkit/io/live_recorder.hpp"
#include "dnfkit/io/recording.hpp"
#include "support/reference.hpp"

using namespace dnfkit::io;

namespace {

// The channel is `label` in `unit`, with physical bounds -bound .. bound.
::testing::AssertionResult is_channel(const RecorderChannel& got, const std::string& label, const std::string& unit,
                                      double bound) {
  if (got.label == label && got.unit == unit && got.physical_min == -bound && got.physical_max == bound) {
    return ::testing::AssertionSuccess();
  }
  return ::testing::AssertionFailure() << "got " << got.label << " in '" << got.unit << "' " << got.physical_min
                                       << " .. " << got.physical_max << ", expected " << label << " in '" << unit
                                       << "' +-" << bound;
}

}  // namespace

TEST(RecorderChannel, VoltsInTheFinestUnitWhoseBoundHasSevenDigits) {
  // Full scale plus 0.01 %, rounded up: 0.4 V (an Attys at gain 6) is 403374 uV.
  EXPECT_TRUE(is_channel(recorder_channel({"ch1", "V", 2.42 / 6}), "ch1", "uV", 403374));
  EXPECT_TRUE(is_channel(recorder_channel({"a", "V", 0.123456789}), "a", "uV", 123470));
  EXPECT_TRUE(is_channel(recorder_channel({"b", "V", 9.998}), "b", "uV", 9999000));     // 9999000 uV: still 7 digits
  EXPECT_TRUE(is_channel(recorder_channel({"c", "V", 9.9999}), "c", "mV", 10001));      // 10000900 uV would be 8
  EXPECT_TRUE(is_channel(recorder_channel({"d", "V", 12345.6789}), "d", "V", 12347));  // 12346914 mV would be 8
}

TEST(RecorderChannel, UnknownFullScaleIsOneVolt) {
  EXPECT_TRUE(is_channel(recorder_channel({"ch", "V", 0}), "ch", "uV", 1000100));
}

TEST(RecorderChannel, OtherUnitsAreKeptAsIs) {
  EXPECT_TRUE(is_channel(recorder_channel({"accel_x", "m/s^2", 2 * 9.80665}), "accel_x", "m/s^2", 20));
  EXPECT_TRUE(is_channel(recorder_channel({"mag_x", "T", 4800e-6}), "mag_x", "T", 1));
}

TEST(RecorderChannel, DigitalInputsRecordTheDigitalValues) {
  const auto din = recorder_channel({"din", "", 3});
  EXPECT_EQ(din.label, "din");
  EXPECT_EQ(din.unit, "");
  EXPECT_EQ(din.physical_min, -8388607);
  EXPECT_EQ(din.physical_max, 8388607);
}

TEST(RecorderChannel, CleanedChannelsAreMicrovoltsWithinATenthOfAVolt) {
  EXPECT_TRUE(is_channel(cleaned_recorder_channel("clean1"), "clean1", "uV", 100000));
}

TEST(RecorderChannel, EveryKindFitsTheRecordersHeaderAndKeepsIntegersExact) {
  const auto file = dnfkit::test::scratch_file("recorder-channel.bdf");
  {
    LiveRecorder recorder({.file = file,
                           .channels = {recorder_channel({"ch1", "V", 9.998}), recorder_channel({"ch2", "V", 12345.6789}),
                                        recorder_channel({"din", "", 3}), recorder_channel({"accel_x", "m/s^2", 19.6}),
                                        cleaned_recorder_channel("clean")}});
    EXPECT_EQ(recorder.quantise(2, 3.0), 3.0);  // a digital value comes back exactly
    // 0 V is a digital step of every channel: it was 0.144 uV off on ch1.
    // What remains is EDFlib's own arithmetic (offset = pmax / bitvalue -
    // dmax), a rounding residue of about 1e-16 of the range, which
    // quantise() reproduces so that the live chain sees what readers see.
    const double full_scale[] = {10.0, 12346.0, 3.0, 19.6, 0.1};
    for (std::size_t c : {0u, 1u, 3u, 4u}) {
      EXPECT_LT(std::abs(recorder.quantise(c, 0.0)), 1e-12 * full_scale[c]) << "channel " << c;
    }
    recorder.close();
  }
}

// Issue 12: no file without data, and the last record's padding annotated.
TEST(LiveRecorder, NothingRecordedLeavesNoFile) {
  const auto file = dnfkit::test::scratch_file("recorder-empty.bdf");
  auto partial = file;
  partial += ".part";
  {
    LiveRecorder recorder({.file = file, .fs = 250, .channels = {cleaned_recorder_channel("c")}});
    for (int i = 0; i < 100; ++i) recorder.write(std::vector<double>{1e-6});
    // Not a second yet: only the partial file exists.
    EXPECT_FALSE(std::filesystem::exists(file));
    EXPECT_TRUE(std::filesystem::exists(partial));
  }
  // Closed with 0.4 s: padded into one record, annotated, and in place.
  EXPECT_TRUE(std::filesystem::exists(file));
  EXPECT_FALSE(std::filesystem::exists(partial));
  const auto back = read_recording(file);
  ASSERT_EQ(back.samples(), 250u);
  bool padded = false;
  for (const auto& e : back.events) padded |= e.sample == 100 && e.text.starts_with("no data");
  EXPECT_TRUE(padded);
  std::filesystem::remove(file);
  {
    LiveRecorder recorder({.file = file, .fs = 250, .channels = {cleaned_recorder_channel("c")}});
  }
  EXPECT_FALSE(std::filesystem::exists(file));
  EXPECT_FALSE(std::filesystem::exists(partial));
}

TEST(LiveRecorder, GapNotesRoundTrip) {
  const auto bridged = parse_gap_annotation(gap_annotation(7, "samples lost on the link", true));
  ASSERT_TRUE(bridged.has_value());
  EXPECT_EQ(bridged->count, 7u);
  EXPECT_TRUE(bridged->bridged);
  const auto restarted = parse_gap_annotation(gap_annotation(1000, "reconnected", false));
  ASSERT_TRUE(restarted.has_value());
  EXPECT_EQ(restarted->count, 1000u);
  EXPECT_FALSE(restarted->bridged);
  EXPECT_FALSE(parse_gap_annotation("trigger").has_value());
  EXPECT_FALSE(parse_gap_annotation("gap x samples").has_value());
}

// The worst link loses every other sample: fs / 2 gap notes a second must
// all reach the file (400 annotation samples a record held about 20).
TEST(LiveRecorder, KeepsEveryGapNoteOfTheWorstLink) {
  const auto file = dnfkit::test::scratch_file("recorder-notes.bdf");
  {
    LiveRecorder recorder({.file = file, .fs = 250, .channels = {cleaned_recorder_channel("c")}});
    for (std::uint64_t i = 0; i < 750; ++i) {
      if (i % 2 == 1) recorder.annotate(i, gap_annotation(1, "samples lost on the link", true));
      recorder.write(std::vector<double>{0.0});
    }
  }
  const auto back = read_recording(file);
  std::size_t notes = 0;
  for (const auto& e : back.events) notes += parse_gap_annotation(e.text).has_value();
  EXPECT_EQ(notes, 375u);
  std::filesystem::remove(file);
}
