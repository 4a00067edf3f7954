// The live view's model (daemon/sinks/web/view_model.hpp) without a
// network: what the traces, spectra and marks messages carry, byte by byte
// as view.js reads them.

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <numbers>
#include <string>
#include <tuple>
#include <vector>

#include "sinks/web/view_model.hpp"

namespace dnfkit::daemon::web {
namespace {

constexpr double kFs = 1000;     // 10 samples per bucket (kBucketsPerSecond 100)
constexpr std::size_t kDelay = 3;  // the chain's delay: inputs shown 3 samples late

// One channel Cz = DNF(inner; outer) and a trigger, as the pipeline describes it.
StreamDescription one_channel() {
  StreamDescription s;
  s.id = "test";
  s.fs = kFs;
  s.raw = {{"inner", "V", 0}, {"outer", "V", 0}, {"din", "", 0}};
  s.cleaned = {{"Cz", "V", 0}};
  s.cleaned_settings = {{{"output", "dnf"},
                         {"signal", "inner"},
                         {"reference", "outer"},
                         {"filter", {{"delay_samples", kDelay}, {"mains_hz", 50.0}, {"warmup_samples", 7}}}}};
  s.trigger = io::ChannelInfo{"din", "", 0};
  return s;
}

// Reads a message as view.js does.
struct Reader {
  const std::string& bytes;
  std::size_t at = 0;
  template <class T>
  T next() {
    T value;
    EXPECT_LE(at + sizeof(T), bytes.size());
    std::memcpy(&value, bytes.data() + at, sizeof(T));
    at += sizeof(T);
    return value;
  }
};

struct Traces {
  std::uint32_t series = 0, buckets = 0;
  std::vector<std::uint32_t> channels;
  double last_sample = 0;
  std::vector<double> last, firsts;
  std::vector<float> minmax;  // [bucket][series][2]
  [[nodiscard]] float min(std::size_t b, std::size_t s) const { return minmax[(b * series + s) * 2]; }
  [[nodiscard]] float max(std::size_t b, std::size_t s) const { return minmax[(b * series + s) * 2 + 1]; }
};

Traces read_traces(const Message& m) {
  Reader r{*m};
  EXPECT_EQ(r.next<std::uint32_t>(), 1u);
  Traces t;
  t.series = r.next<std::uint32_t>();
  t.buckets = r.next<std::uint32_t>();
  const auto c = r.next<std::uint32_t>();
  for (std::uint32_t k = 0; k < c; ++k) t.channels.push_back(r.next<std::uint32_t>());
  if (c % 2 == 1) {
    EXPECT_EQ(r.next<std::uint32_t>(), 0u);  // padding to 8 bytes
  }
  t.last_sample = r.next<double>();
  for (std::uint32_t k = 0; k < t.series; ++k) t.last.push_back(r.next<double>());
  for (std::uint32_t k = 0; k < t.buckets; ++k) t.firsts.push_back(r.next<double>());
  for (std::uint32_t k = 0; k < 2 * t.buckets * t.series; ++k) t.minmax.push_back(r.next<float>());
  EXPECT_EQ(r.at, m->size()) << "nothing after the buckets";
  return t;
}

// Instant `n` packed: inner, outer, the output and its remover, the trigger.
void feed(ViewModel& model, std::uint64_t n, double inner, double outer, double output, double trigger = 0) {
  const std::vector<double> raw{inner, outer, trigger};
  const std::vector<double> cleaned{output, trigger};
  const std::vector<double> removers{outer / 2};
  std::vector<double> record(model.record_width());
  model.pack(n, raw, cleaned, removers, record);
  model.take(record);
}

TEST(ViewModel, HelloDescribesTheChannelsAndSeries) {
  const ViewModel model(one_channel(), true);
  EXPECT_EQ(model.channels(), 1u);
  EXPECT_EQ(model.label(0), "Cz");
  EXPECT_EQ(model.record_width(), 1u + 4u + 1u);  // counter, signal reference output remover, trigger
  const auto hello = nlohmann::json::parse(*model.hello());
  EXPECT_EQ(hello["type"], "hello");
  EXPECT_EQ(hello["bucket_samples"], 10);
  EXPECT_EQ(hello["mains_hz"], 50.0);
  EXPECT_EQ(hello["trigger"], "din");
  EXPECT_EQ(hello["token_required"], true);
  ASSERT_EQ(hello["series"].size(), 4u);
  EXPECT_EQ(hello["series"][1]["kind"], "reference");
  EXPECT_EQ(hello["series"][1]["source"], "outer");
  EXPECT_EQ(hello["channels"][0]["delay_samples"], kDelay);
  EXPECT_EQ(hello["channels"][0]["warmup_samples"], 7);
}

TEST(ViewModel, ASpikeStaysInItsBucketWithTheInputsLinedUpWithTheOutput) {
  ViewModel model(one_channel(), false);
  // A spike at instant 8 in the inner signal and in the output: the output
  // shows it at once (bucket 0..9), the input 3 samples late (bucket 10..19),
  // where the output's own lag puts what the chain made of it.
  for (std::uint64_t n = 0; n < 25; ++n) {
    const double spike = n == 8 ? 5.0 : 0.0;
    feed(model, n, 0.1 * static_cast<double>(n % 2) + spike, -1.0, spike);
  }
  EXPECT_EQ(model.history_size(), 2u);  // 0..9 and 10..19; 20..24 still open
  EXPECT_EQ(model.new_buckets(), 2u);
  const std::vector<bool> shown{true};
  const auto t = read_traces(model.traces(0, shown));
  ASSERT_EQ(t.series, 4u);
  ASSERT_EQ(t.buckets, 2u);
  EXPECT_EQ(t.channels, std::vector<std::uint32_t>{0});
  EXPECT_EQ(t.firsts, (std::vector<double>{0, 10}));
  EXPECT_EQ(t.last_sample, 24.0);
  // Series: 0 signal, 1 reference, 2 output, 3 remover.
  EXPECT_FLOAT_EQ(t.max(0, 2), 5.0F);
  EXPECT_FLOAT_EQ(t.max(1, 2), 0.0F);
  EXPECT_FLOAT_EQ(t.max(0, 0), 0.1F);  // the signal's instants 0..6 shown in 3..9
  EXPECT_FLOAT_EQ(t.max(1, 0), 5.0F);  // instant 8, shown at 11
  EXPECT_FLOAT_EQ(t.min(0, 1), -1.0F);
  EXPECT_FLOAT_EQ(t.max(0, 3), -0.5F);  // the remover, as packed
  // The last values: the signal's is instant 21's (24 - 3), the output's 24's.
  EXPECT_DOUBLE_EQ(t.last[0], 0.1);
  EXPECT_DOUBLE_EQ(t.last[2], 0.0);
  // From bucket 1 on: the newer one only. No channel shown: nothing.
  EXPECT_EQ(read_traces(model.traces(1, shown)).buckets, 1u);
  const auto none = read_traces(model.traces(0, std::vector<bool>{false}));
  EXPECT_EQ(none.series, 0u);
  EXPECT_TRUE(none.channels.empty());
  model.forget_new_buckets();
  EXPECT_EQ(model.new_buckets(), 0u);
}

TEST(ViewModel, TheFirstInputsAreNaNUntilTheDelayLineFills) {
  ViewModel model(one_channel(), false);
  for (std::uint64_t n = 0; n < 11; ++n) feed(model, n, 1.0, 1.0, 1.0);
  const auto t = read_traces(model.traces(0, std::vector<bool>{true}));
  ASSERT_EQ(t.buckets, 1u);
  // Bucket 0..9 still has finite inputs from instant 3 on; a bucket with none would be NaN.
  EXPECT_FLOAT_EQ(t.max(0, 0), 1.0F);
  ViewModel fresh(one_channel(), false);
  for (std::uint64_t n = 8; n < 11; ++n) feed(fresh, n, 1.0, 1.0, 1.0);  // two instants in bucket 0..9
  const auto early = read_traces(fresh.traces(0, std::vector<bool>{true}));
  ASSERT_EQ(early.buckets, 1u);
  EXPECT_TRUE(std::isnan(early.min(0, 0)) && std::isnan(early.max(0, 0))) << "inputs before the delay line fills";
  EXPECT_FLOAT_EQ(early.max(0, 2), 1.0F);  // the output is not delayed
}

TEST(ViewModel, MarksCarryTriggerOnsetsGapsAndNotesWithinTheHistory) {
  ViewModel model(one_channel(), false);
  for (std::uint64_t n = 0; n < 30; ++n) feed(model, n, 0, 0, 0, n >= 12 && n < 15 ? 1.0 : 0.0);
  EXPECT_TRUE(model.take_marks_changed());  // the onset at 12
  EXPECT_FALSE(model.take_marks_changed());
  auto marks = nlohmann::json::parse(*model.marks());
  EXPECT_EQ(marks["triggers"], (std::vector<std::uint64_t>{12}));
  // A restart ends the open bucket (20..29) at once; a bridged gap does not.
  const auto before = model.history_size();
  model.add_gap({.first = 30, .count = 5, .bridged = true, .reason = "drop"});
  EXPECT_EQ(model.history_size(), before);
  model.add_gap({.first = 40, .count = 100, .bridged = false, .reason = "stall"});
  EXPECT_EQ(model.history_size(), before + 1);
  model.add_note(25, "guard: holds back");
  EXPECT_TRUE(model.take_marks_changed());
  marks = nlohmann::json::parse(*model.marks());
  EXPECT_EQ(marks["bridged"], 1);
  EXPECT_EQ(marks["restarts"], 1);
  ASSERT_EQ(marks["gaps"].size(), 2u);
  EXPECT_EQ(marks["gaps"][1]["reason"], "stall");
  EXPECT_EQ(marks["notes"][0]["text"], "guard: holds back");
  // Once the history (10 s) has moved past them, the onset and the gaps go.
  for (std::uint64_t n = 140; n < 140 + 11000; ++n) feed(model, n, 0, 0, 0);
  (void)model.take_marks_changed();
  marks = nlohmann::json::parse(*model.marks());
  EXPECT_TRUE(marks["triggers"].empty());
  EXPECT_TRUE(marks["gaps"].empty());
  EXPECT_EQ(model.history_size(), static_cast<std::size_t>(ViewModel::kHistorySeconds * kFs / 10) + 1);
}

TEST(ViewModel, SpectraPeakAtTheSignalsAndTheOutputsFrequencies) {
  ViewModel model(one_channel(), false);
  // 50 Hz in the inner signal, 12 Hz in the output, 4 s (the spectra's window).
  for (std::uint64_t n = 0; n < 4096; ++n) {
    const double t = static_cast<double>(n) / kFs;
    feed(model, n, std::sin(2 * std::numbers::pi * 50 * t), 0, std::sin(2 * std::numbers::pi * 12 * t));
  }
  ASSERT_TRUE(model.spectra_ready());
  const auto read = [&] {
    const auto m = model.spectra(std::vector<bool>{true});
    Reader r{*m};
    EXPECT_EQ(r.next<std::uint32_t>(), 2u);
    EXPECT_EQ(r.next<std::uint32_t>(), 1u);
    const auto bins = r.next<std::uint32_t>();
    EXPECT_EQ(bins, 513u);  // nperseg = 1024 at 1000 Hz
    (void)r.next<std::uint32_t>();
    EXPECT_EQ(r.next<std::uint32_t>(), 0u);  // channel 0
    (void)r.next<std::uint32_t>();           // padding
    std::vector<float> freq(bins), signal(bins), output(bins);
    for (auto& f : freq) f = r.next<float>();
    for (auto& p : signal) p = r.next<float>();
    for (auto& p : output) p = r.next<float>();
    EXPECT_EQ(r.at, m->size());
    return std::tuple{freq, signal, output};
  };
  // Not wanted by any viewer: not computed (NaN until then).
  for (int g = 0; g < ViewModel::kSpectrumGroups; ++g) model.compute_spectra(g, std::vector<bool>{false});
  EXPECT_TRUE(std::isnan(std::get<1>(read())[51]));
  for (int g = 0; g < ViewModel::kSpectrumGroups; ++g) model.compute_spectra(g, std::vector<bool>{true});
  const auto [freq, signal, output] = read();
  const auto peak = [&](const std::vector<float>& p) {
    return freq[static_cast<std::size_t>(std::max_element(p.begin(), p.end()) - p.begin())];
  };
  // Within a bin (fs / nperseg = 0.98 Hz).
  EXPECT_NEAR(peak(signal), 50.0, 1.0);
  EXPECT_NEAR(peak(output), 12.0, 1.0);
}

TEST(ViewModel, ABridgedInstantHasNoRemover) {
  const ViewModel model(one_channel(), false);
  std::vector<double> record(model.record_width());
  const std::vector<double> raw{1, 2, 0}, cleaned{3, 1};
  model.pack(7, raw, cleaned, {}, record);
  EXPECT_EQ(record[0], 7.0);
  EXPECT_EQ(record[1], 1.0);  // signal
  EXPECT_EQ(record[2], 2.0);  // reference
  EXPECT_EQ(record[3], 3.0);  // output
  EXPECT_TRUE(std::isnan(record[4]));
  EXPECT_EQ(record[5], 1.0);  // the trigger, from the streamed frame
}

}  // namespace
}  // namespace dnfkit::daemon::web
