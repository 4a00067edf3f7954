// The real liblsl's side of the interoperability tests (tests/lsl/interop.py):
// a liblsl inlet or outlet driven from the command line. Built by the
// driver against the liblsl it builds from ../shared/vendor; never part of
// dnfkit. Lines it prints start with "ready", "ok", "fail" or "info".
//
//   partner inlet --by name|type --value V [--name N: of those, this one] --samples N --channels C --rate R
//       [--format double64|float32] [--t0 T] [--runs K: samples of K runs, recovering between]
//   partner outlet --name N --source-id S --channels C --rate R --samples N (0: until killed)
//       [--run K] [--t0 T] [--chunk K: after 1000 single samples, chunks of K] [--pace 0|1]
//       [--table FILE --columns a,b,c: those columns of a tab-separated table with a header, in volts,
//        instead of the test values; --samples at most its rows]
//   partner stall --by name --value V   (opens the stream, then pulls nothing)
//   partner list [--wait S]              (the streams resolve_streams finds)
//   partner markers --by name --value V --count N --rate R --t0 T   (a Markers stream's strings)
//   partner latency --by name --value V --samples N   (push-to-pull latency p50/p99/max)
//   partner record --by name --value V --samples N    (the fullinfo's channels, then each sample:
//       "sample TS V1 V2 ..." in C's %a, exact; for dnfkitd's outlet, checked by the driver)
//   partner strings --by name --value V --count N --seconds S   (a Markers stream: "marker TS TEXT")

#include <lsl_cpp.h>

#include <algorithm>
#include <chrono>
#include <cinttypes>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "interop_values.hpp"

namespace {

using Clock = std::chrono::steady_clock;
using dnfkit::lsl_interop::timestamp;
using dnfkit::lsl_interop::value;

struct Options {
  std::map<std::string, std::string> values;
  std::string get(const std::string& key, const std::string& fallback = "") const {
    const auto found = values.find(key);
    return found == values.end() ? fallback : found->second;
  }
  double number(const std::string& key, double fallback) const {
    const auto found = values.find(key);
    return found == values.end() ? fallback : std::stod(found->second);
  }
};

void say(const std::string& line) {
  std::printf("%s\n", line.c_str());
  std::fflush(stdout);
}

template <class T>
bool same_bits(T a, T b) {
  return std::memcmp(&a, &b, sizeof a) == 0;
}

// By a property; with --name, the stream of that name among those found (on
// a shared loopback other programs' streams may have the property too).
lsl::stream_info resolve(const Options& o) {
  const auto end = Clock::now() + std::chrono::seconds(20);
  do {
    for (const auto& info : lsl::resolve_stream(o.get("by", "name"), o.get("value"), 1, 5.0)) {
      if (o.get("name").empty() || info.name() == o.get("name")) return info;
    }
  } while (Clock::now() < end);
  throw std::runtime_error("no stream with " + o.get("by", "name") + " = " + o.get("value") + " within 20 s");
}

// Checks the fullinfo as a recorder reads it: labels, units, the DNF settings.
void check_fullinfo(lsl::stream_info full, int channels) {
  auto ch = full.desc().child("channels").child("channel");
  for (int k = 0; k < channels; ++k, ch = ch.next_sibling("channel")) {
    const std::string label = ch.child_value("label");
    if (label != "ch" + std::to_string(k + 1)) throw std::runtime_error("channel " + std::to_string(k) + " label '" + label + "'");
    if (std::string(ch.child_value("unit")) != (k < 2 ? "counts" : "microvolts")) throw std::runtime_error("unit of channel " + label);
    if (std::string(ch.child("dnf").child_value("taps")) != "50") throw std::runtime_error("dnf/taps of channel " + label);
  }
  if (std::string(full.desc().child_value("manufacturer")) != "dnfkit") throw std::runtime_error("desc/manufacturer");
}

template <class T>
int pull_checked(lsl::stream_inlet& inlet, const Options& o, int channels) {
  const auto samples = static_cast<std::uint64_t>(o.number("samples", 1000));
  const auto runs = static_cast<std::uint64_t>(o.number("runs", 1));
  const double rate = o.number("rate", 1000);
  const bool check_time = o.values.count("t0") != 0;
  const double t0 = o.number("t0", 0);
  std::vector<T> sample(static_cast<std::size_t>(channels));
  std::uint64_t got = 0, run = 0, next = 0;
  bool started = false;
  while (run < runs) {
    const double ts = inlet.pull_sample(sample, 20.0);
    if (ts == 0.0) throw std::runtime_error("no sample within 20 s after " + std::to_string(got));
    const auto r = static_cast<std::uint64_t>(sample[0]);
    const auto index = static_cast<std::uint64_t>(sample[1]);
    if (!started || r != run) {
      if (started && r != run + 1) throw std::runtime_error("run " + std::to_string(r) + " after run " + std::to_string(run));
      if (started) {
        say("info run " + std::to_string(run) + " ended at index " + std::to_string(next) + "; run " + std::to_string(r) +
            " starts at index " + std::to_string(index));
        run = r;
      } else if (r != 0 || index != 0) {
        throw std::runtime_error("the first sample is run " + std::to_string(r) + " index " + std::to_string(index));
      }
      started = true;
      next = index;
    }
    if (index != next) throw std::runtime_error("index " + std::to_string(index) + ", expected " + std::to_string(next));
    for (int k = 2; k < channels; ++k) {
      const T expected = static_cast<T>(value(r, index, static_cast<std::uint32_t>(k)));
      if (!same_bits(sample[static_cast<std::size_t>(k)], expected)) {
        throw std::runtime_error("channel " + std::to_string(k) + " differs at index " + std::to_string(index));
      }
    }
    if (check_time && !same_bits(ts, timestamp(t0, index, rate))) {
      char text[120];
      std::snprintf(text, sizeof text, "timestamp %.17g at index %" PRIu64 ", expected %.17g", ts, index, timestamp(t0, index, rate));
      throw std::runtime_error(text);
    }
    ++next;
    ++got;
    // The last run: the given count; earlier runs end when the outlet goes.
    if (run + 1 == runs && next >= samples) break;
  }
  say("info pulled " + std::to_string(got) + " samples");
  return 0;
}

int run_inlet(const Options& o) {
  const auto info = resolve(o);
  const int channels = static_cast<int>(o.number("channels", 8));
  const double rate = o.number("rate", 1000);
  if (info.channel_count() != channels || info.nominal_srate() != rate || info.type() != "EEG") {
    throw std::runtime_error("shortinfo: " + std::to_string(info.channel_count()) + " channels at " + std::to_string(info.nominal_srate()) +
                             " Hz, type " + info.type());
  }
  const bool float32 = o.get("format", "double64") == "float32";
  if (info.channel_format() != (float32 ? lsl::cf_float32 : lsl::cf_double64)) throw std::runtime_error("channel format");
  lsl::stream_inlet inlet(info, 360, 0, true);
  const auto full = inlet.info(10.0);
  check_fullinfo(full, channels);
  inlet.open_stream(10.0);
  say("ready uid=" + full.uid() + " host=" + full.hostname());
  double remote = 0, uncertainty = 0;
  const double correction = inlet.time_correction(&remote, &uncertainty, 10.0);
  if (!std::isfinite(correction) || std::abs(correction) > 0.01 || !(uncertainty >= 0) || uncertainty > 0.1) {
    throw std::runtime_error("time_correction " + std::to_string(correction) + " +- " + std::to_string(uncertainty) + " on one host");
  }
  char text[120];
  std::snprintf(text, sizeof text, "info time_correction=%.9f uncertainty=%.9f", correction, uncertainty);
  say(text);
  const int result = float32 ? pull_checked<float>(inlet, o, channels) : pull_checked<double>(inlet, o, channels);
  say("ok");
  return result;
}

// A string stream as LabRecorder records markers: "sample N" every 100
// samples of the data stream, stamped t0 + N / rate.
int run_markers(const Options& o) {
  const auto info = resolve(o);
  if (info.channel_format() != lsl::cf_string || info.type() != "Markers" || info.nominal_srate() != lsl::IRREGULAR_RATE) {
    throw std::runtime_error("not a Markers stream of strings at an irregular rate");
  }
  lsl::stream_inlet inlet(info);
  inlet.open_stream(10.0);
  say("ready");
  const auto count = static_cast<std::uint64_t>(o.number("count", 10));
  const double rate = o.number("rate", 250), t0 = o.number("t0", 0);
  std::vector<std::string> marker(1);
  for (std::uint64_t k = 0; k < count; ++k) {
    const double ts = inlet.pull_sample(marker, 20.0);
    if (ts == 0.0) throw std::runtime_error("no marker within 20 s after " + std::to_string(k));
    const std::uint64_t n = 100 * k;
    if (marker[0] != "sample " + std::to_string(n)) throw std::runtime_error("marker '" + marker[0] + "', expected sample " + std::to_string(n));
    if (!same_bits(ts, timestamp(t0, n, rate))) throw std::runtime_error("marker timestamp of " + marker[0]);
  }
  say("ok");
  return 0;
}

// What liblsl's resolve_streams (LabRecorder's list) finds.
int run_list(const Options& o) {
  for (const auto& info : lsl::resolve_streams(o.number("wait", 2.0))) {
    say("stream name=" + info.name() + " source_id=" + info.source_id() + " channels=" + std::to_string(info.channel_count()));
  }
  say("ok");
  return 0;
}

// Latency: the time from a sample's push (its timestamp, lsl_local_clock()
// at the outlet, this host) to its pull here.
int run_latency(const Options& o) {
  lsl::stream_inlet inlet(resolve(o), 360, 0, true);
  inlet.open_stream(10.0);
  say("ready");
  const auto samples = static_cast<std::size_t>(o.number("samples", 5000));
  std::vector<double> sample(static_cast<std::size_t>(inlet.get_channel_count()));
  std::vector<double> latency;
  latency.reserve(samples);
  while (latency.size() < samples) {
    const double ts = inlet.pull_sample(sample, 20.0);
    if (ts == 0.0) throw std::runtime_error("no sample within 20 s");
    latency.push_back(lsl::local_clock() - ts);
  }
  std::sort(latency.begin(), latency.end());
  char text[160];
  std::snprintf(text, sizeof text, "ok samples=%zu p50_ms=%.3f p99_ms=%.3f max_ms=%.3f", latency.size(),
                latency[latency.size() / 2] * 1e3, latency[latency.size() * 99 / 100] * 1e3, latency.back() * 1e3);
  say(text);
  return 0;
}

// A stream as a recorder sees it, printed for the driver to check: the
// fullinfo's header and channels (label, unit, type, the <dnf> settings),
// the time correction, then every sample with its timestamp, exactly.
int run_record(const Options& o) {
  const auto info = resolve(o);
  lsl::stream_inlet inlet(info, 360, 0, true);
  auto full = inlet.info(10.0);  // desc() is not const in liblsl
  const char* formats[] = {"undefined", "float32", "double64", "string", "int32", "int16", "int8", "int64"};
  const int format = static_cast<int>(full.channel_format());
  char text[400];
  std::snprintf(text, sizeof text, "info name=%s type=%s channels=%d rate=%.17g format=%s source_id=%s manufacturer=%s",
                full.name().c_str(), full.type().c_str(), full.channel_count(), full.nominal_srate(),
                format >= 0 && format < 8 ? formats[format] : "?", full.source_id().c_str(),
                full.desc().child_value("manufacturer"));
  say(text);
  auto ch = full.desc().child("channels").child("channel");
  for (int k = 0; k < full.channel_count(); ++k, ch = ch.next_sibling("channel")) {
    std::string line = "channel index=" + std::to_string(k) + " label=" + ch.child_value("label") +
                       " unit=" + ch.child_value("unit") + " type=" + ch.child_value("type");
    for (auto setting = ch.child("dnf").first_child(); !setting.empty(); setting = setting.next_sibling()) {
      line += std::string(" dnf_") + setting.name() + "=" + setting.child_value();
    }
    say(line);
  }
  inlet.open_stream(10.0);
  say("ready uid=" + full.uid());
  double remote = 0, uncertainty = 0;
  const double correction = inlet.time_correction(&remote, &uncertainty, 10.0);
  std::snprintf(text, sizeof text, "info time_correction=%.9f uncertainty=%.9f", correction, uncertainty);
  say(text);
  if (!std::isfinite(correction) || std::abs(correction) > 0.01 || !(uncertainty >= 0) || uncertainty > 0.1) {
    throw std::runtime_error("time_correction " + std::to_string(correction) + " +- " + std::to_string(uncertainty) + " on one host");
  }
  const auto samples = static_cast<std::uint64_t>(o.number("samples", 1000));
  std::vector<double> sample(static_cast<std::size_t>(full.channel_count()));
  for (std::uint64_t k = 0; k < samples; ++k) {
    const double ts = inlet.pull_sample(sample, 20.0);
    if (ts == 0.0) throw std::runtime_error("no sample within 20 s after " + std::to_string(k));
    std::string line = "sample";
    std::snprintf(text, sizeof text, " %a", ts);
    line += text;
    for (const double v : sample) {
      std::snprintf(text, sizeof text, " %a", v);
      line += text;
    }
    say(line);
  }
  say("ok");
  return 0;
}

// A Markers stream's strings with their timestamps, as they come.
int run_strings(const Options& o) {
  const auto info = resolve(o);
  if (info.channel_format() != lsl::cf_string || info.type() != "Markers" || info.nominal_srate() != lsl::IRREGULAR_RATE ||
      info.channel_count() != 1) {
    throw std::runtime_error("not a Markers stream of one string channel at an irregular rate");
  }
  lsl::stream_inlet inlet(info);
  inlet.open_stream(10.0);
  say("ready source_id=" + info.source_id());
  const auto count = static_cast<std::uint64_t>(o.number("count", 1));
  const auto end = Clock::now() + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(o.number("seconds", 10)));
  std::vector<std::string> marker(1);
  char text[64];
  for (std::uint64_t k = 0; k < count && Clock::now() < end;) {
    const double ts = inlet.pull_sample(marker, 0.2);
    if (ts == 0.0) continue;
    std::snprintf(text, sizeof text, "marker %a ", ts);
    say(text + marker[0]);
    ++k;
  }
  say("ok");
  return 0;
}

int run_stall(const Options& o) {
  lsl::stream_inlet inlet(resolve(o), 360, 0, true);
  inlet.open_stream(10.0);
  say("ready");
  std::this_thread::sleep_for(std::chrono::seconds(600));  // stopped and killed by the driver
  return 0;
}

std::vector<std::string> split(const std::string& text, char by) {
  std::vector<std::string> parts;
  std::stringstream in(text);
  for (std::string part; std::getline(in, part, by);) parts.push_back(part);
  return parts;
}

// The named columns of a tab-separated table with a header line, row by row.
std::vector<std::vector<double>> read_columns(const std::string& file, const std::vector<std::string>& names) {
  std::ifstream in(file);
  std::string line;
  if (!std::getline(in, line)) throw std::runtime_error("cannot read " + file);
  const auto header = split(line, '\t');
  std::vector<std::size_t> index;
  for (const auto& name : names) {
    const auto at = std::find(header.begin(), header.end(), name);
    if (at == header.end()) throw std::runtime_error(file + ": no column " + name);
    index.push_back(static_cast<std::size_t>(at - header.begin()));
  }
  std::vector<std::vector<double>> rows;
  while (std::getline(in, line)) {
    const auto cells = split(line, '\t');
    std::vector<double> row;
    for (const auto i : index) row.push_back(std::strtod(cells.at(i).c_str(), nullptr));
    rows.push_back(std::move(row));
  }
  return rows;
}

int run_outlet(const Options& o) {
  const bool from_table = !o.get("table").empty();
  const auto columns = from_table ? split(o.get("columns"), ',') : std::vector<std::string>{};
  const auto table = from_table ? read_columns(o.get("table"), columns) : std::vector<std::vector<double>>{};
  const int channels = from_table ? static_cast<int>(columns.size()) : static_cast<int>(o.number("channels", 4));
  const double rate = o.number("rate", 500);
  lsl::stream_info info(o.get("name"), "EEG", channels, rate, lsl::cf_double64, o.get("source-id"));
  auto chans = info.desc().append_child("channels");
  for (int k = 0; k < channels; ++k) {
    const auto c = static_cast<std::size_t>(k);
    chans.append_child("channel")
        .append_child_value("label", from_table ? columns[c] : "A" + std::to_string(k + 1))
        .append_child_value("unit", from_table ? "volts" : k < 2 ? "" : "microvolts")
        .append_child_value("type", "EEG");
  }
  lsl::stream_outlet outlet(info);
  say("ready uid=" + outlet.info().uid());
  if (!outlet.wait_for_consumers(30.0)) throw std::runtime_error("no consumer within 30 s");
  auto samples = static_cast<std::uint64_t>(o.number("samples", 1000));
  if (from_table && (samples == 0 || samples > table.size())) samples = table.size();
  const auto run = static_cast<std::uint64_t>(o.number("run", 0));
  const auto chunk = static_cast<std::uint64_t>(o.number("chunk", 0));
  const bool pace = o.number("pace", 1) != 0;
  const bool fixed_t0 = o.values.count("t0") != 0;
  const double t0 = o.number("t0", 0);
  const auto start = Clock::now();
  std::vector<double> buffer;
  for (std::uint64_t i = 0; samples == 0 || i < samples;) {
    const std::uint64_t n = (chunk > 0 && i >= 1000) ? chunk : 1;
    if (pace) std::this_thread::sleep_until(start + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(static_cast<double>(i) / rate)));
    buffer.clear();
    for (std::uint64_t j = 0; j < n; ++j) {
      for (int k = 0; k < channels; ++k) {
        buffer.push_back(from_table ? table[i + j][static_cast<std::size_t>(k)] : value(run, i + j, static_cast<std::uint32_t>(k)));
      }
    }
    // A chunk's timestamp is its last sample's (liblsl's convention).
    const double ts = fixed_t0 ? timestamp(t0, i + n - 1, rate) : lsl::local_clock();
    if (n == 1) {
      outlet.push_sample(buffer.data(), ts);
    } else {
      outlet.push_chunk_multiplexed(buffer.data(), buffer.size(), ts, true);
    }
    i += n;
  }
  say("info pushed " + std::to_string(samples));
  // Until the consumer has it all (liblsl sends from its own thread).
  std::this_thread::sleep_for(std::chrono::seconds(2));
  say("ok pushed " + std::to_string(samples));
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2) {
    std::fprintf(stderr, "usage: %s inlet|outlet|stall --key value ...\n", argv[0]);
    return 2;
  }
  Options o;
  for (int i = 2; i + 1 < argc; i += 2) o.values[argv[i] + 2] = argv[i + 1];
  try {
    const std::string mode = argv[1];
    if (mode == "inlet") return run_inlet(o);
    if (mode == "outlet") return run_outlet(o);
    if (mode == "stall") return run_stall(o);
    if (mode == "list") return run_list(o);
    if (mode == "markers") return run_markers(o);
    if (mode == "latency") return run_latency(o);
    if (mode == "record") return run_record(o);
    if (mode == "strings") return run_strings(o);
    return 2;
  } catch (const std::exception& e) {
    say(std::string("fail ") + e.what());
    return 1;
  }
}
