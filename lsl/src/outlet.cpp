#include "dnfkit/lsl/outlet.hpp"

#include <sys/eventfd.h>
#include <unistd.h>

#include <utility>  // before Boost 1.74 Asio, which uses std::exchange without it
#include <boost/asio.hpp>

#include <algorithm>
#include <array>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstring>
#include <list>
#include <mutex>
#include <random>
#include <stdexcept>
#include <thread>
#include <type_traits>
#include <unordered_map>

#include "dnfkit/lsl/protocol.hpp"
#include "dnfkit/lsl/query.hpp"
#include "asio_support.hpp"

namespace dnfkit::lsl {

namespace {

using namespace detail;  // the Asio aliases, Clock and seconds() (asio_support.hpp)

// Handshake connections waiting for their request, at most; the oldest is
// closed to make room (a peer that connects and says nothing cannot lock
// the inlets out).
constexpr std::size_t kMaxPendingRequests = 64;
// Replies in flight on a UDP socket; past it queries go unanswered (a flood
// costs bounded memory).
constexpr std::size_t kMaxPendingReplies = 256;
constexpr std::size_t kQueryCacheEntries = 256;
// Bytes gathered from the ring for one write to an inlet.
constexpr std::size_t kWriteBatch = 256 * 1024;

// The samples of all inlets: one producer (push) writes slot after slot and
// never waits; each inlet reads from its own position on the server thread.
// A seqlock per slot (sequence odd while written, 2 * index + 2 when done;
// data as relaxed atomic words) tells a reader whether what it copied was
// overwritten meanwhile, without a lock and without data races.
class SampleRing {
 public:
  SampleRing(std::size_t capacity, std::size_t max_bytes)
      : mask_(capacity - 1),
        stride_(1 + (max_bytes + 7) / 8),
        max_bytes_(max_bytes),
        sequence_(capacity),
        words_(capacity * stride_) {}

  [[nodiscard]] std::size_t capacity() const noexcept { return mask_ + 1; }
  [[nodiscard]] std::uint64_t head() const noexcept { return head_.load(); }

  void write(std::span<const std::uint8_t> bytes) noexcept {
    const std::uint64_t index = head_.load(std::memory_order_relaxed);
    const std::size_t slot = index & mask_;
    auto& sequence = sequence_[slot];
    sequence.store(2 * index + 1, std::memory_order_relaxed);
    std::atomic_thread_fence(std::memory_order_release);
    std::atomic<std::uint64_t>* words = &words_[slot * stride_];
    words[0].store(bytes.size(), std::memory_order_relaxed);
    for (std::size_t i = 0, w = 1; i < bytes.size(); i += 8, ++w) {
      std::uint64_t word = 0;
      std::memcpy(&word, bytes.data() + i, std::min<std::size_t>(8, bytes.size() - i));
      words[w].store(word, std::memory_order_relaxed);
    }
    sequence.store(2 * index + 2, std::memory_order_release);
    head_.store(index + 1);  // seq_cst: ordered before the wake-up flag (see wake())
  }

  /// Appends sample `index` to `out`; false (out unchanged) when it was
  /// overwritten before or during the copy.
  bool read(std::uint64_t index, std::vector<std::uint8_t>& out) const {
    const std::size_t slot = index & mask_;
    const auto& sequence = sequence_[slot];
    const std::uint64_t before = sequence.load(std::memory_order_acquire);
    if (before != 2 * index + 2) return false;
    const std::atomic<std::uint64_t>* words = &words_[slot * stride_];
    const auto size = static_cast<std::size_t>(std::min<std::uint64_t>(words[0].load(std::memory_order_relaxed), max_bytes_));
    const auto start = out.size();
    out.resize(start + size);
    for (std::size_t i = 0, w = 1; i < size; i += 8, ++w) {
      const std::uint64_t word = words[w].load(std::memory_order_relaxed);
      std::memcpy(out.data() + start + i, &word, std::min<std::size_t>(8, size - i));
    }
    std::atomic_thread_fence(std::memory_order_acquire);
    if (sequence.load(std::memory_order_relaxed) != before) {
      out.resize(start);
      return false;
    }
    return true;
  }

 private:
  std::size_t mask_, stride_, max_bytes_;
  std::vector<std::atomic<std::uint64_t>> sequence_;
  std::vector<std::atomic<std::uint64_t>> words_;
  std::atomic<std::uint64_t> head_{0};
};

std::size_t power_of_two_at_least(std::size_t n) {
  std::size_t p = 1;
  while (p < n) p <<= 1;
  return p;
}

std::string random_uid() {
  std::random_device device;
  std::mt19937_64 rng((std::uint64_t{device()} << 32) ^ device());
  const std::uint64_t a = rng(), b = rng();
  char text[40];
  // A version-4 UUID, as liblsl's uids are.
  std::snprintf(text, sizeof text, "%08x-%04x-4%03x-%04x-%012llx", static_cast<unsigned>(a >> 32),
                static_cast<unsigned>((a >> 16) & 0xffff), static_cast<unsigned>(a & 0xfff),
                static_cast<unsigned>(0x8000 | ((b >> 48) & 0x3fff)), static_cast<unsigned long long>(b & 0xffffffffffffULL));
  return text;
}

std::string host_name() {
  char name[256] = {};
  if (::gethostname(name, sizeof name - 1) != 0) return "localhost";
  return name;
}

// The longest prefix of `s` of at most `bytes` that ends on a UTF-8 character boundary.
std::string_view utf8_prefix(std::string_view s, std::size_t bytes) {
  if (s.size() <= bytes) return s;
  std::size_t n = bytes;
  while (n > 0 && (static_cast<unsigned char>(s[n]) & 0xc0) == 0x80) --n;
  return s.substr(0, n);
}

std::string endpoint_text(const tcp::endpoint& e) { return e.address().to_string() + ":" + std::to_string(e.port()); }

}  // namespace

// The outlets of this process, for the discovery responders (see
// handle_datagram). An outlet leaves it before it is destroyed; the lock
// keeps it alive while another outlet's responder asks it.
struct LslOutlet::Registry {
  std::mutex lock;
  std::vector<Impl*> outlets;
};

namespace {

LslOutlet::Registry& responders() {
  static LslOutlet::Registry registry;
  return registry;
}

}  // namespace

void LslOutletConfig::validate() const {
  if (name.empty()) throw std::invalid_argument("LSL outlet: the stream needs a name");
  if (channels.empty()) throw std::invalid_argument("LSL outlet '" + name + "': no channels");
  if (channels.size() > lsl::kMaxChannels) throw std::invalid_argument("LSL outlet '" + name + "': more than 65536 channels");
  if (channel_format != lsl::ChannelFormat::double64 && channel_format != lsl::ChannelFormat::float32 &&
      channel_format != lsl::ChannelFormat::string) {
    throw std::invalid_argument("LSL outlet '" + name + "': channel_format " + std::string(lsl::to_string(channel_format)) +
                                " is not served (double64, float32 or string)");
  }
  if (!(nominal_srate >= 0) || !std::isfinite(nominal_srate)) {
    throw std::invalid_argument("LSL outlet '" + name + "': nominal_srate must be >= 0 (0: irregular)");
  }
  if (!(buffer_seconds > 0) || buffer_seconds > 3600) throw std::invalid_argument("LSL outlet: buffer_seconds must be in (0, 3600]");
  if (!(stuck_inlet_seconds > 0)) throw std::invalid_argument("LSL outlet: stuck_inlet_seconds must be > 0");
  if (!(send_buffer_seconds > 0)) throw std::invalid_argument("LSL outlet: send_buffer_seconds must be > 0");
  if (!(request_seconds > 0)) throw std::invalid_argument("LSL outlet: request_seconds must be > 0");
  if (max_inlets == 0) throw std::invalid_argument("LSL outlet: max_inlets must be >= 1");
  if (channel_format == lsl::ChannelFormat::string && (max_string_bytes == 0 || max_string_bytes > (1u << 20))) {
    throw std::invalid_argument("LSL outlet: max_string_bytes must be in 1..1048576");
  }
}

LslOutletConfig LslOutletConfig::markers(std::string name, std::string source_id) {
  LslOutletConfig c;
  c.name = std::move(name);
  c.type = "Markers";
  c.channel_format = lsl::ChannelFormat::string;
  c.nominal_srate = 0;
  c.source_id = std::move(source_id);
  c.channels = {{.label = "marker", .type = "Marker"}};
  return c;
}

struct LslOutlet::Impl {
  struct Feed;
  struct Request;

  LslOutletConfig config;
  lsl::StreamInfo info;
  std::string fullinfo_xml, shortinfo_xml;
  lsl::XmlNode full_tree;  // what queries are evaluated on
  std::vector<std::uint8_t> test_patterns;
  std::size_t ring_limit;  // the most samples an inlet may lag
  std::size_t send_buffer_bytes;
  SampleRing ring;
  // The producer's own: one sample's bytes, the strings cut to size.
  std::vector<std::uint8_t> scratch;
  std::vector<std::string_view> string_scratch;

  asio::io_context io;
  udp::socket responder{io}, service{io};
  tcp::acceptor acceptor{io};
  int wake_fd = -1;
  asio::posix::stream_descriptor wake{io};
  std::atomic<bool> wake_pending{false};
  asio::steady_timer housekeeping{io};
  struct Receiver {
    udp::socket* socket;
    bool service;
    std::array<char, lsl::kMaxDatagram> buffer{};
    udp::endpoint sender;
    std::size_t pending_replies = 0;
  };
  std::unique_ptr<Receiver> responder_rx, service_rx;
  std::list<std::shared_ptr<Request>> requests;
  mutable std::mutex feeds_mutex;  // the list only; push() never takes it
  std::list<std::shared_ptr<Feed>> feeds;
  std::mutex query_mutex;  // the cache and the recent answers: other outlets' responders ask too
  std::unordered_map<std::string, bool> query_cache;
  std::vector<std::pair<std::string, Clock::time_point>> recent_answers;
  udp::endpoint responder_endpoint;  // where this outlet's responder is bound

  std::atomic<std::uint64_t> pushed{0}, queries_answered{0}, probes_answered{0}, datagrams_rejected{0},
      requests_rejected{0}, inlets_connected{0}, inlets_disconnected{0}, inlets_refused{0}, zero_buffer_feeds_closed{0},
      samples_dropped{0}, markers_truncated{0};
  std::thread thread;

  explicit Impl(LslOutletConfig c);
  ~Impl();

  void build_info();
  void open_sockets();
  void start();

  void wake_server() noexcept {
    // After the ring's head (both seq_cst): a server that clears the flag
    // and then reads the head sees this sample, or gets this wake-up.
    if (!wake_pending.exchange(true)) {
      const std::uint64_t one = 1;
      [[maybe_unused]] const auto written = ::write(wake_fd, &one, sizeof one);
    }
  }

  void arm_wake();
  void arm_housekeeping();
  void receive(Receiver& rx);
  void handle_datagram(Receiver& rx, std::string_view datagram, double arrival);
  void send_datagram(Receiver& rx, std::string bytes, const udp::endpoint& to);
  bool matches(const std::string& query);
  /// True when this outlet has not answered this query of this resolver in
  /// the last 100 ms: every socket on the discovery port gets a copy of a
  /// multicast query, and each answers for every outlet of the process.
  bool first_answer(const std::string& key);
  void accept();
  void read_request(const std::shared_ptr<Request>& r);
  void drop_request(const std::shared_ptr<Request>& r, bool rejected);
  void handle_request(const std::shared_ptr<Request>& r, std::size_t size, lsl::RequestKind kind);
  void watch_feed(const std::shared_ptr<Feed>& f);
  void start_feed(const std::shared_ptr<Request>& r, const lsl::FeedRequest& request, std::string head);
  void close_feed(const std::shared_ptr<Feed>& f);
  void fill(const std::shared_ptr<Feed>& f);
  void write_some(const std::shared_ptr<Feed>& f);
  void service_feeds();
};

// A connection until its request is complete.
struct LslOutlet::Impl::Request : std::enable_shared_from_this<Request> {
  tcp::socket socket;
  asio::steady_timer deadline;
  std::string received;
  std::array<char, 4096> chunk{};
  std::shared_ptr<const std::string> reply;
  bool done = false;  // answered or closed: no longer in `requests`
  explicit Request(tcp::socket s) : socket(std::move(s)), deadline(socket.get_executor()) {}
};

// An inlet receiving the data feed.
struct LslOutlet::Impl::Feed : std::enable_shared_from_this<Feed> {
  tcp::socket socket;
  std::string peer;
  std::atomic<std::uint64_t> next{0};  // the ring index it reads next
  std::uint64_t limit = 0;             // the most samples it may lag; 0: no data (Max-Buffer-Length 0)
  std::vector<std::uint8_t> out;
  std::size_t offset = 0, batch_samples = 0;
  bool writing = false, closed = false;
  Clock::time_point last_progress = Clock::now();
  std::atomic<std::uint64_t> sent{0}, dropped{0};
  std::array<char, 512> discard{};
  explicit Feed(tcp::socket s) : socket(std::move(s)) {}
};

LslOutlet::Impl::Impl(LslOutletConfig c)
    : config((c.validate(), std::move(c))),
      ring_limit(config.nominal_srate > 0 ? std::max<std::size_t>(64, static_cast<std::size_t>(std::ceil(config.buffer_seconds * config.nominal_srate)))
                                          : 1024),  // markers: a few a second
      // A margin of an eighth past the limit, so that a reader at the limit
      // is rarely overtaken while it copies.
      ring(power_of_two_at_least(ring_limit + ring_limit / 8 + 1),
           config.channel_format == lsl::ChannelFormat::string
               ? 9 + config.channels.size() * 9 + config.max_string_bytes
               : lsl::numeric_sample_bytes(config.channel_format, static_cast<std::uint32_t>(config.channels.size()))) {
  const double bytes_per_second = config.nominal_srate * static_cast<double>(lsl::numeric_sample_bytes(config.channel_format, static_cast<std::uint32_t>(config.channels.size())));
  send_buffer_bytes = static_cast<std::size_t>(std::clamp(config.send_buffer_seconds * bytes_per_second, 65536.0, 4194304.0));
  if (config.channel_format == lsl::ChannelFormat::string) {
    scratch.reserve(9 + config.channels.size() * 9 + config.max_string_bytes);
    string_scratch.resize(config.channels.size());
  } else {
    scratch.resize(lsl::numeric_sample_bytes(config.channel_format, static_cast<std::uint32_t>(config.channels.size())));
  }
  wake_fd = ::eventfd(0, EFD_NONBLOCK | EFD_CLOEXEC);
  if (wake_fd < 0) throw std::runtime_error(std::string("LSL outlet: eventfd: ") + std::strerror(errno));
  wake.assign(wake_fd);
  open_sockets();
  build_info();
  test_patterns = lsl::test_pattern_bytes(config.channel_format, info.channel_count);
  responder_endpoint = responder.local_endpoint();
  start();
  auto& registry = responders();
  std::lock_guard lock(registry.lock);
  registry.outlets.push_back(this);
}

LslOutlet::Impl::~Impl() {
  {
    auto& registry = responders();
    std::lock_guard lock(registry.lock);
    std::erase(registry.outlets, this);
  }
  io.stop();
  if (thread.joinable()) thread.join();
}

void LslOutlet::Impl::build_info() {
  info.name = config.name;
  info.type = config.type;
  info.channel_count = static_cast<std::uint32_t>(config.channels.size());
  info.channel_format = config.channel_format;
  info.source_id = config.source_id;
  info.nominal_srate = config.nominal_srate;
  info.version = 1.10;
  info.created_at = lsl::local_clock();
  info.uid = random_uid();
  info.session_id = config.lsl.session_id;
  info.hostname = config.hostname.empty() ? host_name() : config.hostname;
  info.v4data_port = acceptor.local_endpoint().port();
  info.v4service_port = service.local_endpoint().port();
  lsl::XmlNode& channels = info.desc.add("channels");
  for (const auto& ch : config.channels) {
    lsl::XmlNode& c = channels.add("channel");
    c.add("label", ch.label);
    c.add("unit", ch.unit);
    c.add("type", ch.type);
    for (const auto& e : ch.extra) c.children.push_back(e);
  }
  for (const auto& e : config.desc) info.desc.children.push_back(e);
  full_tree = lsl::info_tree(info, true);
  fullinfo_xml = lsl::write_xml(full_tree);
  shortinfo_xml = lsl::info_xml(info, false);
}

void LslOutlet::Impl::open_sockets() {
  const auto& lsl_config = config.lsl;
  const auto any = asio::ip::address_v4::any();
  const auto loopback = asio::ip::address_v4::loopback();
  const asio::ip::address_v4 bind_address = config.loopback_only ? loopback : any;
  // The first free port of the range, then (if allowed) any.
  const auto bind_in_range = [&](auto& socket, auto protocol, const char* what) {
    using Endpoint = typename std::decay_t<decltype(socket)>::endpoint_type;
    boost::system::error_code ec;
    const bool reuse = std::is_same_v<std::decay_t<decltype(socket)>, tcp::acceptor>;
    for (std::uint32_t p = lsl_config.base_port; p < std::uint32_t{lsl_config.base_port} + lsl_config.port_range; ++p) {
      socket.open(protocol);
      if (reuse) socket.set_option(asio::socket_base::reuse_address(true));
      socket.bind(Endpoint(bind_address, static_cast<std::uint16_t>(p)), ec);
      if (!ec) return;
      socket.close();
    }
    if (lsl_config.allow_random_ports) {
      socket.open(protocol);
      socket.bind(Endpoint(bind_address, 0), ec);
      if (!ec) return;
      socket.close();
    }
    throw std::runtime_error("LSL outlet '" + config.name + "': no free " + what + " port in " +
                             std::to_string(lsl_config.base_port) + ".." +
                             std::to_string(lsl_config.base_port + lsl_config.port_range - 1) +
                             (lsl_config.allow_random_ports ? " nor elsewhere" : " (AllowRandomPorts is off)"));
  };
  // TCP with SO_REUSEADDR: on Linux a port whose old connections linger in
  // TIME_WAIT is free again, and a port another socket listens on is not.
  // (UDP without: there it would let two outlets share a service port.)
  bind_in_range(acceptor, tcp::v4(), "TCP");
  acceptor.listen(asio::socket_base::max_listen_connections);
  bind_in_range(service, udp::v4(), "UDP service");

  responder.open(udp::v4());
  responder.set_option(asio::socket_base::reuse_address(true));
  asio::ip::address_v4 listen = bind_address;
  if (!config.loopback_only && !lsl_config.listen_address.empty()) listen = asio::ip::make_address_v4(lsl_config.listen_address);
  boost::system::error_code ec;
  responder.bind(udp::endpoint(listen, lsl_config.multicast_port), ec);
  if (ec) {
    throw std::runtime_error("LSL outlet '" + config.name + "': cannot bind the discovery port " + listen.to_string() + ":" +
                             std::to_string(lsl_config.multicast_port) + ": " + ec.message() +
                             " (a program holding it must set SO_REUSEADDR, as liblsl does)");
  }
  if (!config.loopback_only) {
    for (const auto& a : lsl_config.discovery_addresses()) {
      boost::system::error_code parse_error;
      const auto group = asio::ip::make_address_v4(a, parse_error);
      if (parse_error || !group.is_multicast()) continue;
      if (lsl_config.interfaces.empty()) {
        responder.set_option(asio::ip::multicast::join_group(group), ec);
      } else {
        for (const auto& i : lsl_config.interfaces) {
          responder.set_option(asio::ip::multicast::join_group(group, asio::ip::make_address_v4(i, parse_error)), ec);
        }
      }
      // A group that cannot be joined on an interface (no multicast there)
      // leaves the others; unicast and KnownPeers still find the outlet.
    }
  }
}

void LslOutlet::Impl::start() {
  responder_rx = std::make_unique<Receiver>(Receiver{.socket = &responder, .service = false});
  service_rx = std::make_unique<Receiver>(Receiver{.socket = &service, .service = true});
  receive(*responder_rx);
  receive(*service_rx);
  accept();
  arm_wake();
  arm_housekeeping();
  thread = std::thread([this] {
    for (;;) {
      try {
        io.run();
        return;
      } catch (const std::exception&) {
        // A handler's failure (out of memory) costs its connection, not the outlet.
        requests_rejected.fetch_add(1, std::memory_order_relaxed);
      }
    }
  });
}

// UDP --------------------------------------------------------------------------

void LslOutlet::Impl::receive(Receiver& rx) {
  rx.socket->async_receive_from(asio::buffer(rx.buffer), rx.sender, [this, &rx](const boost::system::error_code& ec, std::size_t n) {
    if (ec == asio::error::operation_aborted) return;
    const double arrival = lsl::local_clock();
    if (!ec) handle_datagram(rx, std::string_view(rx.buffer.data(), n), arrival);
    receive(rx);
  });
}

bool LslOutlet::Impl::matches(const std::string& query) {
  std::lock_guard lock(query_mutex);
  if (const auto found = query_cache.find(query); found != query_cache.end()) return found->second;
  bool result = false;
  try {
    result = lsl::Query::parse(query).matches(full_tree);
  } catch (const std::invalid_argument&) {
    datagrams_rejected.fetch_add(1, std::memory_order_relaxed);  // unparsable: matches nothing, as in liblsl
  }
  if (query_cache.size() >= kQueryCacheEntries) query_cache.clear();
  query_cache.emplace(query, result);
  return result;
}

bool LslOutlet::Impl::first_answer(const std::string& key) {
  const auto now = Clock::now();
  std::lock_guard lock(query_mutex);
  std::erase_if(recent_answers, [&](const auto& a) { return now - a.second > std::chrono::milliseconds(100); });
  for (const auto& a : recent_answers) {
    if (a.first == key) return false;
  }
  if (recent_answers.size() < 256) recent_answers.emplace_back(key, now);
  return true;
}

void LslOutlet::Impl::handle_datagram(Receiver& rx, std::string_view datagram, double arrival) {
  try {
    switch (lsl::datagram_kind(datagram)) {
      case lsl::DatagramKind::shortinfo: {
        const auto q = lsl::parse_shortinfo_query(datagram);
        const udp::endpoint reply_to(rx.sender.address(), q.return_port);
        const std::string key = q.query_id + " " + rx.sender.address().to_string() + ":" + std::to_string(q.return_port);
        // A unicast query to the discovery port reaches only one of the
        // sockets bound there (SO_REUSEADDR): that one answers for every
        // outlet of this process bound there (dnfkitd's data and markers).
        std::vector<std::string> replies;
        const auto answer = [&](Impl& outlet) {
          if (!outlet.first_answer(key) || !outlet.matches(q.query)) return;
          replies.push_back(lsl::shortinfo_reply(q.query_id, outlet.shortinfo_xml));
          outlet.queries_answered.fetch_add(1, std::memory_order_relaxed);
        };
        if (rx.service) {
          answer(*this);
        } else {
          auto& registry = responders();
          std::lock_guard lock(registry.lock);
          for (Impl* outlet : registry.outlets) {
            if (outlet->responder_endpoint == responder_endpoint) answer(*outlet);
          }
        }
        for (auto& reply : replies) send_datagram(rx, std::move(reply), reply_to);
        return;
      }
      case lsl::DatagramKind::timedata: {
        if (!rx.service) break;  // as liblsl: the service socket keeps the time
        const auto probe = lsl::parse_time_probe(datagram);
        probes_answered.fetch_add(1, std::memory_order_relaxed);
        send_datagram(rx, lsl::time_probe_reply(probe, arrival, lsl::local_clock()), rx.sender);
        return;
      }
      case lsl::DatagramKind::unknown: break;
    }
  } catch (const std::runtime_error&) {
  }
  datagrams_rejected.fetch_add(1, std::memory_order_relaxed);
}

void LslOutlet::Impl::send_datagram(Receiver& rx, std::string bytes, const udp::endpoint& to) {
  if (rx.pending_replies >= kMaxPendingReplies) return;
  ++rx.pending_replies;
  auto message = std::make_shared<const std::string>(std::move(bytes));
  rx.socket->async_send_to(asio::buffer(*message), to, [&rx, message](const boost::system::error_code&, std::size_t) {
    --rx.pending_replies;  // a reply that cannot be sent is the querier's loss
  });
}

// TCP ----------------------------------------------------------------------------

void LslOutlet::Impl::accept() {
  acceptor.async_accept([this](const boost::system::error_code& ec, tcp::socket socket) {
    if (ec == asio::error::operation_aborted) return;
    if (!ec) {
      if (requests.size() >= kMaxPendingRequests) {
        auto oldest = requests.front();
        requests.pop_front();
        oldest->done = true;
        boost::system::error_code ignored;
        oldest->socket.close(ignored);
        requests_rejected.fetch_add(1, std::memory_order_relaxed);
      }
      auto r = std::make_shared<Request>(std::move(socket));
      requests.push_back(r);
      r->deadline.expires_after(seconds(config.request_seconds));
      r->deadline.async_wait([this, r](const boost::system::error_code& e) {
        if (e || r->done) return;
        r->done = true;
        requests.remove(r);
        requests_rejected.fetch_add(1, std::memory_order_relaxed);
        boost::system::error_code ignored;
        r->socket.close(ignored);
      });
      read_request(r);
    }
    accept();
  });
}

// Reads until the request is complete, then answers it.
void LslOutlet::Impl::read_request(const std::shared_ptr<Request>& r) {
  r->socket.async_read_some(asio::buffer(r->chunk), [this, r](const boost::system::error_code& e, std::size_t n) {
    if (r->done) return;
    if (e) return drop_request(r, false);
    r->received.append(r->chunk.data(), n);
    lsl::RequestScan scan;
    try {
      scan = lsl::scan_request(r->received);
    } catch (const std::runtime_error&) {
      return drop_request(r, true);
    }
    if (!scan.complete) return read_request(r);
    r->done = true;
    requests.remove(r);
    r->deadline.cancel();
    handle_request(r, scan.size, scan.kind);
  });
}

void LslOutlet::Impl::drop_request(const std::shared_ptr<Request>& r, bool rejected) {
  r->done = true;
  requests.remove(r);
  r->deadline.cancel();
  if (rejected) requests_rejected.fetch_add(1, std::memory_order_relaxed);
  boost::system::error_code ignored;
  r->socket.close(ignored);
}

void LslOutlet::Impl::handle_request(const std::shared_ptr<Request>& r, std::size_t size, lsl::RequestKind kind) {
  const std::string_view request(r->received.data(), size);
  // Writes `reply` and closes (the fullinfo's reader waits for the close).
  const auto answer_and_close = [this, r](std::string reply) {
    r->reply = std::make_shared<const std::string>(std::move(reply));
    r->deadline.expires_after(seconds(config.stuck_inlet_seconds));
    r->deadline.async_wait([r](const boost::system::error_code& e) {
      if (e) return;
      boost::system::error_code ignored;
      r->socket.close(ignored);
    });
    asio::async_write(r->socket, asio::buffer(*r->reply), [r](const boost::system::error_code&, std::size_t) {
      boost::system::error_code ignored;
      r->socket.shutdown(tcp::socket::shutdown_both, ignored);
      r->socket.close(ignored);
      r->deadline.cancel();
    });
  };
  const auto close = [this, r] {
    requests_rejected.fetch_add(1, std::memory_order_relaxed);
    boost::system::error_code ignored;
    r->socket.close(ignored);
  };
  switch (kind) {
    case lsl::RequestKind::fullinfo: return answer_and_close(fullinfo_xml);
    case lsl::RequestKind::shortinfo: {
      auto rest = request.substr(request.find('\n') + 1);
      auto query = rest.substr(0, rest.find('\n'));
      while (!query.empty() && (query.back() == '\r' || query.back() == ' ')) query.remove_suffix(1);
      if (matches(std::string(query))) return answer_and_close(shortinfo_xml);
      return close();
    }
    case lsl::RequestKind::streamfeed_100:  // protocol 1.00's archive format is not spoken
    case lsl::RequestKind::unknown: return close();
    case lsl::RequestKind::streamfeed: break;
  }
  lsl::FeedRequest feed;
  try {
    feed = lsl::parse_feed_request(request);
  } catch (const std::runtime_error&) {
    requests_rejected.fetch_add(1, std::memory_order_relaxed);
    return answer_and_close("LSL/110 400 Bad Request");
  }
  auto answer = lsl::answer_feed_request(feed, info);
  if (!answer.accepted) {
    requests_rejected.fetch_add(1, std::memory_order_relaxed);
    return answer_and_close(std::move(answer.head));
  }
  std::size_t connected = 0;
  {
    std::lock_guard lock(feeds_mutex);
    connected = feeds.size();
  }
  if (connected >= config.max_inlets) {
    inlets_refused.fetch_add(1, std::memory_order_relaxed);
    return answer_and_close("LSL/110 503 Service Unavailable");
  }
  start_feed(r, feed, std::move(answer.head));
}

void LslOutlet::Impl::start_feed(const std::shared_ptr<Request>& r, const lsl::FeedRequest& request, std::string head) {
  auto f = std::make_shared<Feed>(std::move(r->socket));
  boost::system::error_code ec;
  f->socket.set_option(tcp::no_delay(true), ec);
  f->socket.set_option(asio::socket_base::send_buffer_size(static_cast<int>(send_buffer_bytes)), ec);
  const auto remote = f->socket.remote_endpoint(ec);
  f->peer = ec ? std::string("?") : endpoint_text(remote);
  f->limit = std::min<std::uint64_t>(request.max_buffer_length, ring_limit);
  // Only samples pushed from now on: no history.
  f->next.store(ring.head());
  f->out.reserve(kWriteBatch + lsl::kMaxDatagram);
  f->out.assign(head.begin(), head.end());
  f->out.insert(f->out.end(), test_patterns.begin(), test_patterns.end());
  {
    std::lock_guard lock(feeds_mutex);
    feeds.push_back(f);
  }
  inlets_connected.fetch_add(1, std::memory_order_relaxed);
  watch_feed(f);
  f->writing = true;
  f->offset = 0;
  f->batch_samples = 0;
  f->last_progress = Clock::now();
  write_some(f);
}

// The inlet sends nothing more; a read tells at once when it closes.
void LslOutlet::Impl::watch_feed(const std::shared_ptr<Feed>& f) {
  f->socket.async_read_some(asio::buffer(f->discard), [this, f](const boost::system::error_code& e, std::size_t) {
    if (f->closed) return;
    if (e) return close_feed(f);
    watch_feed(f);
  });
}

void LslOutlet::Impl::close_feed(const std::shared_ptr<Feed>& f) {
  if (f->closed) return;
  f->closed = true;
  boost::system::error_code ignored;
  f->socket.close(ignored);
  std::lock_guard lock(feeds_mutex);
  feeds.remove(f);
}

void LslOutlet::Impl::write_some(const std::shared_ptr<Feed>& f) {
  f->socket.async_write_some(asio::buffer(f->out.data() + f->offset, f->out.size() - f->offset),
                             [this, f](const boost::system::error_code& e, std::size_t n) {
                               if (f->closed) return;
                               if (e) {
                                 close_feed(f);
                                 return;
                               }
                               f->offset += n;
                               if (n > 0) f->last_progress = Clock::now();
                               if (f->offset < f->out.size()) {
                                 write_some(f);
                                 return;
                               }
                               f->sent.fetch_add(f->batch_samples, std::memory_order_relaxed);
                               f->writing = false;
                               fill(f);
                             });
}

void LslOutlet::Impl::fill(const std::shared_ptr<Feed>& f) {
  if (f->closed || f->writing) return;
  if (f->limit == 0) {
    // Asked for no data (Max-Buffer-Length 0): the header was all it gets.
    close_feed(f);
    zero_buffer_feeds_closed.fetch_add(1, std::memory_order_relaxed);
    return;
  }
  f->out.clear();
  f->offset = 0;
  f->batch_samples = 0;
  std::uint64_t next = f->next.load(std::memory_order_relaxed);
  while (f->out.size() < kWriteBatch) {
    const std::uint64_t head = ring.head();
    if (next >= head) break;
    if (head - next > f->limit) {
      // Fallen behind: the oldest samples go, as in liblsl's inlet queue.
      const std::uint64_t skipped = head - next - f->limit;
      f->dropped.fetch_add(skipped, std::memory_order_relaxed);
      samples_dropped.fetch_add(skipped, std::memory_order_relaxed);
      next += skipped;
    }
    if (ring.read(next, f->out)) {
      ++next;
      ++f->batch_samples;
    } else {
      // Overwritten while this inlet lagged at the limit: count it and go on
      // with the next one still there.
      f->dropped.fetch_add(1, std::memory_order_relaxed);
      samples_dropped.fetch_add(1, std::memory_order_relaxed);
      ++next;
    }
  }
  f->next.store(next, std::memory_order_relaxed);
  if (f->out.empty()) return;
  f->writing = true;
  write_some(f);
}

void LslOutlet::Impl::service_feeds() {
  std::vector<std::shared_ptr<Feed>> now;
  {
    std::lock_guard lock(feeds_mutex);
    now.assign(feeds.begin(), feeds.end());
  }
  for (const auto& f : now) fill(f);
}

void LslOutlet::Impl::arm_wake() {
  wake.async_wait(asio::posix::descriptor_base::wait_read, [this](const boost::system::error_code& ec) {
    if (ec == asio::error::operation_aborted) return;
    std::uint64_t count = 0;
    [[maybe_unused]] const auto n = ::read(wake_fd, &count, sizeof count);
    wake_pending.store(false);
    service_feeds();
    arm_wake();
  });
}

void LslOutlet::Impl::arm_housekeeping() {
  housekeeping.expires_after(std::chrono::milliseconds(250));
  housekeeping.async_wait([this](const boost::system::error_code& ec) {
    if (ec) return;
    const auto stuck = std::chrono::duration<double>(config.stuck_inlet_seconds);
    const auto now = Clock::now();
    std::vector<std::shared_ptr<Feed>> all;
    {
      std::lock_guard lock(feeds_mutex);
      all.assign(feeds.begin(), feeds.end());
    }
    for (const auto& f : all) {
      if (f->writing && now - f->last_progress > stuck) {
        close_feed(f);
        inlets_disconnected.fetch_add(1, std::memory_order_relaxed);
      } else {
        fill(f);  // a wake-up lost to a full eventfd is made up here
      }
    }
    arm_housekeeping();
  });
}

// LslOutlet ----------------------------------------------------------------------

LslOutlet::LslOutlet(LslOutletConfig config) : impl_(std::make_unique<Impl>(std::move(config))) {}
LslOutlet::~LslOutlet() = default;

void LslOutlet::push(std::span<const double> frame, double timestamp) {
  auto& d = *impl_;
  if (d.config.channel_format == lsl::ChannelFormat::string) {
    throw std::invalid_argument("LSL outlet '" + d.config.name + "' carries strings: push strings, not numbers");
  }
  if (frame.size() != d.info.channel_count) {
    throw std::invalid_argument("LSL outlet '" + d.config.name + "': a frame of " + std::to_string(frame.size()) +
                                " values for " + std::to_string(d.info.channel_count) + " channels");
  }
  if (timestamp == 0.0) timestamp = lsl::local_clock();
  lsl::encode_numeric_sample(d.config.channel_format, timestamp, frame, d.scratch.data());
  d.ring.write(d.scratch);
  d.pushed.fetch_add(1, std::memory_order_relaxed);
  d.wake_server();
}

void LslOutlet::push(std::span<const std::string_view> strings, double timestamp) {
  auto& d = *impl_;
  if (d.config.channel_format != lsl::ChannelFormat::string) {
    throw std::invalid_argument("LSL outlet '" + d.config.name + "' carries numbers: push numbers, not strings");
  }
  if (strings.size() != d.info.channel_count) {
    throw std::invalid_argument("LSL outlet '" + d.config.name + "': " + std::to_string(strings.size()) + " strings for " +
                                std::to_string(d.info.channel_count) + " channels");
  }
  if (timestamp == 0.0) timestamp = lsl::local_clock();
  std::size_t budget = d.config.max_string_bytes;
  bool cut = false;
  for (std::size_t i = 0; i < strings.size(); ++i) {
    d.string_scratch[i] = utf8_prefix(strings[i], budget);
    cut |= d.string_scratch[i].size() < strings[i].size();
    budget -= d.string_scratch[i].size();
  }
  if (cut) d.markers_truncated.fetch_add(1, std::memory_order_relaxed);
  d.scratch.clear();  // capacity reserved for the largest sample: no allocation
  lsl::append_string_sample(d.scratch, timestamp, d.string_scratch);
  d.ring.write(d.scratch);
  d.pushed.fetch_add(1, std::memory_order_relaxed);
  d.wake_server();
}

void LslOutlet::push_marker(std::string_view marker, double timestamp) {
  const std::string_view one[1] = {marker};
  push(std::span<const std::string_view>(one), timestamp);
}

const lsl::StreamInfo& LslOutlet::info() const noexcept { return impl_->info; }
std::uint16_t LslOutlet::data_port() const noexcept { return impl_->info.v4data_port; }
std::uint16_t LslOutlet::service_port() const noexcept { return impl_->info.v4service_port; }

std::vector<LslInletStats> LslOutlet::inlets() const {
  const auto& d = *impl_;
  const std::uint64_t head = d.ring.head();
  std::lock_guard lock(d.feeds_mutex);
  std::vector<LslInletStats> out;
  for (const auto& f : d.feeds) {
    const std::uint64_t next = f->next.load(std::memory_order_relaxed);
    out.push_back({f->peer, f->sent.load(), f->dropped.load(), f->limit == 0 ? 0 : (head > next ? head - next : 0)});
  }
  return out;
}

LslOutletCounters LslOutlet::counters() const {
  const auto& d = *impl_;
  return {d.pushed.load(), d.queries_answered.load(), d.probes_answered.load(), d.datagrams_rejected.load(),
          d.requests_rejected.load(), d.inlets_connected.load(), d.inlets_disconnected.load(), d.inlets_refused.load(),
          d.zero_buffer_feeds_closed.load(), d.samples_dropped.load(), d.markers_truncated.load()};
}

}  // namespace dnfkit::lsl
