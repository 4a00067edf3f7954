#include "dnfkit/lsl/inlet_source.hpp"

#include <utility>  // before Boost 1.74 Asio, which uses std::exchange without it
#include <boost/asio.hpp>

#include <algorithm>
#include <array>
#include <bit>
#include <chrono>
#include <deque>
#include <cmath>
#include <cstdio>
#include <memory>
#include <optional>
#include <set>
#include <stdexcept>

#include "dnfkit/lsl/protocol.hpp"
#include "dnfkit/lsl/query.hpp"
#include "asio_support.hpp"
#include "dnfkit/lsl/resolver.hpp"

namespace dnfkit::lsl {

namespace {

using namespace detail;  // the Asio aliases, Clock and seconds() (asio_support.hpp)

std::string number(double v) {
  char text[32];
  std::snprintf(text, sizeof text, "%g", v);
  return text;
}

std::string describe(const lsl::StreamInfo& s) {
  return "'" + s.name + "' (type " + (s.type.empty() ? "none" : s.type) + ", " + std::to_string(s.channel_count) +
         " channels at " + number(s.nominal_srate) + " Hz, " + std::string(lsl::to_string(s.channel_format)) + ", host " +
         s.hostname + ", source_id " + (s.source_id.empty() ? "none" : s.source_id) + ")";
}

// How liblsl's inlets find a lost stream again (inlet_connection.cpp):
// its channel count, name, type, source_id and format; no session, no rate.
std::string recovery_query(const lsl::StreamInfo& s) {
  std::string q = "channel_count='" + std::to_string(s.channel_count) + "'";
  for (const auto& [key, value] : {std::pair{"name", &s.name}, std::pair{"type", &s.type}, std::pair{"source_id", &s.source_id}}) {
    const auto literal = lsl::query_literal(*value);
    if (!value->empty() && !literal.empty()) q += std::string(" and ") + key + "=" + literal;
  }
  return q + " and channel_format='" + std::string(lsl::to_string(s.channel_format)) + "'";
}

constexpr std::size_t kFramingBreaks = 3;
constexpr auto kFramingWindow = std::chrono::seconds(30);

constexpr int kProbesPerWave = 8;
constexpr int kMinimumProbes = 6;  // of 8, as liblsl's TimeUpdateMinProbes
constexpr auto kProbeInterval = std::chrono::milliseconds(10);
constexpr auto kWaveListen = std::chrono::milliseconds(100);  // after the last probe
constexpr auto kWaveInterval = std::chrono::seconds(2);

}  // namespace

void LslInletConfig::validate() const {
  if (query.empty()) throw std::invalid_argument("LSL inlet: no query (for example name='MyAmp' or type='EEG')");
  (void)lsl::Query::parse(query);
  if (!(resolve_timeout_seconds > 0)) throw std::invalid_argument("LSL inlet: resolve_timeout_seconds must be > 0");
  if (!(watchdog_seconds > 0)) throw std::invalid_argument("LSL inlet: watchdog_seconds must be > 0");
  if (!(buffer_seconds > 0)) throw std::invalid_argument("LSL inlet: buffer_seconds must be > 0");
  if (!(reconnect_seconds > 0)) throw std::invalid_argument("LSL inlet: reconnect_seconds must be > 0");
}

LslInletSource::LslInletSource(LslInletConfig config) : config_(std::move(config)) {
  config_.validate();
  const LslResolver resolver(config_.lsl);
  const auto found = resolver.resolve(config_.query, config_.resolve_timeout_seconds, 1, 0.3);
  const std::string where = " (scope " + std::string(to_string(config_.lsl.scope)) +
                            (config_.lsl.origin.empty() ? std::string(", liblsl's defaults") : ", from " + config_.lsl.origin) + ")";
  if (found.empty()) {
    throw std::runtime_error("LSL: no stream matches " + config_.query + " within " + number(config_.resolve_timeout_seconds) +
                             " s" + where);
  }
  if (found.size() > 1) {
    std::string list;
    for (const auto& f : found) list += "\n  " + describe(f.info) + " uid " + f.info.uid;
    throw std::runtime_error("LSL: " + std::to_string(found.size()) + " streams match " + config_.query +
                             "; make the query match one (name, type, source_id, hostname):" + list);
  }
  const auto& short_info = found.front().info;
  info_ = fetch_fullinfo(short_info.v4address, short_info.v4data_port, 5.0);
  info_.v4address = short_info.v4address;
  if (info_.channel_format == lsl::ChannelFormat::string) {
    throw std::runtime_error("LSL stream " + describe(info_) + " carries strings (markers), not samples to clean");
  }
  if (!(info_.nominal_srate > 0)) {
    throw std::runtime_error("LSL stream " + describe(info_) +
                             " has an irregular rate (nominal_srate 0): a source needs a fixed sampling rate");
  }
  if (info_.channel_count == 0) throw std::runtime_error("LSL stream " + describe(info_) + " has no channels");
  if (info_.version >= 2.0) throw std::runtime_error("LSL stream " + describe(info_) + ": protocol version " + number(info_.version) + " is not supported");
  if (info_.v4data_port == 0 || info_.v4service_port == 0) {
    throw std::runtime_error("LSL stream " + describe(info_) + " gives no IPv4 data or service port");
  }
  fs_ = info_.nominal_srate;
  const auto labels = info_.channel_labels();
  const auto units = info_.channel_field("unit");
  for (std::uint32_t c = 0; c < info_.channel_count; ++c) {
    std::string label = c < labels.size() && !labels[c].empty() ? labels[c] : "channel" + std::to_string(c + 1);
    const std::string unit = c < units.size() ? units[c] : std::string();
    const double volts = config_.to_volts ? lsl_unit_to_volts(unit) : 0.0;
    channels_.push_back({std::move(label), volts > 0 ? "V" : unit, 0.0});
    scale_.push_back(volts > 0 ? volts : 1.0);
  }
}

// One run(): the connections one after the other, on this thread's io_context.
struct LslInletSource::Session {
  LslInletSource& source;
  io::SourceListener& listener;
  const std::stop_token& stop;
  asio::io_context io;
  tcp::socket data{io};
  udp::socket time{io};
  asio::steady_timer watchdog{io}, time_timer{io};
  lsl::StreamInfo stream;  // the outlet of this connection
  std::optional<lsl::SampleDecoder> decoder;
  std::array<std::uint8_t, 65536> chunk{};
  std::vector<std::uint8_t> leftover;  // read with the response head or the test patterns
  std::array<char, 1024> time_buffer{};
  udp::endpoint time_sender;
  std::vector<double> values;

  std::uint64_t counter = 0;
  bool delivered_any = false;
  Clock::time_point last_arrival{};
  double last_timestamp = 0;
  struct Outage {
    std::string reason;
    bool after_samples = false;
    Clock::time_point last_arrival{};
    double last_timestamp = 0;
  };
  std::optional<Outage> outage;
  std::set<std::string> reported;  // uids and situations already reported

  bool broken = false;
  std::string break_reason;
  // Malformed samples of the last kFramingWindow: kFramingBreaks of them make
  // the framing broken (SourceCounters::broken) until a window passes clean.
  std::deque<Clock::time_point> framing_breaks;
  Clock::time_point last_data{};  // the last sample of this connection (or its start)

  std::uint64_t wave = 0;
  int probes_sent = 0;
  struct Probe {
    double t0, t1, t2, t3;
  };
  std::vector<Probe> replies;
  bool wave_done = false, wave_good = false;

  Session(LslInletSource& s, io::SourceListener& l, const std::stop_token& st) : source(s), listener(l), stop(st), stream(s.info_) {
    values.resize(s.channels_.size());
  }

  void status(const std::string& message) { listener.on_status("LSL: " + message); }

  // Runs handlers until `done` or the deadline; false on timeout or stop.
  bool wait(const std::shared_ptr<bool>& done, Clock::time_point deadline) {
    while (!*done) {
      if (stop.stop_requested()) return false;
      if (Clock::now() >= deadline) return false;
      io.run_one_until(deadline);
      if (io.stopped()) {
        if (stop.stop_requested()) return false;
        io.restart();
      }
    }
    return true;
  }

  void close_connection() {
    boost::system::error_code ignored;
    data.close(ignored);
    time.close(ignored);
    watchdog.cancel();
    time_timer.cancel();
  }

  void pause(double s) {
    const auto done = std::make_shared<bool>(false);
    wait(done, Clock::now() + seconds(s));
  }

  void note_outage(const std::string& reason) {
    if (outage) return;
    outage = Outage{reason, delivered_any, last_arrival, last_timestamp};
    status((delivered_any ? "lost " : "cannot receive ") + describe(stream) + ": " + reason + "; looking for it again (source_id " +
           (stream.source_id.empty() ? "none: by name, type and channels" : stream.source_id) + ")");
  }

  // Finds the stream again; true with `stream` set to the outlet to connect to.
  // A stream with a source_id is asked for by it alone, so that an outlet
  // back under it with another shape (name, type, channels, format), which
  // cannot be the same stream, is named once rather than never found.
  bool recover() {
    const auto by_id = lsl::query_literal(stream.source_id);
    const auto query = stream.source_id.empty() || by_id.empty() ? recovery_query(stream) : "source_id=" + by_id;
    std::vector<LslResolvedStream> found;
    try {
      found = LslResolver(source.config_.lsl).resolve(query, 1.0, 1, 0.2, stop);
    } catch (const std::runtime_error& e) {
      if (reported.insert(std::string("resolver ") + e.what()).second) status(e.what());
      pause(source.config_.reconnect_seconds);
      return false;
    }
    std::vector<LslResolvedStream> fitting;
    for (auto& f : found) {
      const auto& i = f.info;
      if (i.name != stream.name || i.type != stream.type || i.channel_count != stream.channel_count ||
          i.channel_format != stream.channel_format) {
        if (reported.insert("shape " + i.uid).second) {
          status("the outlet of source_id " + stream.source_id + " is back as " + describe(i) + ", " +
                 std::string(lsl::to_string(i.channel_format)) + ", where the stream had " +
                 std::to_string(stream.channel_count) + " channels, " + std::string(lsl::to_string(stream.channel_format)) +
                 ": not used (restart dnfkitd to take its new shape)");
        }
      } else if (i.nominal_srate == source.fs_ && i.v4data_port != 0 && i.v4service_port != 0) {
        fitting.push_back(std::move(f));
      } else if (reported.insert("rate " + f.info.uid).second) {
        status(describe(f.info) + " matches but its rate or ports do not fit the stream's " + number(source.fs_) +
               " Hz: not used");
      }
    }
    if (fitting.empty()) return false;
    if (fitting.size() > 1) {
      std::string uids;
      for (const auto& f : fitting) uids += " " + f.info.uid;
      if (reported.insert("several" + uids).second) {
        status(std::to_string(fitting.size()) + " outlets match " + query + " (uids" + uids + "); waiting until one is left");
      }
      pause(source.config_.reconnect_seconds);
      return false;
    }
    if (fitting.front().info.uid != stream.uid) {
      source.correction_.store(0.0);  // another outlet: its clock offset is measured anew
      source.uncertainty_.store(0.0);
    }
    stream = std::move(fitting.front().info);
    return true;
  }

  // Connects the feed and checks the response and the test patterns.
  bool connect(std::string& why) {
    boost::system::error_code ignored;
    data.close(ignored);
    data = tcp::socket(io);
    const auto deadline = Clock::now() + seconds(3.0);
    boost::system::error_code bad;
    const auto address = asio::ip::make_address(stream.v4address, bad);
    if (bad) {
      why = "bad address '" + stream.v4address + "'";
      return false;
    }
    auto result = std::make_shared<boost::system::error_code>();
    auto done = std::make_shared<bool>(false);
    data.async_connect(tcp::endpoint(address, stream.v4data_port), [result, done](const boost::system::error_code& e) {
      *result = e;
      *done = true;
    });
    if (!wait(done, deadline) || *result) {
      why = *done ? "cannot connect to " + stream.v4address + ":" + std::to_string(stream.v4data_port) + ": " + result->message()
                  : "no connection within 3 s";
      return false;
    }
    data.set_option(tcp::no_delay(true), ignored);
    const auto max_buffer = static_cast<std::uint64_t>(std::ceil(source.config_.buffer_seconds * source.fs_));
    auto request = std::make_shared<const std::string>(lsl::feed_request_text(stream, std::max<std::uint64_t>(1, max_buffer), 0));
    *done = false;
    asio::async_write(data, asio::buffer(*request), [result, done, request](const boost::system::error_code& e, std::size_t) {
      *result = e;
      *done = true;
    });
    if (!wait(done, deadline) || *result) {
      why = "cannot send the feed request";
      return false;
    }
    // The response head, then the test patterns.
    std::string head;
    bool eof = false;
    std::optional<std::size_t> end;
    try {
      while (!(end = lsl::feed_response_end(head)) && !eof) {
        if (!read_some(deadline, eof, why)) return false;
        head.append(reinterpret_cast<const char*>(chunk.data()), last_read_);
      }
    } catch (const std::runtime_error& e) {
      why = e.what();
      return false;
    }
    lsl::FeedResponse response;
    try {
      response = lsl::parse_feed_response(end ? std::string_view(head).substr(0, *end) : std::string_view(head));
    } catch (const std::runtime_error& e) {
      why = e.what();
      return false;
    }
    if (response.status != 200) {
      why = "the outlet answered " + std::to_string(response.status) + " " + response.reason +
            (response.status == 404 ? " (uid " + stream.uid + " is gone)" : "");
      return false;
    }
    if (response.version >= 200 || response.data_protocol_version != lsl::kProtocolVersion) {
      why = "the outlet speaks data protocol " + std::to_string(response.data_protocol_version) + ", not 110";
      return false;
    }
    if (!response.uid.empty() && response.uid != stream.uid) {
      why = "the outlet answered for uid " + response.uid + ", not " + stream.uid;
      return false;
    }
    bool big_endian = false;
    if (response.byte_order == 4321) {
      big_endian = true;
    } else if (response.byte_order == 0) {
      big_endian = std::endian::native == std::endian::big;
    } else if (response.byte_order != 1234) {
      why = "unknown byte order " + std::to_string(response.byte_order);
      return false;
    }
    if (!end) {
      why = "the outlet closed after its response";
      return false;
    }
    decoder.emplace(stream.channel_format, stream.channel_count, stream.nominal_srate, big_endian);
    leftover.assign(head.begin() + static_cast<std::ptrdiff_t>(*end), head.end());
    for (const int pattern : {4, 2}) {
      std::span<const std::uint8_t> input(leftover);
      bool complete = false;
      try {
        complete = decoder->next(input);
        while (!complete) {
          leftover.clear();
          if (!read_some(deadline, eof, why)) return false;
          if (eof) {
            why = "the outlet closed during the test patterns";
            return false;
          }
          input = std::span<const std::uint8_t>(chunk.data(), last_read_);
          complete = decoder->next(input);
        }
      } catch (const std::runtime_error& e) {
        why = std::string("test pattern: ") + e.what();
        return false;
      }
      std::vector<std::uint8_t> rest(input.begin(), input.end());  // input may point into leftover
      leftover.swap(rest);
      const auto expected = lsl::test_pattern_values(stream.channel_format, stream.channel_count, pattern);
      const auto got = decoder->values();
      if (std::bit_cast<std::uint64_t>(decoder->timestamp()) != std::bit_cast<std::uint64_t>(lsl::kTestPatternTimestamp) ||
          !std::equal(got.begin(), got.end(), expected.begin(), expected.end())) {
        why = "test pattern " + std::to_string(pattern) + " differs from the expected one (byte order or format)";
        return false;
      }
    }
    return true;
  }

  std::size_t last_read_ = 0;
  bool read_some(Clock::time_point deadline, bool& eof, std::string& why) {
    auto result = std::make_shared<boost::system::error_code>();
    auto done = std::make_shared<bool>(false);
    auto size = std::make_shared<std::size_t>(0);
    data.async_read_some(asio::buffer(chunk), [result, done, size](const boost::system::error_code& e, std::size_t n) {
      *result = e;
      *size = n;
      *done = true;
    });
    if (!wait(done, deadline)) {
      why = "no complete response within 3 s";
      boost::system::error_code ignored;
      data.close(ignored);
      return false;
    }
    last_read_ = *size;
    if (*result == asio::error::eof) {
      eof = true;
      return true;
    }
    if (*result) {
      why = result->message();
      return false;
    }
    return true;
  }

  // Time waves ---------------------------------------------------------------

  void open_time_socket() {
    boost::system::error_code ec;
    time = udp::socket(io);
    time.open(udp::v4(), ec);
    if (ec) return;
    const auto address = asio::ip::make_address(stream.v4address, ec);
    if (!ec) time.connect(udp::endpoint(address, stream.v4service_port), ec);
    receive_time();
  }

  void receive_time() {
    time.async_receive(asio::buffer(time_buffer), [this](const boost::system::error_code& e, std::size_t n) {
      if (e == asio::error::operation_aborted || !time.is_open()) return;
      const double t3 = lsl::local_clock();
      if (!e) {
        try {
          const auto reply = lsl::parse_time_reply(std::string_view(time_buffer.data(), n));
          if (reply.wave_id == wave && replies.size() < kProbesPerWave) replies.push_back({reply.t0, reply.t1, reply.t2, t3});
        } catch (const std::runtime_error&) {
          // A malformed reply is not counted.
        }
      }
      receive_time();
    });
  }

  void start_wave() {
    ++wave;
    probes_sent = 0;
    replies.clear();
    wave_done = false;
    send_probe();
  }

  void send_probe() {
    const auto probe = std::make_shared<const std::string>(lsl::time_probe_datagram(wave, lsl::local_clock()));
    time.async_send(asio::buffer(*probe), [probe](const boost::system::error_code&, std::size_t) {});
    ++probes_sent;
    time_timer.expires_after(probes_sent < kProbesPerWave ? Clock::duration(kProbeInterval) : Clock::duration(kWaveListen));
    time_timer.async_wait([this](const boost::system::error_code& e) {
      if (e) return;
      if (probes_sent < kProbesPerWave) return send_probe();
      finish_wave();
    });
  }

  void finish_wave() {
    wave_done = true;
    wave_good = replies.size() >= kMinimumProbes;
    if (wave_good) {
      // The reply of the least round trip: remote = local + offset.
      const auto best = std::min_element(replies.begin(), replies.end(), [](const Probe& a, const Probe& b) {
        return (a.t3 - a.t0) - (a.t2 - a.t1) < (b.t3 - b.t0) - (b.t2 - b.t1);
      });
      const double rtt = (best->t3 - best->t0) - (best->t2 - best->t1);
      const double offset = ((best->t1 - best->t0) + (best->t2 - best->t3)) / 2;
      source.correction_.store(-offset);
      source.uncertainty_.store(rtt);
    }
    time_timer.expires_after(kWaveInterval);
    time_timer.async_wait([this](const boost::system::error_code& e) {
      if (!e) start_wave();
    });
  }

  // The first wave before the feed is asked for, so that the first
  // timestamps are corrected and no sample waits in the socket for it.
  void first_wave() {
    open_time_socket();
    start_wave();
    const auto deadline = Clock::now() + std::chrono::milliseconds(500);
    while (!wave_done && !stop.stop_requested() && Clock::now() < deadline) {
      io.run_one_until(deadline);
      if (io.stopped()) {
        if (stop.stop_requested()) return;
        io.restart();
      }
    }
    if (!wave_good && reported.insert("time " + stream.uid).second) {
      status("the time service of " + stream.name + " (" + stream.v4address + ":" + std::to_string(stream.v4service_port) +
             ") does not answer: timestamps uncorrected until it does");
    }
  }

  // Samples ------------------------------------------------------------------

  // A periodic check rather than a timer re-armed per read: no handler per sample.
  void arm_watchdog() {
    // At least ten sample periods, for slow streams.
    const double limit = std::max(source.config_.watchdog_seconds, 10.0 / source.fs_);
    watchdog.expires_after(seconds(std::min(0.25, limit / 4)));
    watchdog.async_wait([this, limit](const boost::system::error_code& e) {
      if (e || broken) return;
      if (std::chrono::duration<double>(Clock::now() - last_data).count() > limit) {
        broken = true;
        break_reason = "no sample for " + number(limit) + " s";
        boost::system::error_code ignored;
        data.close(ignored);
        return;
      }
      arm_watchdog();
    });
  }

  // An outlet that reconnects and breaks again (a sample of 9 values for 8
  // channels every 0.35 s) would be bridged gap after gap into a smooth
  // stream of mostly held values: it is named, and its gaps are not bridged.
  void note_framing_break(Clock::time_point at) {
    framing_breaks.push_back(at);
    while (at - framing_breaks.front() > kFramingWindow) framing_breaks.pop_front();
    if (framing_breaks.size() < kFramingBreaks || source.counters_.broken.load(std::memory_order_relaxed)) return;
    source.counters_.broken.store(true, std::memory_order_relaxed);
    status("the outlet's framing keeps breaking (" + std::to_string(framing_breaks.size()) + " malformed samples within " +
           number(std::chrono::duration<double>(kFramingWindow).count()) +
           " s): its outages are gaps that are not bridged, until it sends that long without a break");
  }

  void deliver(Clock::time_point arrival) {
    if (source.counters_.broken.load(std::memory_order_relaxed) && arrival - framing_breaks.back() > kFramingWindow) {
      source.counters_.broken.store(false, std::memory_order_relaxed);
      framing_breaks.clear();
      status("the outlet's framing holds again (" + number(std::chrono::duration<double>(kFramingWindow).count()) +
             " s without a break)");
    }
    const double remote = decoder->timestamp();
    const double local = remote + source.correction_.load(std::memory_order_relaxed);
    if (outage) recovered(arrival, local);
    const auto v = decoder->values();
    for (std::size_t c = 0; c < values.size(); ++c) values[c] = v[c] * source.scale_[c];
    source.last_timestamp_ = local;
    source.last_source_timestamp_ = remote;
    io::SourceFrame frame{.sample = counter, .arrival = arrival, .values = values, .timestamp = local};
    listener.on_frame(frame);
    ++counter;
    source.counters_.received.fetch_add(1, std::memory_order_relaxed);
    delivered_any = true;
    last_arrival = arrival;
    last_timestamp = local;
  }

  // The first sample after an outage: the gap, then the news.
  void recovered(Clock::time_point arrival, double timestamp) {
    std::uint64_t lost = 0;
    if (outage->after_samples) {
      const double by_clock = std::chrono::duration<double>(arrival - outage->last_arrival).count();
      const double by_stamps = timestamp - outage->last_timestamp;
      const bool stamps_agree = std::isfinite(by_stamps) && by_stamps > 0 &&
                                std::abs(by_stamps - by_clock) <= std::max(1.0, 0.5 * by_clock);
      const double samples = std::round((stamps_agree ? by_stamps : by_clock) * source.fs_) - 1;
      lost = samples > 0 ? static_cast<std::uint64_t>(samples) : 0;
    }
    const std::string reason = outage->reason;
    const bool after_samples = outage->after_samples;
    outage.reset();
    source.counters_.reconnects.fetch_add(1, std::memory_order_relaxed);
    if (lost > 0) {
      source.counters_.lost.fetch_add(lost, std::memory_order_relaxed);
      const bool broken_framing = source.counters_.broken.load(std::memory_order_relaxed);
      listener.on_gap({counter, lost, (broken_framing ? "LSL outlet's framing broken: " : "LSL outlet lost: ") + reason,
                       !broken_framing});
      counter += lost;
    }
    if (after_samples) {
      status("receiving " + describe(stream) + " again (uid " + stream.uid + " at " + stream.v4address + "); " +
             std::to_string(lost) + " samples lost");
    }
  }

  // Delivers every sample in `bytes`; false (with break_reason) for a malformed one.
  // (The listener's exceptions pass through: they end run().)
  bool decode(std::span<const std::uint8_t> bytes, Clock::time_point arrival) {
    for (;;) {
      bool complete = false;
      try {
        complete = decoder->next(bytes);
      } catch (const std::runtime_error& e) {
        source.counters_.malformed.fetch_add(1, std::memory_order_relaxed);
        break_reason = std::string("malformed data: ") + e.what();
        note_framing_break(arrival);
        return false;
      }
      if (!complete) return true;
      deliver(arrival);
      last_data = arrival;
    }
  }

  void read_samples() {
    data.async_read_some(asio::buffer(chunk), [this](const boost::system::error_code& e, std::size_t n) {
      if (broken) return;
      if (e) {
        broken = true;
        break_reason = e == asio::error::eof ? "the outlet closed the connection" : e.message();
        return;
      }
      if (!decode(std::span<const std::uint8_t>(chunk.data(), n), Clock::now())) {
        broken = true;
        return;
      }
      read_samples();
    });
  }

  void stream_samples() {
    broken = false;
    break_reason.clear();
    last_data = Clock::now();
    arm_watchdog();
    if (!leftover.empty() && !decode(leftover, Clock::now())) {
      broken = true;
    } else {
      read_samples();
    }
    while (!broken && !stop.stop_requested()) {
      io.run_one();
      if (io.stopped()) {
        if (stop.stop_requested()) break;
        io.restart();
      }
    }
    close_connection();
    // The handlers of what was cancelled, before the next connection.
    io.restart();
    io.poll();
  }

  void run() {
    bool resolve_first = false;
    bool first = true;
    while (!stop.stop_requested()) {
      if (resolve_first && !recover()) continue;
      first_wave();
      if (stop.stop_requested()) break;
      std::string why;
      if (!connect(why)) {
        close_connection();
        note_outage(why);
        resolve_first = true;
        pause(source.config_.reconnect_seconds);
        continue;
      }
      if (first) status("receiving " + describe(stream) + " from " + stream.v4address + ":" + std::to_string(stream.v4data_port));
      first = false;
      stream_samples();
      if (stop.stop_requested()) break;
      note_outage(break_reason);
      resolve_first = true;
    }
    close_connection();
  }
};

void LslInletSource::run(io::SourceListener& listener, std::stop_token stop) {
  Session session(*this, listener, stop);
  std::stop_callback wake(stop, [&session] { session.io.stop(); });
  session.run();
}

}  // namespace dnfkit::lsl
