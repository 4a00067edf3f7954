// The source table (daemon/source_types.hpp) through load_config: the types
// named in messages, keys of another type refused, the stream id kept, and a
// replay whose file tells its rate (a header, or the time column that
// `dnfkit clean` writes) opened and checked at that rate.

#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <stdexcept>
#include <string>

#include "config.hpp"
#include "pipeline.hpp"
#include "support/reference.hpp"

using namespace dnfkit;
using namespace dnfkit::daemon;
namespace fs = std::filesystem;

namespace {

// A table as `dnfkit clean` writes it: time = sample / fs first.
fs::path clean_output(const std::string& name, double fs, int samples) {
  std::string text = "time\tsignal\tdnf\tremover\ttrigger\treference\n";
  char line[160];
  for (int k = 0; k < samples; ++k) {
    std::snprintf(line, sizeof line, "%.17g\t%g\t0\t0\t0\t%g\n", k / fs, 1e-5 * (k % 7), 1e-5 * (k % 5));
    text += line;
  }
  return test::write_scratch_file(name, text);
}

const std::string kChannel = "[[channel]]\nlabel = \"Cz\"\nsignal = \"signal\"\nreference = \"reference\"\n";

std::string message_of(const fs::path& config) {
  try {
    (void)load_config(config);
  } catch (const std::exception& e) {
    return e.what();
  }
  return "";
}

void no_log(const std::string&) {}

}  // namespace

TEST(SourceTable, TypesAreNamedFromTheTable) {
  ASSERT_EQ(source_types().size(), 3u);
  EXPECT_EQ(find_source_type("attys"), source_types()[0]);
  EXPECT_EQ(find_source_type("lsl"), source_types()[2]);
  EXPECT_EQ(find_source_type("usb"), nullptr);
  const auto bad = test::write_scratch_file("bad-type.toml", "[source]\ntype = \"usb\"\n" + kChannel);
  EXPECT_EQ(message_of(bad), bad.string() + ":2: source.type: 'usb': expected \"attys\", \"replay\" or \"lsl\"");
  const auto none = test::write_scratch_file("no-source.toml", kChannel);
  EXPECT_EQ(message_of(none), none.string() + ": source: missing: the [source] table (type = \"attys\", \"replay\" or \"lsl\")");
  const auto data = clean_output("keys.tsv", 250, 10);
  const auto other = test::write_scratch_file("other-key.toml", "[source]\ntype = \"replay\"\nfile = \"keys.tsv\"\nrate = 500\n" + kChannel);
  EXPECT_EQ(message_of(other), other.string() +
                                   ":4: source.rate: a key of the \"attys\" source, not of type = \"replay\" (which takes "
                                   "type, bridge_seconds, file, fs, real_time, loop, stream)");
  const auto unknown = test::write_scratch_file("unknown-key.toml", "[source]\ntype = \"attys\"\ndevice = \"/dev/null\"\nspeed = 1\n" + kChannel);
  EXPECT_EQ(message_of(unknown), unknown.string() +
                                     ":4: source.speed: unknown key (a \"attys\" source takes type, bridge_seconds, device, "
                                     "rate, gain, accel_range)");
  EXPECT_TRUE(fs::exists(data));
}

// The derived stream id hashes what it hashed before the source table
// ("TYPE|DEVICE|FILE|LABEL:SIGNAL-REFERENCE"), so that no stream changes id.
TEST(SourceTable, DerivedStreamIdsAreKept) {
  const auto fnv = [](const std::string& what) {
    std::uint64_t h = 1469598103934665603ULL;
    for (const char ch : what) h = (h ^ static_cast<unsigned char>(ch)) * 1099511628211ULL;
    char id[32];
    std::snprintf(id, sizeof id, "dnfkit-%016llx", static_cast<unsigned long long>(h));
    return std::string(id);
  };
  (void)clean_output("id.tsv", 250, 10);
  const auto replay = load_config(test::write_scratch_file("id-replay.toml", "[source]\ntype = \"replay\"\nfile = \"id.tsv\"\n" + kChannel));
  EXPECT_EQ(replay.stream_id, fnv("replay||" + (test::scratch_file("id.tsv")).string() + "|Cz:signal-reference"));
  const auto attys = load_config(test::write_scratch_file("id-attys.toml", "[source]\ntype = \"attys\"\ndevice = \"/dev/rfcomm0\"\n" + kChannel));
  EXPECT_EQ(attys.stream_id, fnv("attys|/dev/rfcomm0||Cz:signal-reference"));
  EXPECT_EQ(attys.source->nominal_fs(), 250.0);
  EXPECT_EQ(attys.source->origin(), "/dev/rfcomm0");
}

// A replay of `dnfkit clean`'s output needs no fs: the time column gives it,
// and the chains are checked at that rate (a 1000 Hz file takes a 200 Hz
// reference high-pass, which the 250 Hz default would refuse).
TEST(SourceTable, ReplayOfACleanOutputTakesItsTimeColumnsRate) {
  (void)clean_output("clean-1k.tsv", 1000, 3000);
  const auto file = test::write_scratch_file("clean-1k.toml", "[source]\ntype = \"replay\"\nfile = \"clean-1k.tsv\"\n" + kChannel +
                                               "[prefilter]\nreference_highpass = 200\n");
  const auto config = load_config(file);
  EXPECT_FALSE(config.source->nominal_fs());
  const auto source = config.source->open(config, true);
  EXPECT_NEAR(source->fs(), 1000.0, 1e-6);
  const Pipeline pipeline(config, *source, no_log);
  EXPECT_NEAR(pipeline.description().fs, 1000.0, 1e-6);

  // Checked at the source's rate: 600 Hz does not fit 1000 Hz.
  const auto high = test::write_scratch_file("clean-1k-high.toml", "[source]\ntype = \"replay\"\nfile = \"clean-1k.tsv\"\n" + kChannel +
                                                    "[prefilter]\nreference_highpass = 600\n");
  const auto high_config = load_config(high);
  const auto high_source = high_config.source->open(high_config, true);
  try {
    const Pipeline refused(high_config, *high_source, no_log);
    ADD_FAILURE() << "a 600 Hz high-pass at 1000 Hz was accepted";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find(high.string() + ":4: channel[0]: at the source's 1000 Hz: "), std::string::npos)
        << e.what();
  }
}

// Issue 35/38: a replayed file's channels keep its units (a BrainVision
// recording with a count and an accelerometer), so that the recording and
// the outlets carry them; its markers come as they were recorded.
TEST(SourceTable, ReplayKeepsTheFilesUnits) {
  io::Recording r;
  r.fs = 250;
  r.labels = {"inner", "outer", "din", "accel_x"};
  r.units = {"V", "V", "", "m/s^2"};
  r.channels.assign(4, std::vector<double>(500, 0.0));
  for (std::size_t i = 0; i < 500; ++i) {
    r.channels[0][i] = 1e-5 * std::sin(0.1 * static_cast<double>(i));
    r.channels[1][i] = 1e-5 * std::cos(0.1 * static_cast<double>(i));
    r.channels[2][i] = i % 100 == 0 ? 1.0 : 0.0;
    r.channels[3][i] = 9.81;
  }
  io::write_recording(test::scratch_file("units.vhdr"), r);
  const auto file = test::write_scratch_file("units.toml", "[source]\ntype = \"replay\"\nfile = \"units.vhdr\"\n" + kChannel);
  const auto config = load_config(file);
  const auto source = config.source->open(config, true);
  ASSERT_EQ(source->channels().size(), 4u);
  EXPECT_EQ(source->channels()[0].unit, "V");
  EXPECT_EQ(source->channels()[2].unit, "");
  EXPECT_EQ(source->channels()[3].unit, "m/s^2");
  EXPECT_EQ(source->fs(), 250.0);
}

TEST(SourceTable, ReplayOfATableWithoutItsRateSaysWhy) {
  test::write_scratch_file("gap.tsv", "time\tsignal\treference\n0\t0\t0\n0.004\t0\t0\n0.012\t0\t0\n");
  const auto gap = test::write_scratch_file("gap.toml", "[source]\ntype = \"replay\"\nfile = \"gap.tsv\"\n" + kChannel);
  const auto config = load_config(gap);
  try {
    (void)config.source->open(config, true);
    ADD_FAILURE() << "a non-uniform time column gave a rate";
  } catch (const std::runtime_error& e) {
    EXPECT_EQ(std::string(e.what()), gap.string() + ": source.fs: " + (test::scratch_file("gap.tsv")).string() +
                                         ":4: the time column is not uniform (step 0.008 s after 0.004 s; the first step "
                                         "is 0.004 s), so it gives no sampling rate: set fs");
  }
  // Given, fs wins over the column (as --fs does for the analysis commands).
  const auto given = load_config(test::write_scratch_file("given.toml", "[source]\ntype = \"replay\"\nfile = \"gap.tsv\"\nfs = 250\n" + kChannel));
  EXPECT_EQ(given.source->open(given, true)->fs(), 250.0);
  test::write_scratch_file("plain.tsv", "1\t0\t0\n2\t0\t0\n");
  const auto plain = test::write_scratch_file("plain.toml", "[source]\ntype = \"replay\"\nfile = \"plain.tsv\"\n" + kChannel);
  const auto plain_config = load_config(plain);
  try {
    (void)plain_config.source->open(plain_config, true);
    ADD_FAILURE() << "a table without rate or time column gave a rate";
  } catch (const std::runtime_error& e) {
    EXPECT_EQ(std::string(e.what()),
              plain.string() + ": source.fs: " + (test::scratch_file("plain.tsv")).string() + " does not give its sampling rate: set fs");
  }
}

namespace {

struct Collected final : io::SourceListener {
  std::vector<std::uint64_t> frames;
  std::vector<io::SourceGap> gaps;
  void on_frame(const io::SourceFrame& f) override { frames.push_back(f.sample); }
  void on_gap(const io::SourceGap& g) override { gaps.push_back(g); }
  void on_status(std::string_view) override {}
};

}  // namespace

// Rows where every channel but the trigger is non-finite are lost samples:
// the replay tells them as one gap each, as a live source would, and counts
// them; a NaN in one channel alone is a sample (the chains guard against it).
TEST(SourceTable, ReplayTellsTheRecordingsGapsAsGaps) {
  std::string text = "signal\treference\ttrigger\n";
  for (int k = 0; k < 100; ++k) {
    const bool lost = (k >= 20 && k < 27) || k == 99;
    const bool one_nan = k == 50;
    text += (lost || one_nan ? std::string("nan") : std::to_string(k)) + "\t" + (lost ? "nan" : "1") + "\t" + (k == 23 ? "1" : "0") + "\n";
  }
  test::write_scratch_file("holes.tsv", text);
  const auto config = load_config(test::write_scratch_file(
      "holes.toml", "[source]\ntype = \"replay\"\nfile = \"holes.tsv\"\nfs = 250\nreal_time = false\n" + kChannel));
  const auto source = config.source->open(config, false);
  Collected got;
  source->run(got, std::stop_token{});
  ASSERT_EQ(got.gaps.size(), 2u);
  EXPECT_EQ(got.gaps[0].first, 20u);
  EXPECT_EQ(got.gaps[0].count, 7u);
  EXPECT_EQ(got.gaps[1].first, 99u);
  EXPECT_EQ(got.gaps[1].count, 1u);
  EXPECT_EQ(got.frames.size(), 92u);
  EXPECT_EQ(got.frames[20], 27u);  // the counter goes on over the gap
  EXPECT_EQ(source->counters().lost.load(), 8u);
  EXPECT_EQ(source->counters().received.load(), 92u);
}

// Issue 35: `[prefilter] mains = 55` passed `dnfkitd --check`; the chain's
// reader refuses it, in the file's sections and a channel's own alike.
TEST(SourceTable, MainsOtherThan50Or60IsRefusedNamingFileAndLine) {
  (void)clean_output("mains.tsv", 250, 10);
  const std::string source = "[source]\ntype = \"replay\"\nfile = \"mains.tsv\"\n";
  const auto file = test::write_scratch_file("mains.toml", source + kChannel + "[prefilter]\nmains = 55\n");
  EXPECT_EQ(message_of(file), file.string() + ":9: prefilter.mains: 55 must be 50, 60 or 0");
  const auto own = test::write_scratch_file("mains-own.toml", source + kChannel + "[channel.prefilter]\nmains = 0.5\n");
  EXPECT_EQ(message_of(own), own.string() + ":9: channel[0].prefilter.mains: 0.5 must be 50, 60 or 0");
  const auto ok = test::write_scratch_file("mains-60.toml", source + kChannel + "[prefilter]\nmains = 60\n");
  EXPECT_EQ(message_of(ok), "");
}

// The sink table (daemon/sink_types.hpp) through load_config: every row's
// table and keys known, its settings read in the table's order, its keys
// checked, and [record] shared with the chains' file.
TEST(SinkTable, EveryRowsTableAndKeysAreTheConfigurations) {
  const auto data = clean_output("sinks.tsv", 250, 10);
  const auto file = test::write_scratch_file("sinks.toml", "[source]\ntype = \"replay\"\nfile = \"" + data.string() + "\"\n" + kChannel);
  const auto c = load_config(file);
  const auto types = sink_types();
  ASSERT_EQ(c.sinks.size(), types.size());
  const auto tables = config_tables();
  const auto keys = config_keys();
  for (std::size_t k = 0; k < types.size(); ++k) {
    EXPECT_EQ(c.sinks[k].type, types[k]);
    EXPECT_EQ(c.sinks[k].settings->summary(), "off") << types[k]->table << ": nothing asked for, nothing on";
    EXPECT_NE(std::find(tables.begin(), tables.end(), types[k]->table), tables.end()) << types[k]->table;
    for (const auto key : types[k]->keys) {
      const auto name = std::string(types[k]->table) + "." + std::string(key);
      EXPECT_TRUE(std::binary_search(keys.begin(), keys.end(), name)) << name;
    }
  }
  // An unknown key of a sink's table names the table, the line and what it takes.
  const auto typo = test::write_scratch_file("sinks-typo.toml", "[source]\ntype = \"replay\"\nfile = \"" + data.string() +
                                                                    "\"\n" + kChannel + "[web]\nenabld = true\n");
  EXPECT_TRUE(message_of(typo).starts_with(typo.string() + ":9: web.enabld: unknown key")) << message_of(typo);
  // An unknown table too.
  const auto table = test::write_scratch_file("sinks-table.toml", "[source]\ntype = \"replay\"\nfile = \"" + data.string() +
                                                                      "\"\n" + kChannel + "[webview]\nenabled = true\n");
  EXPECT_NE(message_of(table).find("webview"), std::string::npos) << message_of(table);
}

TEST(SinkTable, RecordIsSharedByTheChainsFileAndTheRecording) {
  const auto data = clean_output("record.tsv", 250, 10);
  const std::string head = "[source]\ntype = \"replay\"\nfile = \"" + data.string() + "\"\n" + kChannel;
  const auto recording = [](const DaemonConfig& c) {
    for (const auto& s : c.sinks) {
      if (s.type->table == "record") return s.settings->summary();
    }
    return std::string("no row");
  };
  const auto chains = load_config(test::write_scratch_file("record-chains.toml", head + "[record]\nchains = \"c.chains\"\n"));
  EXPECT_EQ(chains.chains, test::scratch_file("c.chains"));
  EXPECT_EQ(recording(chains), "off");
  const auto both = load_config(test::write_scratch_file("record-both.toml", head + "[record]\nfile = \"r.bdf\"\nchains = \"c.chains\"\n"));
  EXPECT_EQ(recording(both), test::scratch_file("r.bdf").string());
  EXPECT_EQ(both.chains, test::scratch_file("c.chains"));
  const auto neither = test::write_scratch_file("record-neither.toml", head + "[record]\n");
  EXPECT_NE(message_of(neither).find("record.file: missing"), std::string::npos) << message_of(neither);
  const auto wrong = test::write_scratch_file("record-wrong.toml", head + "[record]\nfile = \"r.edf\"\n");
  EXPECT_NE(message_of(wrong).find(":9: record.file: must end in .bdf"), std::string::npos) << message_of(wrong);
  // The stream's rate is checked before anything starts (dnfkitd --check
  // and the start alike): 250.5 Hz fits 2 s records, 250.123457 Hz none.
  const auto settings = [&]() -> const SinkSettings& {
    for (const auto& s : both.sinks) {
      if (s.type->table == "record") return *s.settings;
    }
    throw std::logic_error("no record row");
  };
  StreamDescription stream;
  stream.fs = 250.5;
  EXPECT_NO_THROW(settings().check(both, stream));
  stream.fs = 250.123457;
  try {
    settings().check(both, stream);
    ADD_FAILURE() << "250.123457 Hz accepted";
  } catch (const std::runtime_error& e) {
    EXPECT_TRUE(std::string(e.what()).starts_with(test::scratch_file("record-both.toml").string() + ":9: record.file: ")) << e.what();
    EXPECT_NE(std::string(e.what()).find("at 250.123457 Hz no record of 1 to 60 s"), std::string::npos) << e.what();
  }
}
