#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <span>
#include <sstream>
#include <string>

#include "dnfkit/datasets/simulator.hpp"
#include "dnfkit/pipeline/chain.hpp"
#include "dnfkit/pipeline/chain_settings.hpp"
#include "dnfkit/pipeline/channels.hpp"
#include "support/reference.hpp"

using namespace dnfkit;
using namespace dnfkit::pipeline;
namespace fs = std::filesystem;

namespace {

using dnfkit::test::scratch_file;

const auto& write_file = dnfkit::test::write_scratch_file;

ChainSettings read_text(const std::string& text, const std::string& name = "chain.toml") {
  const auto root = toml::parse(text);
  ChainSettings s;
  s.read(root, TomlReader(name));
  return s;
}

std::string error_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const std::exception& e) {
    return e.what();
  }
  return "(no error)";
}

std::string slurp(const fs::path& p) {
  std::ifstream in(p);
  return {std::istreambuf_iterator<char>(in), {}};
}

}  // namespace

// Types are strict, and a problem names the file, the line, the key and
// what was expected: `clean` once took normalise = 3 and enabled = "no".
TEST(ChainSettings, WrongTypesAreErrorsNamingFileLineAndKey) {
  EXPECT_EQ(error_of([] { read_text("[dnf]\ntaps = 20\nnormalise = 3\n"); }),
            "chain.toml:3: dnf.normalise: expected true or false, got the integer 3");
  EXPECT_EQ(error_of([] { read_text("[prefilter]\nenabled = \"no\"\n"); }),
            "chain.toml:2: prefilter.enabled: expected true or false, got the string \"no\"");
  EXPECT_EQ(error_of([] { read_text("[dnf]\ntaps = 0\n"); }),
            "chain.toml:2: dnf.taps: expected a whole number >= 1, got the integer 0");
  EXPECT_EQ(error_of([] { read_text("[dnf]\ntaps = 2.5\n"); }),
            "chain.toml:2: dnf.taps: expected a whole number >= 1, got the number 2.5");
  EXPECT_EQ(error_of([] { read_text("[dnf]\nactivation = \"softmax\"\n"); }),
            "chain.toml:2: dnf.activation: expected one of \"tanh\", \"shifted_logistic\", \"relu\", \"linear\", got the "
            "string \"softmax\"");
  EXPECT_EQ(error_of([] { read_text("[baselines]\nrls = true\n"); }), "chain.toml:2: baselines.rls: unknown key");
  EXPECT_EQ(error_of([] { read_text("dnf = 3\n"); }), "chain.toml:1: dnf: expected a table, got the integer 3");
  // The documented mains frequencies only (issue 35: 55 was taken).
  EXPECT_EQ(error_of([] { read_text("[prefilter]\nmains = 55\n"); }), "chain.toml:2: prefilter.mains: 55 must be 50, 60 or 0");
  EXPECT_EQ(error_of([] { ChainSettings().set("prefilter.mains", 49.5, "mains="); }), "mains=: prefilter.mains: 49.5 must be 50, 60 or 0");
  // An integer is a number: mains = 60 means 60 Hz.
  EXPECT_EQ(read_text("[prefilter]\nmains = 60\n").resolve(250.0).canceller.prefilter.mains, 60.0);
  // A negative whole number is a number, refused by its range, which names
  // where it was given (the range checks live with the settings' structs).
  EXPECT_EQ(read_text("[guard]\nnoisy_db = -3\n").resolve(250.0).canceller.guard.noisy_db, -3.0);
  EXPECT_EQ(error_of([] { (void)read_text("[guard]\ngate_low = -1\n").resolve(250.0); }),
            "chain.toml:2: guard: gate_low -1 Hz must be 0 or positive");
  EXPECT_EQ(error_of([] { (void)read_text("[dnf]\ntaps = 20\n[guard]\nmatched_removal = 1.5\n").resolve(250.0); }),
            "chain.toml:4: guard: matched_removal 1.5 must be between 0 and 1");
  // The line of the setting that makes the error, not of one that is out of range only beside the defaults.
  EXPECT_EQ(error_of([] {
              (void)read_text("[prefilter]\nreference_highpass = 60\n[guard]\ngate_low = 50\nmatched_removal = 2\n").resolve(250.0);
            }),
            "chain.toml:5: guard: matched_removal 2 must be between 0 and 1");
  EXPECT_EQ(error_of([] { (void)read_text("[dnf]\ntaps = -2\n"); }),
            "chain.toml:2: dnf.taps: expected a whole number >= 1, got the integer -2");
  ChainSettings flags;
  EXPECT_THROW(flags.set("dnf.normalise", std::uint64_t{3}, "--x"), std::invalid_argument);
  EXPECT_THROW(flags.set("dnf.nonsense", true, "--x"), std::invalid_argument);
}

// What was given first wins: flags over a channel's tables over the file.
TEST(ChainSettings, EarlierLayersWinAndTheRestAreDefaults) {
  ChainSettings s;
  s.set("dnf.learning_rate", 0.5, "--eta");
  s.read(toml::parse("[dnf]\nlearning_rate = 0.02\nlayers = 4\n"), TomlReader("own.toml"));
  s.read(toml::parse("[dnf]\nlayers = 6\ntaps = 100\n"), TomlReader("file.toml"));
  const auto c = s.resolve(500.0).canceller;
  EXPECT_EQ(c.dnf.learning_rate, 0.5);
  EXPECT_EQ(c.dnf.layers, 4u);
  EXPECT_EQ(c.dnf.taps, 100u);
  EXPECT_EQ(c.dnf.delay(), 50u);
  EXPECT_EQ(c.dnf.power_time_constant, 5000.0);  // the default 10 s at 500 Hz
  // The warm-up follows the given taps (3 fs / 0.5 + taps) ...
  EXPECT_EQ(c.dnf.warmup, 3000u + 100u);
  // ... and the given high-pass; a given warm-up stays as given.
  EXPECT_EQ(read_text("[prefilter]\nsignal_highpass = 1.0\n").resolve(500.0).canceller.dnf.warmup, 1500u + 100u);
  EXPECT_EQ(read_text("[dnf]\nwarmup = 7\ntaps = 10\n").resolve(500.0).canceller.dnf.warmup, 7u);
  EXPECT_EQ(ChainSettings{}.resolve(250.0).canceller, dnf::CancellerConfig::defaults_for(250.0));
}

// The schema covers the whole configuration: a non-default configuration,
// written as TOML and read back, resolves to itself.
TEST(ChainSettings, EveryFieldRoundTripsThroughTheSchema) {
  ChainConfig c{dnf::CancellerConfig::defaults_for(1000.0)};
  auto& k = c.canceller;
  k.dnf.taps = 77;
  k.dnf.layers = 5;
  k.dnf.signal_delay = 12;
  k.dnf.warmup = 999;
  k.dnf.learning_rate = 0.123;
  k.dnf.activation = dnf::Activation::relu;
  k.dnf.output_activation = dnf::Activation::tanh;
  k.dnf.seed = 42;
  k.dnf.normalise = false;
  k.dnf.power_time_constant = 3000.0;
  k.dnf.bias = true;
  k.dnf.input_gain = 3.5;
  k.dnf.divergence_bound = 50.0;
  k.dnf.zero_output_weights = false;
  k.prefilter = {.enabled = true, .order = 4, .signal_highpass = 1.5, .reference_highpass = 30.0, .mains = 60.0,
                 .mains_width = 4.0};
  k.baselines = {{"baselines.lms", false},     {"baselines.nlms", true},
                 {"baselines.laplace", false}, {"baselines.lms_step", 1e-3},
                 {"baselines.nlms_step", 0.2}, {"baselines.regression", true},
                 {"baselines.regression_seconds", 4.0}};
  c.single_precision = true;
  std::ostringstream text;
  text << toml::toml_formatter(chain_table(c));
  EXPECT_EQ(read_text(text.str()).resolve(1000.0), c) << text.str();
}

TEST(ChainSettings, ALoadedChainRefusesSettingsThatDifferFromIt) {
  const auto loaded = read_text("[dnf]\ntaps = 150\n").resolve(250.0);
  ChainSettings same;
  same.set("dnf.taps", std::uint64_t{150}, "--taps");
  EXPECT_NO_THROW(same.check_matches(loaded, "saved.toml"));
  ChainSettings other;
  other.set("dnf.learning_rate", 0.0, "--eta");
  other.read(toml::parse("[dnf]\ntaps = 50\n"), TomlReader("c.toml"));
  const auto message = error_of([&] { other.check_matches(loaded, "saved.toml"); });
  EXPECT_NE(message.find("saved.toml: a loaded chain brings its own settings"), std::string::npos) << message;
  EXPECT_NE(message.find("--eta: dnf.learning_rate = 0, the loaded chain has 0.01"), std::string::npos) << message;
  EXPECT_NE(message.find("c.toml:2: dnf.taps = 50, the loaded chain has 150"), std::string::npos) << message;
}

// Save, load and save again: the same file, so settings and every weight
// survive exactly; a loaded chain is sized by its own settings, so the
// trigger keeps its onsets (it used to be read out of bounds).
TEST(Chain, SavedChainsLoadWholeWithTheirOwnSizes) {
  const auto rec = datasets::simulate({.seconds = 30.0, .seed = 21});
  for (const bool single : {false, true}) {
    auto settings = read_text("[dnf]\ntaps = 150\n");
    settings.set("dnf.float", single, "--float");
    Chain trained(settings.resolve(rec.fs));
    const auto first = trained.run(rec.inner, rec.outer, rec.trigger);
    trained.save(scratch_file("a.toml"));
    auto loaded = Chain::load(scratch_file("a.toml"));
    EXPECT_EQ(loaded.config(), trained.config());
    EXPECT_EQ(loaded.delay(), 75u);
    loaded.save(scratch_file("b.toml"));
    EXPECT_EQ(slurp(scratch_file("a.toml")), slurp(scratch_file("b.toml")));

    const auto again = loaded.run(rec.inner, rec.outer, rec.trigger);
    EXPECT_EQ(again.output.events.size(), first.output.events.size());
    EXPECT_GT(first.output.events.size(), 0u);
    EXPECT_EQ(again.output.labels, first.output.labels);
    // Trained weights make a difference once learning starts.
    const auto& d1 = column(first.output, dnf::dnf_column);
    const auto& d2 = column(again.output, dnf::dnf_column);
    const std::size_t late = d1.size() - 100;
    EXPECT_NE(d1[late], d2[late]);
    // The same file loads to the same chain.
    EXPECT_EQ(column(Chain::load(scratch_file("a.toml")).run(rec.inner, rec.outer, rec.trigger).output, dnf::dnf_column), d2);
  }
}

TEST(Chain, BrokenChainFilesAreRefusedWithTheirName) {
  const auto rec = datasets::simulate({.seconds = 5.0, .seed = 22});
  Chain chain(ChainSettings{}.resolve(rec.fs));
  chain.save(scratch_file("c.toml"));
  std::string text = slurp(scratch_file("c.toml"));
  // The settings no longer fit the saved net.
  auto edited = text;
  edited.replace(edited.find("taps = 50"), 9, "taps = 60");
  const auto bad = write_file("bad.toml", edited);
  auto message = error_of([&] { (void)Chain::load(bad); });
  EXPECT_NE(message.find(bad.string() + ": state: "), std::string::npos) << message;
  // A DNF-only file of an older dnfkit, or anything else.
  const auto old = write_file("old.toml", "[dnf]\ntaps = 50\n");
  message = error_of([&] { (void)Chain::load(old); });
  EXPECT_NE(message.find("chain: missing: not a dnfkit chain file"), std::string::npos) << message;
  const auto garbage = write_file("garbage.toml", "dnfkit-dnf 1\ntaps 50\n");
  message = error_of([&] { (void)Chain::load(garbage); });
  EXPECT_EQ(message.rfind(garbage.string() + ":", 0), 0u) << message;
}

// Output columns follow the schema and the chosen baselines.
TEST(Chain, ColumnsAreTheSchemasForTheComputedOutputs) {
  const auto rec = datasets::simulate({.seconds = 5.0, .seed = 23});
  const auto all = clean(ChainSettings{}.resolve(rec.fs), rec.inner, rec.outer, rec.trigger);
  const std::vector<std::string> expected{"time", "signal", "dnf", "remover", "lms", "nlms", "laplace", "trigger",
                                         "reference"};
  EXPECT_EQ(all.output.labels, expected);
  const auto lean = clean(read_text("[baselines]\nlms = false\nnlms = false\nlaplace = false\n").resolve(rec.fs),
                          rec.inner, rec.outer, rec.trigger);
  EXPECT_EQ(lean.output.labels, (std::vector<std::string>{"time", "signal", "dnf", "remover", "trigger", "reference"}));
  EXPECT_EQ(column(lean.output, dnf::dnf_column), column(all.output, dnf::dnf_column));
  EXPECT_THROW((void)column(lean.output, std::string_view("lms")), std::runtime_error);
}

// A recording run in chunks gives the numbers of one call: every column,
// the time axis and the weight-distance samples (the Python bindings
// stream through this).
TEST(Chain, ChunkedRunsEqualOneRun) {
  auto rec = datasets::simulate({.seconds = 10.0, .seed = 24});
  // Pulses 50 samples long every 0.7 s, so that chunk boundaries fall inside them.
  for (std::size_t i = 0; i < rec.trigger.size(); ++i) rec.trigger[i] = i % 175 < 50 ? 1.0 : 0.0;
  const auto config = ChainSettings{}.resolve(rec.fs);
  const auto whole = clean(config, rec.inner, rec.outer, rec.trigger);
  ASSERT_GT(whole.output.events.size(), 5u);
  std::vector<std::size_t> events;
  Chain chain(config);
  const std::span<const double> s(rec.inner), r(rec.outer), t(rec.trigger);
  std::vector<std::vector<double>> columns(whole.output.channels.size());
  std::vector<double> distance_times;
  std::vector<std::vector<double>> distances(whole.distances.size());
  std::size_t done = 0, size = 1;
  while (done < s.size()) {
    const std::size_t n = std::min(size, s.size() - done);
    const auto part = chain.run(s.subspan(done, n), r.subspan(done, n), t.subspan(done, n));
    for (const auto& e : part.output.events) events.push_back(done + e.sample);
    for (std::size_t c = 0; c < columns.size(); ++c) {
      columns[c].insert(columns[c].end(), part.output.channels[c].begin(), part.output.channels[c].end());
    }
    distance_times.insert(distance_times.end(), part.distance_times.begin(), part.distance_times.end());
    for (std::size_t l = 0; l < distances.size(); ++l) {
      distances[l].insert(distances[l].end(), part.distances[l].begin(), part.distances[l].end());
    }
    done += n;
    size = size * 3 + 1;  // 1, 4, 13, 40, ...: chunks across every boundary
  }
  EXPECT_EQ(chain.samples(), s.size());
  EXPECT_EQ(columns, whole.output.channels);
  EXPECT_EQ(distance_times, whole.distance_times);
  EXPECT_EQ(distances, whole.distances);
  std::vector<std::size_t> whole_events;
  for (const auto& e : whole.output.events) whole_events.push_back(e.sample);
  EXPECT_EQ(events, whole_events);
}

namespace {

double rms(std::span<const double> x) {
  double sum = 0.0;
  for (const double v : x) sum += v * v;
  return std::sqrt(sum / static_cast<double>(x.size()));
}

}  // namespace

// Issue 35: ten NaN samples of an electrode 60 mV off zero. The pre-filters
// restarted from rest against the offset, and the output swung to hundreds
// of times its RMS for seconds. They are bridged now as dnfkitd bridges a
// gap of its link: the output is that of the recording with the last finite
// values held over those rows and the rows marked as a bridged gap.
TEST(Chain, NonFiniteInputIsBridgedAsADaemonGap) {
  auto rec = datasets::simulate({.seconds = 40.0, .seed = 25});
  for (auto& v : rec.inner) v += 0.060;
  for (auto& v : rec.outer) v -= 0.020;
  const std::size_t first = 5000, count = 10;  // at 20 s, after the warm-up
  auto lost = rec.inner, held = rec.inner;
  for (std::size_t i = first; i < first + count; ++i) {
    lost[i] = std::nan("");
    held[i] = held[first - 1];
  }
  const auto config = ChainSettings{}.resolve(rec.fs);
  const auto bridged = clean(config, lost, rec.outer, rec.trigger);
  const LinkGap daemon[] = {{first, count, true}};
  const auto expected = Chain(config).run(held, rec.outer, rec.trigger, {}, daemon);
  EXPECT_EQ(bridged.output.channels, expected.output.channels);
  ASSERT_EQ(bridged.nonfinite_gaps.size(), 1u);
  EXPECT_EQ(bridged.nonfinite_gaps[0].first, first);
  EXPECT_EQ(bridged.nonfinite_gaps[0].count, count);
  EXPECT_TRUE(bridged.nonfinite_gaps[0].bridged);
  EXPECT_EQ(bridged.nonfinite, count);
  EXPECT_TRUE(expected.nonfinite_gaps.empty());
  // The output after the gap stays near its RMS before it.
  const auto& out = column(bridged.output, dnf::dnf_column);
  const std::span<const double> y(out);
  const double before = rms(y.subspan(first - 2500, 2500));
  double peak = 0.0;
  for (std::size_t i = first; i < first + 2500; ++i) peak = std::max(peak, std::abs(out[i]));
  EXPECT_LT(rms(y.subspan(first, 2500)), 2 * before);
  EXPECT_LT(peak, 10 * before);
  // A NaN reference, and every channel of a multi-channel run, the same way.
  auto lost_reference = rec.outer, held_reference = rec.outer;
  for (std::size_t i = first; i < first + count; ++i) {
    lost_reference[i] = std::numeric_limits<double>::infinity();
    held_reference[i] = held_reference[first - 1];
  }
  std::vector<Chain> chains;
  chains.emplace_back(config);
  chains.emplace_back(config);
  const std::vector<ChannelInputs> inputs{{lost, {rec.outer}}, {rec.inner, {lost_reference}}};
  const auto channels = run_channels(chains, inputs, rec.trigger, {}, 2);
  EXPECT_EQ(channels[0].output.channels, expected.output.channels);
  const auto reference_held = Chain(config).run(rec.inner, held_reference, rec.trigger, {}, daemon);
  EXPECT_EQ(channels[1].output.channels, reference_held.output.channels);
  ASSERT_EQ(channels[1].nonfinite_gaps.size(), 1u);
  EXPECT_EQ(channels[1].nonfinite_gaps[0].count, count);
}

// Issue 35: the files name a chain's columns by the signal's label, and the
// analyses find them again in tables of one channel or many.
TEST(OutputLabels, NameTheColumnsByTheSignalAndFindThemAgain) {
  const std::vector<std::string> chain{"time", "signal", "dnf", "remover", "lms", "trigger", "reference"};
  const auto one = dnfkit::pipeline::output_labels(chain, "Cz", "Ring");
  EXPECT_EQ(one, (std::vector<std::string>{"time", "Cz", "Cz_dnf", "Cz_remover", "Cz_lms", "trigger", "Ring"}));
  EXPECT_EQ(dnfkit::pipeline::output_labels(chain, "Cz")[6], "Cz_reference");
  const auto found = dnfkit::pipeline::chain_columns_in(one);
  ASSERT_EQ(found.size(), chain.size());
  for (const auto& c : found) EXPECT_EQ(chain[c.index], c.column) << one[c.index];
  // A table of two channels: each found by its signal, and only by naming it.
  std::vector<std::string> two{"time", "Cz", "Cz_dnf", "Cz_remover", "Cz_reference", "Pz", "Pz_dnf", "Pz_remover",
                               "Pz_reference", "trigger"};
  const auto pz = dnfkit::pipeline::chain_columns_in(two, "Pz");
  const auto index_of = [&](std::string_view column) {
    for (const auto& c : pz) {
      if (c.column == column) return c.index;
    }
    return std::size_t{99};
  };
  EXPECT_EQ(index_of("signal"), 5u);
  EXPECT_EQ(index_of("dnf"), 6u);
  EXPECT_EQ(index_of("reference"), 8u);
  EXPECT_EQ(index_of("trigger"), 9u);
  EXPECT_THROW((void)dnfkit::pipeline::chain_columns_in(two), std::runtime_error);
  EXPECT_THROW((void)dnfkit::pipeline::chain_columns_in(two, "Fz"), std::runtime_error);
  // The chain's own names (dnfkitd's recordings, older files) as they are.
  EXPECT_EQ(dnfkit::pipeline::chain_columns_in(chain).size(), chain.size());
}
