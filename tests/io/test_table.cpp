#include <gtest/gtest.h>
#include <sys/stat.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <thread>

#include "dnfkit/io/atomic_file.hpp"
#include "dnfkit/io/recording.hpp"
#include "dnfkit/io/table.hpp"
#include "support/reference.hpp"

using namespace dnfkit::io;
namespace fs = std::filesystem;

namespace {

using dnfkit::test::scratch_file;

const auto& write_file = dnfkit::test::write_scratch_file;

// Cz (a 30 uV sine, volts), a trigger (a count of 3 every 50 samples) and
// a third channel, offset + amplitude x a cosine, in `unit`.
Recording three_channels(double fs, std::size_t n, std::string label, std::string unit, double offset, double amplitude,
                         StartTime start) {
  Recording r;
  r.fs = fs;
  r.labels = {"Cz", "trigger", std::move(label)};
  r.units = {"V", "", std::move(unit)};
  r.start = start;
  r.channels.assign(3, std::vector<double>(n, 0.0));
  for (std::size_t i = 0; i < n; ++i) {
    r.channels[0][i] = 30e-6 * std::sin(0.1 * static_cast<double>(i));
    r.channels[1][i] = i % 50 == 0 ? 3.0 : 0.0;
    r.channels[2][i] = offset + amplitude * std::cos(0.2 * static_cast<double>(i));
  }
  return r;
}

}  // namespace

TEST(Table, ReadsAllLineEndingsCommentsAndHeaders) {
  for (const std::string eol : {"\n", "\r\n", "\r"}) {
    const auto p = write_file("t.tsv", "# a comment" + eol + "idx\tinner\touter" + eol + "1\t0.5\t-2e-6" + eol +
                                           "2\t0.25\t3" + eol + "% another" + eol + "3\t1\t+4");  // no final newline
    const auto t = read_table(p);
    ASSERT_EQ(t.rows(), 3u);
    EXPECT_EQ(t.header, (std::vector<std::string>{"idx", "inner", "outer"}));
    EXPECT_EQ(t.columns[2], (std::vector<double>{-2e-6, 3.0, 4.0}));
  }
  const auto csv = read_table(write_file("t.csv", "1,2\n3,4\n"));
  EXPECT_EQ(csv.columns[1], (std::vector<double>{2.0, 4.0}));
  const auto spaces = read_table(write_file("t.txt", "  1   2\n3 4\n"));
  EXPECT_EQ(spaces.columns[0], (std::vector<double>{1.0, 3.0}));
}

// TableReader hands the rows out in blocks of any size: together the rows,
// lines and header of read_table, whatever the line ends; a bad value in a
// later block names its line; the bytes read reach the file's size.
TEST(Table, BlocksOfRowsMakeTheWholeTable) {
  for (const std::string eol : {"\n", "\r\n", "\r"}) {
    std::string text = "# comment" + eol + "a\tb" + eol;
    for (int r = 0; r < 1000; ++r) text += std::to_string(r) + "\t" + std::to_string(r * 0.25) + eol + (r % 97 == 0 ? "% note" + eol : "");
    const auto p = write_file("blocks-of-rows.tsv", text);
    const auto whole = read_table(p);
    for (const std::size_t rows : {1u, 7u, 999u, 1000u, 4096u}) {
      SCOPED_TRACE(eol.size() * 10000 + rows);
      TableReader reader(p);
      Table block, joined;
      joined.columns.resize(2);
      while (const auto n = reader.read(block, rows)) {
        ASSERT_LE(n, rows);
        ASSERT_EQ(block.rows(), n);
        EXPECT_EQ(block.header, whole.header);
        for (std::size_t c = 0; c < 2; ++c) joined.columns[c].insert(joined.columns[c].end(), block.columns[c].begin(), block.columns[c].end());
        joined.lines.insert(joined.lines.end(), block.lines.begin(), block.lines.end());
      }
      EXPECT_EQ(joined.columns, whole.columns);
      EXPECT_EQ(joined.lines, whole.lines);
      EXPECT_EQ(reader.bytes_read(), text.size());
      EXPECT_EQ(reader.file_size(), text.size());
    }
  }
  TableReader late(write_file("late-bad.tsv", "1\t2\n3\t4\n5\tx\n"));
  Table block;
  EXPECT_EQ(late.read(block, 2), 2u);
  try {
    late.read(block, 2);
    ADD_FAILURE() << "a bad value in the second block was read";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("late-bad.tsv:3: column 2: 'x'"), std::string::npos) << e.what();
  }
  TableReader empty(write_file("no-rows.tsv", "a\tb\n"));
  EXPECT_THROW(empty.read(block, 10), std::runtime_error);
}

// The reader works in blocks of 1 MiB: a CRLF split by a block's end, and
// a line longer than a block, read as anywhere else; a bad value far into
// the file still names its line.
TEST(Table, LinesAcrossReadBlocksAreWhole) {
  constexpr std::size_t kBlock = std::size_t{1} << 20;
  for (const std::size_t shift : {0u, 1u, 2u}) {
    std::string text;
    std::size_t rows = 0;
    // Rows "r\t0.5\r\n" until the CR of one row lands at kBlock - 1 - shift.
    while (text.size() + 16 < kBlock) text += std::to_string(rows++) + "\t0.5\r\n";
    const std::string pad(kBlock - 1 - shift - text.size() - 2, '7');
    text += pad + "\t1\r\n";
    ++rows;
    text += std::to_string(rows++) + "\t2\r\n";
    SCOPED_TRACE(shift);
    const auto t = read_table(write_file("blocks.tsv", text));
    ASSERT_EQ(t.rows(), rows);
    EXPECT_EQ(t.columns[1][rows - 2], 1.0);
    EXPECT_EQ(t.columns[1][rows - 1], 2.0);
    EXPECT_EQ(t.lines.back(), rows);
  }
  std::string wide;
  for (int c = 0; c < 200'000; ++c) wide += (c ? "\t" : "") + std::to_string(c);  // ~1.3 MB in one line
  const auto t = read_table(write_file("wide.tsv", wide + "\n" + wide + "\n"));
  ASSERT_EQ(t.columns.size(), 200'000u);
  EXPECT_EQ(t.rows(), 2u);
  EXPECT_EQ(t.columns[199'999][1], 199'999.0);

  std::string late;
  for (int r = 0; r < 200'000; ++r) late += std::to_string(r) + "\t1\n";
  try {
    (void)read_table(write_file("late.tsv", late + "1\tnan?\n"));
    FAIL() << "no exception";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("late.tsv:200001: column 2: 'nan?'"), std::string::npos) << e.what();
  }
}

// CR-only line ends (classic Mac) over several blocks: linear, not a scan
// to the block's end per line (that took minutes for a few MB); and a pipe,
// which has no size and no end to seek to, reads like a file.
TEST(Table, CrOnlyFilesAndPipesRead) {
  std::string mac;
  for (int r = 0; r < 300'000; ++r) mac += std::to_string(r) + "\t0.5\r";
  const auto t = read_table(write_file("mac.tsv", mac));
  ASSERT_EQ(t.rows(), 300'000u);
  EXPECT_EQ(t.columns[0].back(), 299'999.0);

  const auto fifo = scratch_file("table.fifo");
  std::filesystem::remove(fifo);
  ASSERT_EQ(mkfifo(fifo.c_str(), 0600), 0);
  std::thread writer([&] {
    std::ofstream out(fifo);
    out << "a\tb\n1\t2\n3\t4\n";
  });
  const auto piped = read_table(fifo);
  writer.join();
  EXPECT_EQ(piped.header, (std::vector<std::string>{"a", "b"}));
  EXPECT_EQ(piped.columns[1], (std::vector<double>{2.0, 4.0}));
  std::filesystem::remove(fifo);
}

TEST(Table, ErrorsNameFileLineColumnAndText) {
  const auto p = write_file("bad.tsv", "1\t2\n3\tx7\n");
  try {
    (void)read_table(p);
    FAIL() << "no exception";
  } catch (const std::runtime_error& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("bad.tsv:2: column 2: 'x7'"), std::string::npos) << m;
  }
  try {
    (void)read_table(write_file("ragged.tsv", "1\t2\n3\n"));
    FAIL() << "no exception";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("ragged.tsv:2: 1 columns"), std::string::npos) << e.what();
  }
  EXPECT_THROW((void)read_table(write_file("empty.tsv", "# nothing\n")), std::runtime_error);
  EXPECT_THROW((void)read_table(scratch_file("missing.tsv")), std::runtime_error);
}

TEST(AtomicFile, NothingAppearsWithoutCommit) {
  const auto target = scratch_file("atomic.txt");
  fs::remove(target);
  {
    AtomicFile f(target);
    f.stream() << "half";
  }
  EXPECT_FALSE(fs::exists(target));
  for (const auto& e : fs::directory_iterator(target.parent_path())) {
    EXPECT_EQ(e.path().filename().string().find(".atomic.txt.tmp"), std::string::npos) << "left " << e.path();
  }
  {
    AtomicFile f(target);
    f.stream() << "whole";
    f.commit();
  }
  std::ifstream in(target);
  std::string s;
  in >> s;
  EXPECT_EQ(s, "whole");
}

// Every format writes and reads back the same samples: text and WAV (double)
// exactly; EDF and BDF within two steps of their 16/24-bit resolution
// (range / levels; EDFlib's conversion truncates, so more than half a step
// is seen) plus 1e-6 of the range, since the header stores the physical
// range as 8 characters; FLAC within a step of 24 bits at 1 V full scale.
TEST(Recording, RoundTripsThroughEveryFormat) {
  Recording r;
  r.fs = 250.0;
  r.labels = {"inner", "outer"};
  r.channels.assign(2, std::vector<double>(1000));
  for (std::size_t i = 0; i < 1000; ++i) {
    r.channels[0][i] = 20e-6 * std::sin(0.05 * static_cast<double>(i));
    r.channels[1][i] = -5e-6 * std::cos(0.11 * static_cast<double>(i));
  }
  r.events = {{250, "P300"}, {600, "P300"}};
  for (const auto& [name, tolerance] : {std::pair{"r.tsv", 0.0}, std::pair{"r.wav", 0.0}, std::pair{"r.edf", 2 * 40e-6 / 65535 + 40e-12},
                                        std::pair{"r.bdf", 2 * 40e-6 / 16777215 + 40e-12}, std::pair{"r.flac", 1.0 / 8388607}}) {
    SCOPED_TRACE(name);
    const auto p = scratch_file(name);
    write_recording(p, r);
    const auto back = read_recording(p);
    if (file_kind(p) != FileKind::text) {
      EXPECT_EQ(back.fs, 250.0);
    }
    ASSERT_EQ(back.channels.size(), 2u);
    ASSERT_GE(back.samples(), 1000u);  // EDF pads the last record
    for (std::size_t c = 0; c < 2; ++c) {
      for (std::size_t i = 0; i < 1000; ++i) ASSERT_NEAR(back.channels[c][i], r.channels[c][i], tolerance * 1.01 + 1e-300);
    }
    if (file_kind(p) == FileKind::edf) {
      ASSERT_EQ(back.events.size(), 2u);
      EXPECT_EQ(back.events[1].sample, 600u);
      EXPECT_EQ(back.labels[0], "inner");
    }
  }
}

// Issue 35: EDF/BDF keep each channel's unit (volts in uV, a count as it
// is) and the recording's start; an EDF written without a start gets the
// writer's clock, and none of these reach a text table.
TEST(Recording, EdfKeepsUnitsAndTheStartTime) {
  const auto r = three_channels(100.0, 200, "accel", "g", 0.5, 0.25, {2024, 3, 5, 10, 20, 30, 1'234'000});
  for (const char* name : {"u.edf", "u.bdf"}) {
    SCOPED_TRACE(name);
    const auto p = scratch_file(name);
    write_recording(p, r);
    const auto back = read_recording(p);
    EXPECT_EQ(back.units, r.units);
    ASSERT_TRUE(back.start.has_value());
    EXPECT_EQ(*back.start, *r.start);
    // A trigger of 3 and an accelerometer's 0.75 g come back as such, not
    // scaled by 1e6 as volts would be (16 bits over the range: 1e-4 of it).
    EXPECT_NEAR(back.channels[1][50], 3.0, 3.0 / 65535 * 2);
    EXPECT_NEAR(back.channels[2][0], 0.75, 0.5 / 65535 * 2);
    EXPECT_NEAR(back.channels[0][5], r.channels[0][5], 60e-6 / 65535 * 2);
  }
  const auto text = scratch_file("u.tsv");
  write_recording(text, r);
  EXPECT_TRUE(read_recording(text).units.empty());
}

// Issue 38: BrainVision as dnfkit writes it reads back whole: labels (a
// comma in one), units (a count stays a count), the start, the events (a
// BrainVision marker as it was, any other text as a Comment), the samples
// to float32's precision (2^-24 of each value in uV).
TEST(Recording, BrainVisionRoundTrips) {
  auto r = three_channels(500.0, 1000, "EMG, left", "V", 0.0, 1e-3, {2024, 3, 5, 10, 20, 30, 1'234'560});
  r.events = {{100, "Stimulus/S  1"}, {250, "P300"}, {999, "Response/R 16"}};
  const auto p = scratch_file("bv.vhdr");
  write_recording(p, r);
  const auto back = read_recording(p);
  EXPECT_EQ(back.fs, 500.0);
  EXPECT_EQ(back.labels, r.labels);
  EXPECT_EQ(back.units, r.units);
  ASSERT_TRUE(back.start.has_value());
  EXPECT_EQ(*back.start, *r.start);
  ASSERT_EQ(back.events.size(), 3u);
  EXPECT_EQ(back.events[0].sample, 100u);
  EXPECT_EQ(back.events[0].text, "Stimulus/S  1");
  EXPECT_EQ(back.events[1].text, "Comment/P300");
  EXPECT_EQ(back.events[2].text, "Response/R 16");
  ASSERT_EQ(back.samples(), 1000u);
  for (std::size_t c = 0; c < 3; ++c) {
    for (std::size_t i = 0; i < 1000; ++i) {
      ASSERT_NEAR(back.channels[c][i], r.channels[c][i], std::abs(r.channels[c][i]) * 6e-8 + 1e-300) << c << " " << i;
    }
  }
  // The header names its data file: without it, an error naming both.
  auto data = p;
  data.replace_extension(".eeg");
  fs::remove(data);
  try {
    (void)read_recording(p);
    FAIL() << "read without its data file";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("bv.vhdr:6: DataFile = 'bv.eeg': no such file beside the header"), std::string::npos)
        << e.what();
  }
}

// Arbitrary bytes never crash the readers (the sanitizer build checks
// memory safety): they parse or throw std::runtime_error naming the file.
TEST(Table, GarbageInputIsRejectedCleanly) {
  std::uint64_t state = 12345;
  const auto next = [&] {
    state = state * 6364136223846793005ULL + 1442695040888963407ULL;
    return static_cast<char>(state >> 56);
  };
  const std::string alphabet = "0123456789.,-+eE\t \r\n#%naif";
  for (int trial = 0; trial < 300; ++trial) {
    std::string content;
    const int length = trial % 200;
    for (int i = 0; i < length; ++i) {
      const char c = next();
      content += trial % 2 ? c : alphabet[static_cast<unsigned char>(c) % alphabet.size()];
    }
    const auto p = write_file("garbage.tsv", content);
    try {
      const auto t = read_table(p);
      for (const auto& column : t.columns) EXPECT_EQ(column.size(), t.rows());
    } catch (const std::runtime_error& e) {
      EXPECT_NE(std::string(e.what()).find("garbage.tsv"), std::string::npos) << e.what();
    }
  }
}

TEST(Recording, CorruptEdfIsAnErrorNamingTheFile) {
  const auto p = write_file("corrupt.edf", std::string(300, 'x'));
  try {
    (void)read_recording(p);
    FAIL() << "no exception";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("corrupt.edf"), std::string::npos) << e.what();
  }
  EXPECT_THROW((void)read_recording(write_file("corrupt.wav", "RIFF1234WAVEjunk")), std::runtime_error);
}

// A text table's "time" column (as `dnfkit clean` writes it) gives its rate;
// a column whose steps are not uniform says where, and a file without one
// gives none (its rate must be given).
TEST(Recording, TimeColumnGivesTheRate) {
  std::string text = "time\tsignal\treference\n";
  for (int k = 0; k < 1000; ++k) text += std::to_string(k / 250.0) + "\t0.5\t0.25\n";
  const auto r = read_recording(write_file("clean-out.tsv", text));
  EXPECT_EQ(r.fs, 0.0);  // the header's rate: a text table has none
  ASSERT_TRUE(r.time_column_fs);
  EXPECT_NEAR(*r.time_column_fs, 250.0, 1e-6);
  EXPECT_TRUE(r.time_column_problem.empty());

  const auto gap = write_file("gap.tsv", "time\tx\n0\t1\n0.004\t1\n0.008\t1\n0.016\t1\n");
  const auto g = read_recording(gap);
  EXPECT_FALSE(g.time_column_fs);
  EXPECT_EQ(g.time_column_problem, gap.string() +
                                       ":5: the time column is not uniform (step 0.008 s after 0.008 s; the first step is "
                                       "0.004 s), so it gives no sampling rate");
  const auto back = write_file("back.tsv", "time\tx\n1\t1\n0.5\t1\n");
  EXPECT_EQ(read_recording(back).time_column_problem,
            back.string() + ":3: the time column does not increase (1 s, then 0.5 s), so it gives no sampling rate");

  const auto plain = read_recording(write_file("plain.tsv", "sample\tx\n0\t1\n1\t1\n"));
  EXPECT_FALSE(plain.time_column_fs);
  EXPECT_TRUE(plain.time_column_problem.empty());
}
