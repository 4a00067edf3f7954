// dnfkit's LSL outlet, resolver and inlet source against each other and
// against raw sockets playing malformed, slow and vanished peers, on
// loopback with ports of their own (26571.., so that they run beside the
// liblsl interoperability tests, which use liblsl's 16571..). Nothing here
// asserts a time: waits are for conditions, with generous limits that only
// end a test that would otherwise hang.

#include <arpa/inet.h>
#include <gtest/gtest.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <atomic>
#include <bit>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <cstring>
#include <mutex>
#include <thread>

#include "dnfkit/lsl/inlet_source.hpp"
#include "dnfkit/lsl/outlet.hpp"
#include "dnfkit/lsl/protocol.hpp"
#include "dnfkit/lsl/query.hpp"
#include "dnfkit/lsl/resolver.hpp"

using namespace dnfkit;
using namespace dnfkit::io;
using namespace dnfkit::lsl;
using namespace std::chrono_literals;

namespace {

LslConfig test_config() {
  LslConfig c = loopback_lsl_config();
  c.multicast_port = 26571;
  c.base_port = 26572;
  c.port_range = 32;
  return c;
}

LslOutletConfig outlet_config(const std::string& name, std::size_t channels = 3, double rate = 500) {
  LslOutletConfig c;
  c.name = name;
  c.type = "EEG";
  c.nominal_srate = rate;
  c.source_id = name + "-source";
  c.lsl = test_config();
  for (std::size_t i = 0; i < channels; ++i) {
    LslChannel ch{.label = "ch" + std::to_string(i + 1), .unit = i == 0 ? "microvolts" : "", .type = "EEG"};
    ch.extra.push_back(lsl::XmlNode{.name = "dnf"});
    ch.extra.back().add("taps", "50");
    c.channels.push_back(std::move(ch));
  }
  c.desc.push_back(lsl::XmlNode{.name = "manufacturer", .children = {lsl::XmlNode{.text = "dnfkit"}}});
  return c;
}

// Waits for `condition`, at most `limit` (then the test fails on what it checks).
template <class Condition>
bool eventually(Condition condition, std::chrono::seconds limit = 20s) {
  const auto end = std::chrono::steady_clock::now() + limit;
  while (!condition()) {
    if (std::chrono::steady_clock::now() > end) return false;
    std::this_thread::sleep_for(5ms);
  }
  return true;
}

// A blocking socket with a receive timeout.
struct Socket {
  int fd = -1;
  explicit Socket(int type) : fd(::socket(AF_INET, type, 0)) {
    timeval tv{5, 0};
    ::setsockopt(fd, SOL_SOCKET, SO_RCVTIMEO, &tv, sizeof tv);
  }
  ~Socket() {
    if (fd >= 0) ::close(fd);
  }
  Socket(const Socket&) = delete;
  Socket& operator=(const Socket&) = delete;
  static sockaddr_in loopback(std::uint16_t port) {
    sockaddr_in a{};
    a.sin_family = AF_INET;
    a.sin_port = htons(port);
    a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    return a;
  }
  bool connect(std::uint16_t port) {
    const auto a = loopback(port);
    return ::connect(fd, reinterpret_cast<const sockaddr*>(&a), sizeof a) == 0;
  }
  void send(std::string_view bytes) { ASSERT_EQ(::send(fd, bytes.data(), bytes.size(), MSG_NOSIGNAL), static_cast<ssize_t>(bytes.size())); }
  void send_to(std::string_view bytes, std::uint16_t port) {
    const auto a = loopback(port);
    ::sendto(fd, bytes.data(), bytes.size(), 0, reinterpret_cast<const sockaddr*>(&a), sizeof a);
  }
  std::uint16_t bind_any() {
    auto a = loopback(0);
    ::bind(fd, reinterpret_cast<const sockaddr*>(&a), sizeof a);
    socklen_t n = sizeof a;
    ::getsockname(fd, reinterpret_cast<sockaddr*>(&a), &n);
    return ntohs(a.sin_port);
  }
  /// One datagram or one read; "" on timeout or close.
  std::string receive() {
    std::string buffer(65536, '\0');
    const auto n = ::recv(fd, buffer.data(), buffer.size(), 0);
    buffer.resize(n > 0 ? static_cast<std::size_t>(n) : 0);
    return buffer;
  }
  /// Everything until the peer closes (or the timeout).
  std::string receive_all() {
    std::string all;
    for (std::string part; !(part = receive()).empty();) all += part;
    return all;
  }
  /// Exactly n bytes (fewer on timeout or close).
  std::string receive_exactly(std::size_t n) {
    std::string all;
    while (all.size() < n) {
      std::string part(n - all.size(), '\0');
      const auto got = ::recv(fd, part.data(), part.size(), 0);
      if (got <= 0) break;
      all.append(part.data(), static_cast<std::size_t>(got));
    }
    return all;
  }
};

std::string feed_request(const lsl::StreamInfo& info, std::uint64_t max_buffer = 10000) {
  return lsl::feed_request_text(info, max_buffer, 0);
}

// Values no conversion keeps by accident: signed zero, a subnormal, large and small.
double value(std::uint64_t sample, std::size_t channel) {
  const std::uint64_t k = sample * 31 + channel;
  switch (k % 5) {
    case 0: return -0.0;
    case 1: return std::ldexp(1.0, -1074 + static_cast<int>(k % 7));
    case 2: return 1e300 / static_cast<double>(k + 1);
    case 3: return -std::sin(static_cast<double>(k)) * 1e-6;
    default: return static_cast<double>(k) + 0.125;
  }
}

struct Collector final : SourceListener {
  std::mutex lock;
  std::condition_variable changed;
  std::vector<std::uint64_t> samples;
  std::vector<std::vector<double>> values;
  std::vector<double> timestamps;
  std::vector<SourceGap> gaps;
  std::vector<std::string> messages;
  void on_frame(const SourceFrame& f) override {
    std::lock_guard g(lock);
    samples.push_back(f.sample);
    values.emplace_back(f.values.begin(), f.values.end());
    timestamps.push_back(f.timestamp);
    changed.notify_all();
  }
  void on_gap(const SourceGap& g) override {
    std::lock_guard l(lock);
    gaps.push_back(g);
  }
  void on_status(std::string_view m) override {
    std::lock_guard l(lock);
    messages.emplace_back(m);
  }
  std::vector<std::string> message_list() {
    std::lock_guard l(lock);
    return messages;
  }
  std::size_t frames() {
    std::lock_guard l(lock);
    return samples.size();
  }
};

}  // namespace

TEST(LslOutlet, AnswersQueriesOnBothSocketsAndKeepsTime) {
  LslOutlet outlet(outlet_config("answers"));
  const auto& info = outlet.info();
  EXPECT_NE(info.uid.size(), 0u);
  EXPECT_GT(info.created_at, 0);
  EXPECT_GE(outlet.data_port(), 26572);
  EXPECT_LT(outlet.data_port(), 26572 + 32);
  Socket udp(SOCK_DGRAM);
  const auto port = udp.bind_any();
  // The responder on the discovery port and the service socket: the same answer.
  // (Other query ids: a copy of one query reaching a second socket within
  // 100 ms is answered once.)
  for (const std::uint16_t to : {std::uint16_t{26571}, outlet.service_port()}) {
    const auto id = std::to_string(to);
    udp.send_to(lsl::shortinfo_query_datagram("session_id='default' and name='answers'", port, id), to);
    const auto reply = udp.receive();
    const auto body = lsl::shortinfo_reply_body(reply, id);
    ASSERT_TRUE(body) << reply;
    const auto got = lsl::parse_stream_info(*body);
    EXPECT_EQ(got.uid, info.uid);
    EXPECT_EQ(got.v4data_port, outlet.data_port());
    EXPECT_EQ(got.v4service_port, outlet.service_port());
    EXPECT_TRUE(got.channel_labels().empty());  // the shortinfo
  }
  // A query on desc: evaluated on the full document.
  udp.send_to(lsl::shortinfo_query_datagram("desc/channels/channel/dnf/taps='50'", port, "778"), outlet.service_port());
  EXPECT_TRUE(lsl::shortinfo_reply_body(udp.receive(), "778"));
  // Not matching, unparsable, malformed: silence; then a good one is still answered.
  udp.send_to(lsl::shortinfo_query_datagram("name='other'", port, "1"), outlet.service_port());
  udp.send_to(lsl::shortinfo_query_datagram("name=", port, "2"), outlet.service_port());
  udp.send_to("LSL:shortinfo\r\nname='answers'\r\n0 3\r\n", outlet.service_port());
  udp.send_to(std::string(4000, '\xff'), 26571);
  udp.send_to("LSL:timedata\r\n1 2\r\n", 26571);  // the responder keeps no time
  udp.send_to(lsl::shortinfo_query_datagram("name='answers'", port, "4"), outlet.service_port());
  EXPECT_TRUE(lsl::shortinfo_reply_body(udp.receive(), "4"));
  // The same query again at once on the discovery port: answered once.
  udp.send_to(lsl::shortinfo_query_datagram("name='answers'", port, "4"), 26571);
  udp.send_to(lsl::shortinfo_query_datagram("name='answers'", port, "5"), 26571);
  EXPECT_TRUE(lsl::shortinfo_reply_body(udp.receive(), "5"));
  EXPECT_TRUE(eventually([&] { return outlet.counters().datagrams_rejected >= 4; }));
  // The time service: t0 echoed, t1 <= t2 on this host's clock.
  const double t0 = lsl::local_clock();
  udp.send_to(lsl::time_probe_datagram(99, t0), outlet.service_port());
  const auto reply = lsl::parse_time_reply(udp.receive());
  const double t3 = lsl::local_clock();
  EXPECT_EQ(reply.wave_id, 99u);
  EXPECT_EQ(reply.t0, t0);
  EXPECT_LE(t0, reply.t1);
  EXPECT_LE(reply.t1, reply.t2);
  EXPECT_LE(reply.t2, t3);
}

TEST(LslOutlet, TcpInfoRequestsAndRefusals) {
  LslOutlet outlet(outlet_config("tcp"));
  const auto ask = [&](const std::string& request) {
    Socket s(SOCK_STREAM);
    EXPECT_TRUE(s.connect(outlet.data_port()));
    s.send(request);
    return s.receive_all();
  };
  const auto full = lsl::parse_stream_info(ask("LSL:fullinfo\r\n"));
  EXPECT_EQ(full.channel_labels(), (std::vector<std::string>{"ch1", "ch2", "ch3"}));
  EXPECT_EQ(full.channel_field("unit")[0], "microvolts");
  EXPECT_EQ(full.desc.child_text("manufacturer"), "dnfkit");
  EXPECT_EQ(full.desc.child("channels")->children[0].child("dnf")->child_text("taps"), "50");
  EXPECT_EQ(lsl::parse_stream_info(ask("LSL:shortinfo\r\nname='tcp'\r\n")).uid, outlet.info().uid);
  EXPECT_EQ(ask("LSL:shortinfo\r\nname='no'\r\n"), "");
  EXPECT_EQ(ask("LSL:streamfeed/110 not-this-uid\r\nMax-Buffer-Length: 5\r\n\r\n"), "LSL/110 404 Not found");
  EXPECT_EQ(ask("LSL:streamfeed/200\r\nMax-Buffer-Length: 5\r\n\r\n"), "LSL/110 505 Version not supported");
  EXPECT_EQ(ask("LSL:streamfeed/110\r\nValue-Size: 4\r\n\r\n"), "LSL/110 505 Version not supported");
  EXPECT_EQ(ask("LSL:streamfeed/110\r\nMax-Buffer-Length: many\r\n\r\n"), "LSL/110 400 Bad Request");
  EXPECT_EQ(ask("LSL:streamfeed\r\n360 0\r\n"), "");  // protocol 1.00: closed
  EXPECT_EQ(ask("GET / HTTP/1.0\r\n\r\n"), "");
  EXPECT_EQ(ask(std::string(lsl::kMaxRequestBytes + 10, 'x')), "");
  // A peer that connects and says nothing is closed after request_seconds.
  {
    auto config = outlet_config("quiet");
    config.request_seconds = 0.2;
    LslOutlet quiet(config);
    Socket s(SOCK_STREAM);
    ASSERT_TRUE(s.connect(quiet.data_port()));
    EXPECT_EQ(s.receive_all(), "");
    EXPECT_EQ(quiet.counters().requests_rejected, 1u);
    // ... and the next one is served.
    EXPECT_FALSE(lsl::parse_stream_info([&] {
                   Socket t(SOCK_STREAM);
                   EXPECT_TRUE(t.connect(quiet.data_port()));
                   t.send("LSL:fullinfo\r\n");
                   return t.receive_all();
                 }()).uid.empty());
  }
  EXPECT_GE(outlet.counters().requests_rejected, 6u);
}

TEST(LslOutlet, FeedSendsHeaderPatternsThenEverySampleBitForBit) {
  LslOutlet outlet(outlet_config("feed", 4, 1000));
  Socket s(SOCK_STREAM);
  ASSERT_TRUE(s.connect(outlet.data_port()));
  s.send(feed_request(outlet.info()));
  const auto expected_head = lsl::answer_feed_request(lsl::parse_feed_request(feed_request(outlet.info())), outlet.info()).head;
  ASSERT_EQ(s.receive_exactly(expected_head.size()), expected_head);
  const auto patterns = lsl::test_pattern_bytes(lsl::ChannelFormat::double64, 4);
  ASSERT_EQ(s.receive_exactly(patterns.size()), std::string(patterns.begin(), patterns.end()));
  ASSERT_TRUE(eventually([&] { return outlet.inlets().size() == 1; }));
  constexpr std::uint64_t n = 2000;
  std::vector<double> frame(4);
  for (std::uint64_t i = 0; i < n; ++i) {
    for (std::size_t c = 0; c < 4; ++c) frame[c] = value(i, c);
    outlet.push(frame, 1000.0 + static_cast<double>(i) / 1000);
  }
  const auto bytes = s.receive_exactly(n * lsl::numeric_sample_bytes(lsl::ChannelFormat::double64, 4));
  lsl::SampleDecoder decoder(lsl::ChannelFormat::double64, 4, 1000, false);
  std::span<const std::uint8_t> input(reinterpret_cast<const std::uint8_t*>(bytes.data()), bytes.size());
  for (std::uint64_t i = 0; i < n; ++i) {
    ASSERT_TRUE(decoder.next(input)) << i;
    EXPECT_EQ(decoder.timestamp(), 1000.0 + static_cast<double>(i) / 1000);
    for (std::size_t c = 0; c < 4; ++c) {
      ASSERT_EQ(std::bit_cast<std::uint64_t>(decoder.values()[c]), std::bit_cast<std::uint64_t>(value(i, c))) << i << " " << c;
    }
  }
  EXPECT_TRUE(eventually([&] { return outlet.inlets().at(0).sent == n; }));
  EXPECT_EQ(outlet.inlets().at(0).dropped, 0u);
  EXPECT_THROW(outlet.push(std::vector<double>(3)), std::invalid_argument);
  EXPECT_THROW(outlet.push_marker("x"), std::invalid_argument);
  // Max-Buffer-Length 0: header and patterns, then nothing (as liblsl),
  // and the connection closed: it holds no slot (issue 37).
  Socket idle(SOCK_STREAM);
  ASSERT_TRUE(idle.connect(outlet.data_port()));
  idle.send(feed_request(outlet.info(), 0));
  ASSERT_EQ(idle.receive_exactly(expected_head.size() + patterns.size()).size(), expected_head.size() + patterns.size());
  ASSERT_TRUE(eventually([&] { return outlet.counters().zero_buffer_feeds_closed == 1 && outlet.inlets().size() == 1; }));
  outlet.push(frame);
  timeval tv{0, 200000};
  ::setsockopt(idle.fd, SOL_SOCKET, SO_RCVTIMEO, &tv, sizeof tv);
  EXPECT_EQ(idle.receive(), "");
}

namespace {

std::size_t feed_head_bytes(const LslOutlet& outlet) {
  return lsl::answer_feed_request(lsl::parse_feed_request(feed_request(outlet.info())), outlet.info()).head.size() +
         lsl::test_pattern_bytes(outlet.info().channel_format, outlet.info().channel_count).size();
}

// Reads a feed of 64 channels of value(i, c) stamped i + 1: the indices
// received, and whether every value was exact.
struct FeedReader {
  lsl::SampleDecoder decoder{lsl::ChannelFormat::double64, 64, 1000, false};
  std::vector<std::uint64_t> indices;
  bool exact = true;
  void take(const std::string& part) {
    std::span<const std::uint8_t> input(reinterpret_cast<const std::uint8_t*>(part.data()), part.size());
    while (decoder.next(input)) {
      const auto i = static_cast<std::uint64_t>(decoder.timestamp()) - 1;
      for (std::size_t c = 0; c < 64; ++c) {
        if (std::bit_cast<std::uint64_t>(decoder.values()[c]) != std::bit_cast<std::uint64_t>(value(i, c))) exact = false;
      }
      indices.push_back(i);
    }
  }
};

}  // namespace

TEST(LslOutlet, ASlowInletLosesItsOldestSamplesAndNobodyElseWaits) {
  auto config = outlet_config("slow", 64, 1000);
  config.buffer_seconds = 1.0;  // 1000 samples of lag at most
  config.stuck_inlet_seconds = 60;
  LslOutlet outlet(config);
  // The slow inlet: asks for the feed, reads nothing until the end.
  Socket slow(SOCK_STREAM);
  int small = 4096;
  ::setsockopt(slow.fd, SOL_SOCKET, SO_RCVBUF, &small, sizeof small);
  ASSERT_TRUE(slow.connect(outlet.data_port()));
  slow.send(feed_request(outlet.info()));
  ASSERT_TRUE(eventually([&] { return outlet.inlets().size() == 1; }));
  // The live one reads everything as it comes.
  Socket live(SOCK_STREAM);
  ASSERT_TRUE(live.connect(outlet.data_port()));
  live.send(feed_request(outlet.info()));
  ASSERT_TRUE(eventually([&] { return outlet.inlets().size() == 2; }));
  const auto head = feed_head_bytes(outlet);
  ASSERT_EQ(live.receive_exactly(head).size(), head);
  FeedReader live_got;
  std::atomic<std::uint64_t> received{0};
  std::jthread reader([&] {
    for (std::string part; !(part = live.receive()).empty();) {
      live_got.take(part);
      received = live_got.indices.size();
    }
  });
  // 20000 samples of 64 channels (10 MB), far more than the slow socket
  // holds; paced only by the live reader (never more than 300 behind, well
  // within its bound of 1000).
  constexpr std::uint64_t n = 20000;
  std::vector<double> frame(64);
  for (std::uint64_t i = 0; i < n; ++i) {
    if (i % 100 == 0) {
      ASSERT_TRUE(eventually([&] { return received.load() + 200 >= i; })) << "the live inlet stalled at " << received.load();
    }
    for (std::size_t c = 0; c < 64; ++c) frame[c] = value(i, c);
    outlet.push(frame, static_cast<double>(i + 1));  // (0 would mean now)
  }
  ASSERT_TRUE(eventually([&] { return received.load() == n; })) << received.load();
  ::shutdown(live.fd, SHUT_RDWR);
  reader.join();
  EXPECT_TRUE(live_got.exact);
  for (std::uint64_t i = 0; i < n; ++i) ASSERT_EQ(live_got.indices[i], i);
  // Now the slow one reads: what its socket held, then the newest 1000 at most.
  ASSERT_EQ(slow.receive_exactly(head).size(), head);
  FeedReader slow_got;
  timeval tv{1, 0};
  ::setsockopt(slow.fd, SOL_SOCKET, SO_RCVTIMEO, &tv, sizeof tv);
  for (std::string part; (slow_got.indices.empty() || slow_got.indices.back() != n - 1) && !(part = slow.receive()).empty();) {
    slow_got.take(part);
  }
  EXPECT_TRUE(slow_got.exact);
  ASSERT_FALSE(slow_got.indices.empty());
  EXPECT_EQ(slow_got.indices.front(), 0u);
  EXPECT_EQ(slow_got.indices.back(), n - 1);
  std::size_t jumps = 0, last_run = 0;
  for (std::size_t k = 1; k < slow_got.indices.size(); ++k) {
    ASSERT_GT(slow_got.indices[k], slow_got.indices[k - 1]);
    const bool jump = slow_got.indices[k] != slow_got.indices[k - 1] + 1;
    jumps += jump;
    last_run = jump ? 1 : last_run + 1;
  }
  EXPECT_GE(jumps, 1u);
  EXPECT_EQ(last_run, 1000u);  // after the stall: the newest buffer_seconds of samples
  const auto counters = outlet.counters();
  EXPECT_EQ(counters.pushed, n);
  EXPECT_EQ(counters.samples_dropped, n - slow_got.indices.size());
}

namespace {

// An 8-channel outlet's samples at 250 Hz from a thread of their own,
// stopped when it goes (on every way out of a test, a failed ASSERT too).
std::jthread paced_pushes(LslOutlet& outlet) {
  return std::jthread([&outlet](std::stop_token stop) {
    std::vector<double> frame(8);
    for (std::uint64_t i = 0; !stop.stop_requested(); ++i) {
      for (std::size_t c = 0; c < 8; ++c) frame[c] = value(i, c);
      outlet.push(frame, static_cast<double>(i + 1));
      std::this_thread::sleep_for(4ms);
    }
  });
}

// Three new inlets one after another: each gets the header and two samples
// within a second (a refused one would get a 503 line instead).
void expect_new_inlets_served_within_a_second(LslOutlet& outlet) {
  const auto head = feed_head_bytes(outlet);
  const std::size_t sample = 8 * 8 + 9;
  for (int round = 0; round < 3; ++round) {
    SCOPED_TRACE(round);
    const auto start = std::chrono::steady_clock::now();
    Socket live(SOCK_STREAM);
    ASSERT_TRUE(live.connect(outlet.data_port()));
    live.send(feed_request(outlet.info()));
    const auto got = live.receive_exactly(head + 2 * sample);
    const auto waited = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    EXPECT_EQ(got.size(), head + 2 * sample) << "a 503 is " << got.size() << " bytes";
    EXPECT_LT(waited, 1.0) << "the inlet waited " << waited << " s for its first samples";
  }
}

}  // namespace

// 40 connections that ask for a zero buffer, all held open: they take no
// slot (each gets the header and is closed), and a new inlet gets samples
// within a second, every time.
TEST(LslOutlet, ZeroBufferFeedsHoldNoSlot) {
  auto config = outlet_config("zero", 8, 250);
  config.max_inlets = 8;
  LslOutlet outlet(config);
  const auto pusher = paced_pushes(outlet);
  std::vector<std::unique_ptr<Socket>> held;
  for (int k = 0; k < 40; ++k) {
    held.push_back(std::make_unique<Socket>(SOCK_STREAM));
    ASSERT_TRUE(held.back()->connect(outlet.data_port()));
    held.back()->send(feed_request(outlet.info(), 0));
  }
  expect_new_inlets_served_within_a_second(outlet);
  EXPECT_TRUE(eventually([&] { return outlet.counters().zero_buffer_feeds_closed == 40; }));
  EXPECT_EQ(outlet.counters().inlets_refused, 0u);
}

// 200 connections with a valid feed request that never read, and 40 that
// ask for a zero buffer: with the default slots they cannot fill them, and
// a new inlet gets samples within a second, every time, while every one of
// the 200 is still open.
TEST(LslOutlet, NeverReadingFeedsLeaveSlotsForARealInlet) {
  LslOutlet outlet(outlet_config("idle", 8, 250));
  const auto pusher = paced_pushes(outlet);
  std::vector<std::unique_ptr<Socket>> idle;
  for (int k = 0; k < 240; ++k) {
    idle.push_back(std::make_unique<Socket>(SOCK_STREAM));
    ASSERT_TRUE(idle.back()->connect(outlet.data_port()));
    idle.back()->send(feed_request(outlet.info(), k < 200 ? 10000 : 0));
  }
  ASSERT_TRUE(eventually([&] {
    return outlet.inlets().size() == 200 && outlet.counters().zero_buffer_feeds_closed == 40;
  }));
  expect_new_inlets_served_within_a_second(outlet);
  EXPECT_EQ(outlet.counters().inlets_refused, 0u);
  EXPECT_GE(outlet.inlets().size(), 200u);  // the idle ones are all still there
}

TEST(LslOutlet, AVanishedInletIsClosedAndPushNeverWaits) {
  auto config = outlet_config("vanished", 64, 1000);
  config.buffer_seconds = 1.0;
  config.stuck_inlet_seconds = 0.5;
  LslOutlet outlet(config);
  Socket gone(SOCK_STREAM);
  int small = 4096;  // so that the kernel's buffers cannot take it all
  ::setsockopt(gone.fd, SOL_SOCKET, SO_RCVBUF, &small, sizeof small);
  ASSERT_TRUE(gone.connect(outlet.data_port()));
  gone.send(feed_request(outlet.info()));
  ASSERT_TRUE(eventually([&] { return outlet.inlets().size() == 1; }));
  // Pushed as fast as possible into an inlet that never reads (push returns
  // every time), until the outlet gives up on it: once the kernel's buffers
  // are full its writes make no progress for stuck_inlet_seconds.
  std::vector<double> frame(64, 1.0);
  std::uint64_t pushed = 0;
  EXPECT_TRUE(eventually([&] {
    for (int i = 0; i < 1000; ++i, ++pushed) outlet.push(frame);
    return outlet.counters().inlets_disconnected == 1;
  }));
  EXPECT_TRUE(outlet.inlets().empty());
  EXPECT_EQ(outlet.counters().pushed, pushed);
}

TEST(LslOutlet, MarkersAreStringsCutAtCharacterBoundaries) {
  auto config = LslOutletConfig::markers("markers", "markers-source");
  config.lsl = test_config();
  config.max_string_bytes = 8;
  LslOutlet outlet(config);
  EXPECT_EQ(outlet.info().type, "Markers");
  EXPECT_EQ(outlet.info().nominal_srate, 0.0);
  Socket s(SOCK_STREAM);
  ASSERT_TRUE(s.connect(outlet.data_port()));
  s.send(feed_request(outlet.info()));
  ASSERT_TRUE(eventually([&] { return outlet.inlets().size() == 1; }));
  const auto head = lsl::answer_feed_request(lsl::parse_feed_request(feed_request(outlet.info())), outlet.info()).head;
  ASSERT_EQ(s.receive_exactly(head.size()), head);
  outlet.push_marker("trigger 1", 5.0);      // 9 bytes: cut to 8
  outlet.push_marker("gaps \xce\xbc\xce\xbc", 6.0);  // 9 bytes: cut before the second mu
  EXPECT_THROW(outlet.push(std::vector<double>{1.0}), std::invalid_argument);
  lsl::SampleDecoder decoder(lsl::ChannelFormat::string, 1, 0, false);
  std::vector<std::string> got;
  std::vector<double> stamps;
  while (got.size() < 4) {
    const auto part = s.receive();
    ASSERT_FALSE(part.empty());
    std::span<const std::uint8_t> input(reinterpret_cast<const std::uint8_t*>(part.data()), part.size());
    while (decoder.next(input)) {
      got.push_back(decoder.strings()[0]);
      stamps.push_back(decoder.timestamp());
    }
  }
  EXPECT_EQ(got[0], "10");  // the test patterns
  EXPECT_EQ(got[2], "trigger ");
  EXPECT_EQ(got[3], "gaps \xce\xbc");
  EXPECT_EQ(stamps[3], 6.0);
  EXPECT_EQ(outlet.counters().markers_truncated, 2u);
}

TEST(LslOutlet, ConfigurationErrorsNameTheField) {
  auto c = outlet_config("bad");
  c.channels.clear();
  EXPECT_THROW(LslOutlet{c}, std::invalid_argument);
  c = outlet_config("bad");
  c.channel_format = lsl::ChannelFormat::int16;
  try {
    LslOutlet outlet(c);
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_STREQ(e.what(), "LSL outlet 'bad': channel_format int16 is not served (double64, float32 or string)");
  }
  c = outlet_config("bad");
  c.nominal_srate = -1;
  EXPECT_THROW(LslOutlet{c}, std::invalid_argument);
}

TEST(LslResolver, FindsStreamsByNameTypeAndSession) {
  // A discovery port of this test's own: the unicast check below needs this
  // process to hold every socket on it (ctest -j runs other tests beside).
  auto config = test_config();
  config.multicast_port = 27571;
  auto config_a = outlet_config("resolve-a");
  config_a.lsl = config;
  LslOutlet a(config_a);
  auto config_b = outlet_config("resolve-b");
  config_b.type = "EMG";
  config_b.lsl = config;
  LslOutlet b(config_b);
  const LslResolver resolver(config);
  // KnownPeers: every outlet is found, though only one holds the discovery port's unicast.
  const auto all = resolver.resolve(resolver.session_query(), 1.0);
  std::vector<std::string> names;
  for (const auto& s : all) names.push_back(s.info.name);
  EXPECT_NE(std::find(names.begin(), names.end(), "resolve-a"), names.end());
  EXPECT_NE(std::find(names.begin(), names.end(), "resolve-b"), names.end());
  const auto by_type = resolver.resolve("type='EMG' and starts-with(name, 'resolve-')", 1.0, 1);
  ASSERT_EQ(by_type.size(), 1u);
  EXPECT_EQ(by_type[0].info.uid, b.info().uid);
  EXPECT_EQ(by_type[0].info.v4address, "127.0.0.1");
  EXPECT_THROW((void)resolver.resolve("name=", 0.1), std::invalid_argument);
  // Without KnownPeers a unicast query to the discovery port reaches one of
  // the two outlets' sockets there, which answers for both.
  auto no_peers = config;
  no_peers.known_peers.clear();
  const auto unicast = LslResolver(no_peers).resolve("starts-with(name, 'resolve-')", 1.0, 2);
  EXPECT_EQ(unicast.size(), 2u);
  // KnownPeers by host name; no discovery address: found on the port range only.
  auto by_name = config;
  by_name.known_peers = {"localhost"};
  by_name.addresses_override = {"127.0.0.2"};  // nobody listens there
  const auto via_peer = LslResolver(by_name).resolve("name='resolve-a'", 1.0, 1);
  ASSERT_EQ(via_peer.size(), 1u);
  EXPECT_EQ(via_peer[0].info.uid, a.info().uid);
  const auto full = fetch_fullinfo("127.0.0.1", a.data_port(), 2.0);
  EXPECT_EQ(full.channel_labels().size(), 3u);
  EXPECT_THROW(fetch_fullinfo("127.0.0.1", 1, 1.0), std::runtime_error);
}

TEST(LslInletSource, ReceivesAnOutletExactlyWithItsTimestamps) {
  LslOutlet outlet(outlet_config("inlet", 3, 500));
  LslInletSource source({.query = "name='inlet'", .lsl = test_config(), .resolve_timeout_seconds = 5});
  EXPECT_EQ(source.fs(), 500.0);
  ASSERT_EQ(source.channels().size(), 3u);
  EXPECT_EQ(source.channels()[0].label, "ch1");
  EXPECT_EQ(source.channels()[0].unit, "V");  // microvolts, delivered in volts
  EXPECT_EQ(source.channels()[1].unit, "");
  Collector got;
  std::jthread run([&](std::stop_token stop) { source.run(got, stop); });
  ASSERT_TRUE(eventually([&] { return outlet.inlets().size() == 1; }));
  constexpr std::uint64_t n = 1500;
  std::vector<double> frame(3);
  const double t0 = lsl::local_clock();
  for (std::uint64_t i = 0; i < n; ++i) {
    for (std::size_t c = 0; c < 3; ++c) frame[c] = value(i, c);
    outlet.push(frame, t0 + static_cast<double>(i) / 500);
  }
  ASSERT_TRUE(eventually([&] { return got.frames() == n; }));
  run.request_stop();
  run.join();
  for (std::uint64_t i = 0; i < n; ++i) {
    ASSERT_EQ(got.samples[i], i);
    EXPECT_EQ(std::bit_cast<std::uint64_t>(got.values[i][0]), std::bit_cast<std::uint64_t>(value(i, 0) * 1e-6));
    EXPECT_EQ(std::bit_cast<std::uint64_t>(got.values[i][1]), std::bit_cast<std::uint64_t>(value(i, 1)));
    // One host, one clock: the correction is the offset measured, within its round trip.
    EXPECT_NEAR(got.timestamps[i], t0 + static_cast<double>(i) / 500, std::max(1e-3, source.time_uncertainty()));
  }
  EXPECT_EQ(source.last_source_timestamp(), t0 + static_cast<double>(n - 1) / 500);
  EXPECT_TRUE(got.gaps.empty());
  EXPECT_EQ(source.counters().received.load(), n);
}

TEST(LslInletSource, RecoversARestartedOutletWithTheSameSourceId) {
  auto config = outlet_config("restart", 2, 200);
  auto outlet = std::make_unique<LslOutlet>(config);
  LslInletSource source({.query = "name='restart'", .lsl = test_config(), .resolve_timeout_seconds = 5, .watchdog_seconds = 1});
  Collector got;
  std::jthread run([&](std::stop_token stop) { source.run(got, stop); });
  ASSERT_TRUE(eventually([&] { return outlet->inlets().size() == 1; }));
  std::vector<double> frame{1, 2};
  for (int i = 0; i < 100; ++i) outlet->push(frame);
  ASSERT_TRUE(eventually([&] { return got.frames() == 100; }));
  const auto old_uid = outlet->info().uid;
  outlet.reset();  // the outlet vanishes
  std::this_thread::sleep_for(300ms);
  outlet = std::make_unique<LslOutlet>(config);  // a new uid, the same source_id
  EXPECT_NE(outlet->info().uid, old_uid);
  ASSERT_TRUE(eventually([&] { return outlet->inlets().size() == 1; }));
  frame = {3, 4};
  for (int i = 0; i < 100; ++i) outlet->push(frame);
  ASSERT_TRUE(eventually([&] { return got.frames() == 200; }));
  run.request_stop();
  run.join();
  ASSERT_EQ(got.gaps.size(), 1u);
  const auto& gap = got.gaps[0];
  EXPECT_EQ(gap.first, 100u);
  EXPECT_GE(gap.count, 1u);  // the outage at 200 Hz, however long it took
  EXPECT_NE(gap.reason.find("the outlet closed the connection"), std::string::npos) << gap.reason;
  EXPECT_EQ(got.samples[100], 100 + gap.count);  // the counter counts the lost samples
  EXPECT_EQ(got.values[100][1], 4.0);
  EXPECT_EQ(source.counters().reconnects.load(), 1u);
  EXPECT_EQ(source.counters().lost.load(), gap.count);
  std::string log;
  for (const auto& m : got.messages) log += m + "\n";
  EXPECT_NE(log.find("LSL: lost 'restart'"), std::string::npos) << log;
  EXPECT_NE(log.find("LSL: receiving 'restart'"), std::string::npos) << log;
}

// Issue 37: an outlet back under the same source_id with another channel
// count is not the stream: not used, and named once in the log.
TEST(LslInletSource, AnOutletBackWithAnotherShapeIsNamed) {
  auto config = outlet_config("reshaped", 2, 200);
  auto outlet = std::make_unique<LslOutlet>(config);
  LslInletSource source({.query = "name='reshaped'", .lsl = test_config(), .resolve_timeout_seconds = 5, .watchdog_seconds = 1});
  Collector got;
  std::jthread run([&](std::stop_token stop) { source.run(got, stop); });
  ASSERT_TRUE(eventually([&] { return outlet->inlets().size() == 1; }));
  outlet.reset();
  config.channels.push_back({"ch3", "microvolts", "EEG", {}});
  outlet = std::make_unique<LslOutlet>(config);  // the same source_id, 3 channels
  const auto named = [&] {
    for (const auto& m : got.message_list()) {
      if (m.find("the outlet of source_id reshaped-source is back as 'reshaped'") != std::string::npos &&
          m.find("3 channels") != std::string::npos && m.find("where the stream had 2 channels") != std::string::npos) {
        return true;
      }
    }
    return false;
  };
  EXPECT_TRUE(eventually(named, 15s));
  EXPECT_TRUE(outlet->inlets().empty());
  run.request_stop();
  run.join();
  std::size_t times = 0;
  for (const auto& m : got.messages) times += m.find("is back as") != std::string::npos;
  EXPECT_EQ(times, 1u);
}

TEST(LslInletSource, RefusesWhatCannotBeASource) {
  const auto error = [](LslInletConfig c) -> std::string {
    try {
      LslInletSource source(std::move(c));
    } catch (const std::exception& e) {
      return e.what();
    }
    return "(no error)";
  };
  auto markers = LslOutletConfig::markers("inlet-markers", "m");
  markers.lsl = test_config();
  LslOutlet m(markers);
  auto irregular = outlet_config("inlet-irregular", 1, 0);
  LslOutlet i(irregular);
  LslOutlet twin1(outlet_config("inlet-twin")), twin2(outlet_config("inlet-twin"));
  EXPECT_NE(error({.query = "name='inlet-markers'", .lsl = test_config()}).find("carries strings"), std::string::npos);
  EXPECT_NE(error({.query = "name='inlet-irregular'", .lsl = test_config()}).find("has an irregular rate (nominal_srate 0)"),
            std::string::npos);
  EXPECT_NE(error({.query = "name='inlet-twin'", .lsl = test_config()}).find("2 streams match name='inlet-twin'"), std::string::npos);
  EXPECT_NE(error({.query = "name='nobody'", .lsl = test_config(), .resolve_timeout_seconds = 0.5})
                .find("no stream matches name='nobody' within 0.5 s (scope machine"),
            std::string::npos);
  EXPECT_EQ(error({.query = "", .lsl = test_config()}), "LSL inlet: no query (for example name='MyAmp' or type='EEG')");
  EXPECT_EQ(error({.query = "name=", .lsl = test_config()}), "query: at column 6: unexpected end of the query");
}

namespace {

// An outlet that misbehaves on purpose: found and described properly, it
// answers its first feed with wrong test patterns, its second with five
// good samples and then a bad tag, its third properly. Its time service
// never answers.
class HostileOutlet {
 public:
  /// keeps_breaking: every feed instead sends 20 good samples, then a bad tag.
  explicit HostileOutlet(bool keeps_breaking = false) : keeps_breaking_(keeps_breaking) {
    info_.name = "hostile";
    info_.type = "EEG";
    info_.channel_count = 2;
    info_.nominal_srate = 100;
    info_.source_id = "hostile-src";
    info_.uid = "hostile-uid";
    info_.session_id = "default";
    info_.hostname = "fake";
    info_.created_at = 1;
    auto& channels = info_.desc.add("channels");
    channels.add("channel").add("label", "x");
    channels.add("channel").add("label", "y");
    info_.v4data_port = tcp_.bind_any();
    info_.v4service_port = silent_.bind_any();
    ::listen(tcp_.fd, 8);
    // On a port of the range, found through KnownPeers: the discovery port
    // may be another test's (ctest -j), and a unicast there reaches one socket.
    bool bound = false;
    for (std::uint16_t port = 26572; port < 26572 + 32 && !bound; ++port) {
      const auto a = Socket::loopback(port);
      bound = ::bind(responder_.fd, reinterpret_cast<const sockaddr*>(&a), sizeof a) == 0;
    }
    EXPECT_TRUE(bound);
    timeval tv{0, 100000};
    ::setsockopt(responder_.fd, SOL_SOCKET, SO_RCVTIMEO, &tv, sizeof tv);
    ::setsockopt(tcp_.fd, SOL_SOCKET, SO_RCVTIMEO, &tv, sizeof tv);
    discovery_ = std::jthread([this](std::stop_token stop) { answer_queries(stop); });
    service_ = std::jthread([this](std::stop_token stop) { serve(stop); });
  }

 private:
  void answer_queries(const std::stop_token& stop) {
    while (!stop.stop_requested()) {
      char buffer[65536];
      sockaddr_in from{};
      socklen_t n = sizeof from;
      const auto got = ::recvfrom(responder_.fd, buffer, sizeof buffer, 0, reinterpret_cast<sockaddr*>(&from), &n);
      if (got <= 0) continue;
      try {
        const auto q = lsl::parse_shortinfo_query(std::string_view(buffer, static_cast<std::size_t>(got)));
        if (!lsl::Query::parse(q.query).matches(lsl::info_tree(info_, true))) continue;  // other tests' queries (ctest -j)
        const auto reply = lsl::shortinfo_reply(q.query_id, lsl::info_xml(info_, false));
        from.sin_port = htons(q.return_port);
        ::sendto(responder_.fd, reply.data(), reply.size(), 0, reinterpret_cast<const sockaddr*>(&from), sizeof from);
      } catch (const std::exception&) {
      }
    }
  }

  void serve(const std::stop_token& stop) {
    int feeds = 0;
    std::vector<int> open;
    while (!stop.stop_requested()) {
      const int c = ::accept(tcp_.fd, nullptr, nullptr);
      if (c < 0) continue;
      std::string request;
      lsl::RequestScan scan;
      char buffer[4096];
      while (!(scan = lsl::scan_request(request)).complete) {
        const auto got = ::recv(c, buffer, sizeof buffer, 0);
        if (got <= 0) break;
        request.append(buffer, static_cast<std::size_t>(got));
      }
      std::string reply;
      if (scan.kind == lsl::RequestKind::fullinfo) {
        reply = lsl::info_xml(info_, true);
      } else if (scan.kind == lsl::RequestKind::streamfeed && keeps_breaking_) {
        reply = lsl::answer_feed_request(lsl::parse_feed_request(request), info_).head;
        const int feed = feeds++;
        const auto patterns = lsl::test_pattern_bytes(lsl::ChannelFormat::double64, 2);
        reply.append(patterns.begin(), patterns.end());
        std::vector<std::uint8_t> sample(lsl::numeric_sample_bytes(lsl::ChannelFormat::double64, 2));
        for (int i = 0; i < 20; ++i) {
          const double values[] = {static_cast<double>(feed), static_cast<double>(i)};
          lsl::encode_numeric_sample(lsl::ChannelFormat::double64, 500.0 + feed * 10 + i * 0.01, values, sample.data());
          reply.append(sample.begin(), sample.end());
        }
        reply += '\x07';  // neither tag 1 nor 2
      } else if (scan.kind == lsl::RequestKind::streamfeed) {
        reply = lsl::answer_feed_request(lsl::parse_feed_request(request), info_).head;
        const int feed = feeds++;
        const auto patterns = lsl::test_pattern_bytes(lsl::ChannelFormat::double64, feed == 0 ? 3 : 2);
        reply.append(patterns.begin(), patterns.end());
        const int samples = feed == 0 ? 0 : feed == 1 ? 5 : 100;
        std::vector<std::uint8_t> sample(lsl::numeric_sample_bytes(lsl::ChannelFormat::double64, 2));
        for (int i = 0; i < samples; ++i) {
          const double values[] = {static_cast<double>(feed), static_cast<double>(i)};
          lsl::encode_numeric_sample(lsl::ChannelFormat::double64, 500.0 + feed * 100 + i * 0.01, values, sample.data());
          reply.append(sample.begin(), sample.end());
        }
        if (feed == 1) reply += '\x07';  // neither tag 1 nor 2
        if (feed >= 2) {
          ::send(c, reply.data(), reply.size(), MSG_NOSIGNAL);
          open.push_back(c);  // kept open: the inlet reads on
          continue;
        }
      }
      ::send(c, reply.data(), reply.size(), MSG_NOSIGNAL);
      ::close(c);
    }
    for (const int c : open) ::close(c);
  }

  bool keeps_breaking_;
  lsl::StreamInfo info_;
  Socket responder_{SOCK_DGRAM}, silent_{SOCK_DGRAM}, tcp_{SOCK_STREAM};
  std::jthread discovery_, service_;
};

}  // namespace

TEST(LslInletSource, AHostileOutletCostsOnlyItsConnections) {
  HostileOutlet hostile;
  LslInletSource source({.query = "name='hostile'", .lsl = test_config(), .resolve_timeout_seconds = 5});
  EXPECT_EQ(source.channels()[1].label, "y");
  Collector got;
  std::jthread run([&](std::stop_token stop) { source.run(got, stop); });
  ASSERT_TRUE(eventually([&] { return got.frames() == 105; }, 40s)) << got.frames();
  run.request_stop();
  run.join();
  // Only the good samples, in order: five of the second feed, then the third's.
  for (std::size_t i = 0; i < 105; ++i) {
    EXPECT_EQ(got.values[i][0], i < 5 ? 1.0 : 2.0);
    EXPECT_EQ(got.values[i][1], static_cast<double>(i < 5 ? i : i - 5));
  }
  EXPECT_EQ(source.counters().malformed.load(), 1u);
  ASSERT_EQ(got.gaps.size(), 1u);  // the second feed's break; the first came before any sample
  // (Samples count from the connection's first, the two test patterns.)
  EXPECT_NE(got.gaps[0].reason.find("malformed data: sample 7: tag 7 is neither 1 nor 2"), std::string::npos) << got.gaps[0].reason;
  std::string log;
  for (const auto& m : got.messages) log += m + "\n";
  EXPECT_NE(log.find("test pattern: sample 1: tag 0 is neither 1 nor 2"), std::string::npos) << log;  // 3 channels' patterns, not 2
  EXPECT_EQ(log.find("0 samples lost"), std::string::npos) << log;  // no recovery news before any sample
  EXPECT_NE(log.find("does not answer: timestamps uncorrected"), std::string::npos) << log;
  EXPECT_EQ(source.time_correction(), 0.0);
}

// An outlet whose framing breaks on every connection: the first two breaks
// are outages bridged as usual; the third within 30 s names the framing as
// broken (status message, SourceCounters::broken), and the gaps after it
// are not bridgeable, so that no consumer fills them with held values.
TEST(LslInletSource, AnOutletWhoseFramingKeepsBreakingIsNamedAndNotBridged) {
  HostileOutlet hostile(true);
  LslInletSource source({.query = "name='hostile'", .lsl = test_config(), .resolve_timeout_seconds = 5,
                         .reconnect_seconds = 0.2});
  Collector got;
  std::jthread run([&](std::stop_token stop) { source.run(got, stop); });
  const auto gaps = [&] {
    std::lock_guard l(got.lock);
    return got.gaps;
  };
  ASSERT_TRUE(eventually([&] { return gaps().size() >= 4; }, 40s)) << gaps().size();
  run.request_stop();
  run.join();
  const auto g = gaps();
  EXPECT_TRUE(g[0].bridgeable && g[1].bridgeable);
  for (std::size_t k = 2; k < g.size(); ++k) {
    EXPECT_FALSE(g[k].bridgeable) << k;
    EXPECT_NE(g[k].reason.find("framing broken"), std::string::npos) << g[k].reason;
  }
  EXPECT_TRUE(source.counters().broken.load());
  EXPECT_GE(source.counters().malformed.load(), 4u);
  std::string log;
  for (const auto& m : got.message_list()) log += m + "\n";
  EXPECT_NE(log.find("the outlet's framing keeps breaking (3 malformed samples within 30 s)"), std::string::npos) << log;
}
