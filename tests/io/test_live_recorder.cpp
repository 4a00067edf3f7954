// The BDF channel descriptions of raw and cleaned channels, and that each
// fits the header the recorder writes.

#include <gtest/gtest.h>

#include <string>
#include <vector>

#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <csignal>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iterator>

#include "dnfkit/io/live_recorder.hpp"
#include "dnfkit/io/recording_session.hpp"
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

TEST(RecorderChannel, OtherUnitsAreKeptAsIsAndTypedMisc) {
  // The EDF+ type prefix: MNE's read_raw_bdf(infer_types=True) makes them misc channels named accel_x, mag_x.
  EXPECT_TRUE(is_channel(recorder_channel({"accel_x", "m/s^2", 2 * 9.80665}), "MISC accel_x", "m/s^2", 20));
  EXPECT_TRUE(is_channel(recorder_channel({"mag_x", "T", 4800e-6}), "MISC mag_x", "T", 1));
  EXPECT_EQ(recorder_channel({"mag_x", "T", 4800e-6}).transducer, "source channel mag_x");
  EXPECT_EQ(recorder_channel({"ch1", "V", 1}).transducer, "");
}

TEST(RecorderChannel, TheOneDigitalInputIsTheStatusChannel) {
  const std::vector<ChannelInfo> attys{{"ch1", "V", 0.4}, {"din", "", 3}, {"accel_x", "m/s^2", 19.6}};
  const auto recorded = recorder_channels(attys);
  ASSERT_EQ(recorded.size(), 3u);
  EXPECT_EQ(recorded[0].label, "ch1");
  EXPECT_EQ(recorded[1].label, "Status");
  EXPECT_EQ(recorded[1].transducer, "digital input din");
  EXPECT_EQ(recorded[2].label, "MISC accel_x");
  // Two digital inputs, or a name a reader already takes for the trigger: nothing renamed.
  const std::vector<ChannelInfo> two{{"din1", "", 1}, {"din2", "", 1}};
  EXPECT_EQ(recorder_channels(two)[0].label, "din1");
  const std::vector<ChannelInfo> named{{"din", "", 1}, {"TRIGGER", "V", 1}};
  EXPECT_EQ(recorder_channels(named)[0].label, "din");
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

// A record holds whole samples: a whole rate takes 1 s records, 250.5 Hz
// 2 s records of 501 samples, 0.25 Hz 4 s of 1; no record of up to 60 s
// fits 250.123457 Hz.
TEST(RecordLayout, TheShortestRecordOfWholeSamples) {
  EXPECT_EQ(record_layout(250.0).seconds, 1u);
  EXPECT_EQ(record_layout(250.0).samples, 250u);
  EXPECT_EQ(record_layout(250.5).seconds, 2u);
  EXPECT_EQ(record_layout(250.5).samples, 501u);
  EXPECT_EQ(record_layout(0.25).seconds, 4u);
  EXPECT_EQ(record_layout(0.25).samples, 1u);
  EXPECT_EQ(record_layout(2048.0).samples, 2048u);
  EXPECT_THROW((void)record_layout(250.123457), std::invalid_argument);
  EXPECT_THROW((void)record_layout(0.0), std::invalid_argument);
  EXPECT_THROW((void)record_layout(std::nan("")), std::invalid_argument);
  EXPECT_THROW(RecorderConfig({.file = "x.bdf", .fs = 250.123457, .channels = {cleaned_recorder_channel("c")}}).validate(),
               std::invalid_argument);
}

// At 250.5 Hz the live recording and a written EDF read back (EDFlib) at
// 250.5 Hz, every sample in place and the annotations at their times: they
// were rounded to 251 Hz, so that an hour's last sample stood 7 s early.
TEST(LiveRecorder, ARateOfHalfSamplesTakesTwoSecondRecords) {
  const auto file = dnfkit::test::scratch_file("half_rate.bdf");
  std::filesystem::remove(file);
  const double fs = 250.5;
  {
    LiveRecorder recorder({.file = file, .fs = fs, .channels = {cleaned_recorder_channel("c")}});
    for (int i = 0; i < 1002; ++i) {  // two records
      recorder.write(std::vector<double>{1e-6 * (i % 100)});
      if (i == 700) recorder.annotate(700, "mark");
    }
  }
  const auto back = read_recording(file);
  EXPECT_DOUBLE_EQ(back.fs, fs);
  ASSERT_EQ(back.samples(), 1002u);
  // Within half the cleaned channel's 24-bit step (0.2 V over 2^24 - 2 steps: 1.2e-8 V).
  const double half_step = 0.5 * 0.2 / 16777214.0;
  for (std::size_t i = 0; i < back.samples(); ++i) {
    ASSERT_NEAR(back.channels[0][i], 1e-6 * static_cast<double>(i % 100), half_step) << i;
  }
  bool marked = false;
  for (const auto& e : back.events) marked |= e.text == "mark" && e.sample == 700;
  EXPECT_TRUE(marked);
  std::filesystem::remove(file);
  const auto edf = dnfkit::test::scratch_file("half_rate.edf");
  std::filesystem::remove(edf);
  write_recording(edf, back);
  const auto again = read_recording(edf);
  EXPECT_DOUBLE_EQ(again.fs, fs);
  ASSERT_GE(again.samples(), 1002u);  // whole records: the last one padded
  EXPECT_NEAR(again.channels[0][777], back.channels[0][777], 1e-9);
  std::filesystem::remove(edf);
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

// --- Issue 22: a failed write, names that are taken, a crash's leftovers ---

namespace {

// Runs `body` in a child process whose files may grow to `file_limit` bytes
// (RLIMIT_FSIZE, SIGXFSZ ignored: writes past it fail with EFBIG, as on a full
// disk). The child's exit status is the number of failed checks.
int run_with_file_limit(rlim_t file_limit, const std::function<int()>& body) {
  const pid_t child = ::fork();
  if (child == 0) {
    std::signal(SIGXFSZ, SIG_IGN);
    const rlimit limit{file_limit, file_limit};
    if (::setrlimit(RLIMIT_FSIZE, &limit) != 0) std::_Exit(100);
    int failed = 100;
    try {
      failed = body();
    } catch (const std::exception& e) {
      std::fprintf(stderr, "child: unexpected exception: %s\n", e.what());
    }
    std::_Exit(failed);
  }
  int status = 0;
  ::waitpid(child, &status, 0);
  return WIFEXITED(status) ? WEXITSTATUS(status) : 200 + (WIFSIGNALED(status) ? WTERMSIG(status) : 0);
}

int failed_check(bool ok, const char* what) {
  if (!ok) std::fprintf(stderr, "child: check failed: %s\n", what);
  return ok ? 0 : 1;
}

constexpr int kFs = 250;
// One channel of kFs samples plus the annotation signal's 10 fs: 33 fs bytes.
constexpr std::size_t kRecordBytes = 3 * kFs + 3 * 10 * kFs;
constexpr std::size_t kHeaderBytes = 256 * 3;

RecorderConfig one_channel(const std::filesystem::path& file) {
  return {.file = file, .fs = kFs, .channels = {cleaned_recorder_channel("c")}};
}

std::string file_bytes(const std::filesystem::path& p) {
  std::ifstream in(p, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), {}};
}

}  // namespace

// Before: write_record() threw before resetting its fill count, so every later
// write() stored past the record buffer (heap corruption; ASan sees it here).
TEST(LiveRecorder, FailedWriteKeepsTheCompleteRecordsAndTheRecorderValid) {
  const auto file = dnfkit::test::scratch_file("recorder-full.bdf");
  const int failed = run_with_file_limit(kHeaderBytes + 2 * kRecordBytes + 100, [&] {
    int bad = 0;
    LiveRecorder recorder(one_channel(file));
    bool threw = false;
    std::size_t written = 0;
    for (; written < 5 * kFs && !threw; ++written) {
      try {
        recorder.write(std::vector<double>{1e-6 * static_cast<double>(written)});
      } catch (const RecorderFailure& e) {
        threw = true;
        bad += failed_check(std::string(e.what()).find("2 complete records kept") != std::string::npos, "message");
      }
    }
    bad += failed_check(threw && written == 3 * kFs, "the third record fails");
    bad += failed_check(recorder.records() == 2, "two records counted");
    // Closed now: every later write is refused, none stores anything.
    for (int k = 0; k < 3 * kFs; ++k) {
      try {
        recorder.write(std::vector<double>{0.0});
        bad += failed_check(false, "a write after the failure is refused");
      } catch (const std::logic_error&) {
      }
    }
    recorder.close();
    return bad;
  });
  ASSERT_EQ(failed, 0);
  // Cut back to what its header counts, and readable.
  EXPECT_EQ(std::filesystem::file_size(file), kHeaderBytes + 2 * kRecordBytes);
  const auto back = read_recording(file);
  ASSERT_EQ(back.samples(), 2u * kFs);
  // Within one 24-bit step of the +-0.1 V range (1.2e-8 V).
  EXPECT_NEAR(back.channels[0][kFs + 10], 1e-6 * (kFs + 10), 1.2e-8);
}

TEST(LiveRecorder, FailedFirstRecordLeavesNothing) {
  const auto file = dnfkit::test::scratch_file("recorder-full-first.bdf");
  const int failed = run_with_file_limit(kHeaderBytes + 1000, [&] {
    LiveRecorder recorder(one_channel(file));
    try {
      for (int k = 0; k < kFs; ++k) recorder.write(std::vector<double>{0.0});
    } catch (const RecorderFailure&) {
      return 0;
    }
    return 1;
  });
  ASSERT_EQ(failed, 0);
  EXPECT_FALSE(std::filesystem::exists(file));
  EXPECT_FALSE(std::filesystem::exists(file.string() + ".part"));
}

TEST(LiveRecorder, NeverOverwritesAFileOrAPartialOne) {
  const auto file = dnfkit::test::write_scratch_file("recorder-exists.bdf", "an earlier recording");
  EXPECT_THROW(LiveRecorder{one_channel(file)}, RecordingExists);
  EXPECT_EQ(file_bytes(file), "an earlier recording");
  const auto other = dnfkit::test::scratch_file("recorder-part-exists.bdf");
  dnfkit::test::write_scratch_file("recorder-part-exists.bdf.part", "a crash's leftover");
  EXPECT_THROW(LiveRecorder{one_channel(other)}, RecordingExists);
  EXPECT_EQ(file_bytes(other.string() + ".part"), "a crash's leftover");
  // A file that appears under the name while the first second is written
  // is not replaced either: the rename into place refuses.
  const auto racing = dnfkit::test::scratch_file("recorder-race.bdf");
  LiveRecorder recorder(one_channel(racing));
  dnfkit::test::write_scratch_file("recorder-race.bdf", "appeared meanwhile");
  bool refused = false;
  try {
    for (int k = 0; k < kFs; ++k) recorder.write(std::vector<double>{0.0});
  } catch (const RecorderFailure&) {
    refused = true;
  }
  EXPECT_TRUE(refused);
  EXPECT_EQ(file_bytes(racing), "appeared meanwhile");
  // Its own second is kept, as FILE.part.
  const auto partial = inspect_partial_recording(racing.string() + ".part");
  ASSERT_TRUE(partial.has_value());
  EXPECT_EQ(partial->records, 1u);
  EXPECT_TRUE(partial->complete);
}

TEST(RecordingNames, TimeConversionsInTheNameOnly) {
  std::tm t{};
  t.tm_year = 2026 - 1900;
  t.tm_mon = 11;
  t.tm_mday = 19;
  t.tm_hour = 8;
  t.tm_min = 5;
  t.tm_sec = 9;
  t.tm_isdst = -1;
  const std::time_t start = std::mktime(&t);
  EXPECT_EQ(expand_recording_name("/data/s1-%Y%m%d-%H%M%S.bdf", start), "/data/s1-20261219-080509.bdf");
  EXPECT_EQ(expand_recording_name("/data/%F_%j_100%%.bdf", start), "/data/2026-12-19_353_100%.bdf");
  EXPECT_EQ(expand_recording_name("plain.bdf", start), "plain.bdf");
  EXPECT_THROW((void)expand_recording_name("/data/%Y/rec.bdf", start), std::invalid_argument);
  EXPECT_THROW((void)expand_recording_name("rec-%c.bdf", start), std::invalid_argument);
  EXPECT_THROW((void)expand_recording_name("rec-%", start), std::invalid_argument);
  EXPECT_EQ(numbered_recording_name("/d/rec.bdf", 1), "/d/rec.bdf");
  EXPECT_EQ(numbered_recording_name("/d/rec.bdf", 3), "/d/rec-3.bdf");
}

namespace {
RecordingSessionConfig session_config(const std::filesystem::path& file) {
  return {.file = file, .fs = kFs, .channels = {cleaned_recorder_channel("c")}, .first_retry_seconds = 0,
          .max_retry_seconds = 0};
}
}  // namespace

// A restart after a crash: what exists stays as it was; a leftover FILE.part
// with a complete second is made readable under its own name, one with
// none is kept beside; the new recording takes the first free name.
TEST(RecordingSession, TakenNamesAreKeptAndLeftoversFinalisedOrKept) {
  const auto dir = dnfkit::test::scratch_file("session-names");
  std::filesystem::create_directories(dir);
  // rec.bdf: an earlier recording. rec-2.bdf.part: a crash's leftover with
  // one complete record. rec-3.bdf.part: one with only its header.
  // rec-4.bdf: a directory.
  dnfkit::test::write_scratch_file("session-names/rec.bdf", "earlier");
  {
    LiveRecorder one(one_channel(dir / "src.bdf"));
    for (int k = 0; k < kFs; ++k) one.write(std::vector<double>{2e-6});
    one.close();
  }
  std::filesystem::copy_file(dir / "src.bdf", dir / "rec-2.bdf.part");
  const std::string header_only = file_bytes(dir / "src.bdf").substr(0, kHeaderBytes);
  dnfkit::test::write_scratch_file("session-names/rec-3.bdf.part", header_only);
  std::filesystem::create_directory(dir / "rec-4.bdf");
  std::vector<std::string> log;
  {
    RecordingSession session(session_config(dir / "rec.bdf"), [&](const std::string& m) { log.push_back(m); });
    for (int k = 0; k < 2 * kFs; ++k) session.write(std::vector<double>{1e-6});
    EXPECT_EQ(session.status().files, std::vector<std::filesystem::path>{dir / "rec-5.bdf"});
  }
  EXPECT_EQ(file_bytes(dir / "rec.bdf"), "earlier");
  EXPECT_EQ(file_bytes(dir / "rec-2.bdf"), file_bytes(dir / "src.bdf"));
  EXPECT_FALSE(std::filesystem::exists(dir / "rec-2.bdf.part"));
  EXPECT_EQ(file_bytes(dir / "rec-3.bdf.part"), header_only);
  EXPECT_FALSE(std::filesystem::exists(dir / "rec-3.bdf"));
  EXPECT_TRUE(std::filesystem::is_directory(dir / "rec-4.bdf"));
  EXPECT_EQ(read_recording(dir / "rec-5.bdf").samples(), 2u * kFs);
  const auto logged = [&](const std::string& text) {
    return std::any_of(log.begin(), log.end(), [&](const std::string& m) { return m.find(text) != std::string::npos; });
  };
  EXPECT_TRUE(logged("finalised " + (dir / "rec-2.bdf.part").string()));
  EXPECT_TRUE(logged("kept " + (dir / "rec-3.bdf.part").string() + " beside"));
  EXPECT_TRUE(logged("recording to " + (dir / "rec-5.bdf").string()));
}

// A full disk stops the recording, not the caller: every file written stays
// readable, each resumed file says where it continues, and every stream
// sample is either in a file or counted as not recorded.
TEST(RecordingSession, WriteFailuresStopAndResumeInNewFiles) {
  const auto dir = dnfkit::test::scratch_file("session-full");
  std::filesystem::create_directories(dir);
  constexpr std::uint64_t kRows = 10 * kFs;
  const int failed = run_with_file_limit(kHeaderBytes + 3 * kRecordBytes + 100, [&] {
    int bad = 0;
    std::vector<std::string> log;
    RecordingSession session(session_config(dir / "rec.bdf"), [&](const std::string& m) { log.push_back(m); });
    for (std::uint64_t k = 0; k < kRows; ++k) session.write(std::vector<double>{1e-6 * static_cast<double>(k % 1000)});
    const auto s = session.status();
    bad += failed_check(s.failures >= 2 && s.files.size() >= 3, "failed and resumed more than once");
    bad += failed_check(s.error.find("File too large") != std::string::npos, "says why");
    bad += failed_check(s.seconds_recorded * kFs + s.samples_not_recorded == kRows, "every sample accounted for");
    bad += failed_check(std::any_of(log.begin(), log.end(),
                                    [](const std::string& m) { return m.starts_with("recording stopped: "); }),
                        "logged");
    session.close();
    return bad;
  });
  ASSERT_EQ(failed, 0);
  // rec.bdf, rec-2.bdf, ...: each holds the 3 s the limit allows (the last
  // one what was left), and each after the first starts with the stream
  // sample it continues at.
  std::uint64_t expected_start = 0;
  unsigned files = 0;
  for (unsigned k = 1; std::filesystem::exists(numbered_recording_name(dir / "rec.bdf", k)); ++k, ++files) {
    const auto back = read_recording(numbered_recording_name(dir / "rec.bdf", k));
    const bool last = !std::filesystem::exists(numbered_recording_name(dir / "rec.bdf", k + 1));
    if (last) {
      EXPECT_LE(back.samples(), 3u * kFs) << "file " << k;
    } else {
      EXPECT_EQ(back.samples(), 3u * kFs) << "file " << k;
    }
    if (k > 1) {
      ASSERT_FALSE(back.events.empty());
      const auto& note = back.events.front().text;
      ASSERT_TRUE(note.starts_with("continues stream sample ")) << note;
      const auto start = std::stoull(note.substr(std::string("continues stream sample ").size()));
      EXPECT_GT(start, expected_start);
      // The first row holds that stream sample's value.
      EXPECT_NEAR(back.channels[0][0], 1e-6 * static_cast<double>(start % 1000), 1.2e-8);
      expected_start = start;
    }
  }
  EXPECT_GE(files, 3u);
}
