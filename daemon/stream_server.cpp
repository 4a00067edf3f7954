#include "stream_server.hpp"

#include <utility>  // before Boost 1.74 Asio, which uses std::exchange without it
#include <boost/asio.hpp>
#include <array>
#include <cstring>
#include <deque>
#include <list>
#include <mutex>
#include <nlohmann/json.hpp>
#include <optional>

#include "admission.hpp"
#include "requests.hpp"

namespace dnfkit::daemon {
namespace {

namespace asio = boost::asio;
using tcp = asio::ip::tcp;
using Frame = std::shared_ptr<const std::string>;
// A frame queued `copies` times over: a restart's NaN frames, which without
// counters are all the same bytes, cost one entry however long the gap.
struct Queued {
  Frame bytes;
  std::uint64_t copies = 1;
};
// Copies of a repeated frame written at once.
constexpr std::uint64_t kCopiesPerWrite = 64;

constexpr std::size_t kMaxRequest = kMaxRequestLine;

void put_be32(std::string& s, std::uint32_t v) {
  for (int shift = 24; shift >= 0; shift -= 8) s += static_cast<char>(v >> shift & 0xff);
}
void put_le32(std::string& s, std::uint32_t v) {
  for (int shift = 0; shift < 32; shift += 8) s += static_cast<char>(v >> shift & 0xff);
}

// The 32-byte preamble of the stream protocol, each data client's first bytes.
Frame make_preamble(double fs, std::size_t channels) {
  std::string p;
  put_be32(p, 1);
  put_be32(p, 1);
  put_le32(p, static_cast<std::uint32_t>(std::lround(fs)));
  put_le32(p, static_cast<std::uint32_t>(channels));
  put_le32(p, 1);
  p.append(12, '\0');
  return std::make_shared<const std::string>(std::move(p));
}

// The first n bytes in `buffer` (a line that async_read_until found).
std::string first_bytes(const asio::streambuf& buffer, std::size_t n) {
  return {asio::buffers_begin(buffer.data()), asio::buffers_begin(buffer.data()) + static_cast<std::ptrdiff_t>(n)};
}

}  // namespace

struct StreamServer::Impl {
  struct DataClient;
  struct MetadataSession;

  DaemonConfig config;
  double fs;
  std::size_t channels;
  std::function<std::string()> metadata;
  // Before io: connections destroyed with io's pending handlers leave them.
  Admission data_admission, meta_admission;
  asio::io_context io;
  tcp::acceptor data_acceptor{io}, meta_acceptor{io};
  asio::signal_set signals{io, SIGINT, SIGTERM};
  asio::signal_set hangup{io, SIGHUP};
  std::function<void()> on_hangup;
  void await_hangup();
  std::size_t queue_limit;
  std::atomic<std::uint64_t> dropped{0};
  std::uint64_t next_id = 1;
  std::list<std::shared_ptr<DataClient>> clients;  // admitted: each holds a slot of max_clients
  std::uint64_t refused_full = 0;  // admitted by token, refused for want of a slot

  Impl(const DaemonConfig& c, double rate, std::size_t n, std::function<std::string()> m)
      : config(c), fs(rate), channels(n), metadata(std::move(m)), data_admission(c.auth_seconds),
        meta_admission(c.auth_seconds),
        queue_limit(std::max<std::size_t>(16, static_cast<std::size_t>(c.queue_seconds * rate))) {}

  [[nodiscard]] bool needs_token() const { return !is_loopback(config.address) || !config.token.empty(); }
  [[nodiscard]] Frame preamble() const { return make_preamble(fs, channels); }
  void listen(tcp::acceptor& a, unsigned short port, std::string_view key);
  /// Gives `c` a client slot, or closes it when none is free.
  bool admit(const std::shared_ptr<DataClient>& c);
  void accept_data();
  void accept_meta();
};

// One client of the data port: the token line where one is needed, then
// the preamble and the frames, through a bounded queue.
struct StreamServer::Impl::DataClient : std::enable_shared_from_this<DataClient> {
  Impl* server;
  tcp::socket socket;
  std::uint64_t id;
  std::string peer;
  std::deque<Queued> queue;
  std::uint64_t queued = 0;     // frames in the queue, its entries' copies
  std::uint64_t in_flight = 0;  // copies of the front being written
  std::vector<asio::const_buffer> gather;  // the write in flight
  bool writing = false, ready = false, closed = false;
  std::uint64_t sent = 0, dropped = 0;
  std::uint64_t burst_queued = 0;  // frames of bursts not yet sent
  asio::streambuf handshake{kMaxRequest};  // bounded: an unauthenticated client must not grow it
  asio::steady_timer write_deadline;  // a write pending this long: the client is stuck
  asio::steady_timer auth_deadline;   // no token this long after connecting: closed
  std::optional<Admission::Ticket> waiting;  // in the waiting room, not yet a client
  std::array<char, 256> ignored_input{};

  DataClient(Impl* s, tcp::socket sock, std::uint64_t i)
      : server(s), socket(std::move(sock)), id(i), write_deadline(socket.get_executor()),
        auth_deadline(socket.get_executor()) {
    boost::system::error_code e;
    const auto ep = socket.remote_endpoint(e);
    peer = e ? "?" : ep.address().to_string() + ":" + std::to_string(ep.port());
  }
  ~DataClient() {
    if (waiting) server->data_admission.leave(*waiting);
  }
  DataClient(const DataClient&) = delete;
  DataClient& operator=(const DataClient&) = delete;

  void start() {
    socket.set_option(tcp::no_delay(true));
    limit_kernel_buffer();
    if (server->needs_token()) {
      read_token();
    } else {
      begin_stream();
    }
  }

  void close() {
    if (closed) return;
    closed = true;
    write_deadline.cancel();
    auth_deadline.cancel();
    if (waiting) server->data_admission.leave(*waiting);
    boost::system::error_code ignored;
    socket.shutdown(tcp::socket::shutdown_both, ignored);
    socket.close(ignored);
    server->clients.remove(shared_from_this());
  }

  /// Queues a frame; a full queue drops its oldest or the client, as
  /// configured. A burst's frames count against the bound only once they
  /// have been sent (burst_queued), so a fast client keeps all of them.
  void push(const Queued& f, bool burst = false) {
    if (!ready || closed) return;
    if (burst) {
      burst_queued += f.copies;
    } else if (queued >= server->queue_limit + burst_queued) {
      if (server->config.slow_client == SlowClientPolicy::disconnect) return close();
      // Nothing but the frames being written: the newcomer is the one lost.
      if (!drop_oldest()) return count_dropped();
    }
    queue.push_back(f);
    queued += f.copies;
    pump();
  }

 private:
  // A small kernel buffer (about 0.1 s of frames): the bounded queue, not
  // the kernel, decides what a slow reader loses.
  void limit_kernel_buffer() {
    const auto frame_bytes = 8 * (server->channels + 1);
    socket.set_option(asio::socket_base::send_buffer_size(
        static_cast<int>(std::max<std::size_t>(4096, static_cast<std::size_t>(0.1 * server->fs) * frame_bytes))));
  }

  // The first line must be the token, within the deadline; anything else
  // closes the connection. Until then the connection waits outside the
  // clients (Admission).
  void read_token() {
    auto self = shared_from_this();
    std::weak_ptr<DataClient> weak = self;
    waiting = server->data_admission.enter([weak] {
      if (auto c = weak.lock()) c->close();
    });
    auth_deadline.expires_after(server->data_admission.deadline());
    auth_deadline.async_wait([weak](const boost::system::error_code& e) {
      auto c = weak.lock();
      if (e || !c || c->closed || !c->waiting) return;
      c->server->data_admission.count_timeout();
      c->close();
    });
    asio::async_read_until(socket, handshake, '\n', [self](const boost::system::error_code& e, std::size_t n) {
      if (self->closed) return;
      if (e || n > kMaxRequest) return self->close();
      const std::string line = first_bytes(self->handshake, n);
      auto& room = self->server->data_admission;
      room.leave(*self->waiting);
      self->waiting.reset();
      self->auth_deadline.cancel();
      if (!is_token_line(line, self->server->config.token)) {
        room.count_refusal();
        return self->close();
      }
      room.count_admission();
      if (!self->server->admit(self)) return;
      self->begin_stream();
    });
  }

 public:
  void begin_stream() {
    ready = true;
    queue.push_front({server->preamble()});
    ++queued;
    pump();
    watch_peer();
  }

  // A client sends nothing after its token; reading anyway sees its close
  // at once, so that its slot is free for its next connection (a write
  // would notice only later).
  void watch_peer() {
    auto self = shared_from_this();
    socket.async_read_some(asio::buffer(ignored_input), [self](const boost::system::error_code& e, std::size_t) {
      if (e) return self->close();
      self->watch_peer();
    });
  }

 private:
  // The oldest frame not already being written; false when every queued
  // frame is.
  bool drop_oldest() {
    auto at = queue.begin();
    if (writing && at->copies == in_flight) ++at;
    if (at == queue.end()) return false;
    if (--at->copies == 0) queue.erase(at);
    --queued;
    count_dropped();
    return true;
  }
  void count_dropped() {
    ++dropped;
    ++server->dropped;
  }

  // Writes the queue's front: one frame, or a run of one repeated frame.
  void pump() {
    if (writing || queue.empty() || closed) return;
    writing = true;
    auto self = shared_from_this();
    const Frame f = queue.front().bytes;
    in_flight = std::min(queue.front().copies, kCopiesPerWrite);
    write_deadline.expires_after(std::chrono::duration_cast<std::chrono::steady_clock::duration>(
        std::chrono::duration<double>(server->config.stuck_client_seconds)));
    write_deadline.async_wait([self](const boost::system::error_code& e) {
      if (!e && self->writing) self->close();
    });
    // One frame as one buffer, a run as copies of it (no list to copy per frame).
    auto done = [self, f](const boost::system::error_code& e, std::size_t) {
      self->writing = false;
      self->write_deadline.cancel();
      if (e) return self->close();
      const auto written = self->in_flight;
      self->in_flight = 0;
      auto& front = self->queue.front();
      front.copies -= written;
      if (front.copies == 0) self->queue.pop_front();
      self->queued -= written;
      self->burst_queued -= std::min(self->burst_queued, written);
      self->sent += written;
      self->pump();
    };
    if (in_flight == 1) {
      asio::async_write(socket, asio::buffer(*f), std::move(done));
    } else {
      gather.assign(in_flight, asio::buffer(*f));
      asio::async_write(socket, gather, std::move(done));
    }
  }
};

// One client of the metadata port: a JSON request per line, a reply per
// line; an error reply closes the connection.
struct StreamServer::Impl::MetadataSession : std::enable_shared_from_this<MetadataSession> {
  Impl* server;
  tcp::socket socket;
  asio::streambuf buffer{kMaxRequest};
  bool authorised;
  asio::steady_timer auth_deadline;
  std::optional<Admission::Ticket> waiting;

  MetadataSession(Impl* s, tcp::socket sock)
      : server(s), socket(std::move(sock)), authorised(!s->needs_token()), auth_deadline(socket.get_executor()) {}
  ~MetadataSession() {
    if (waiting) server->meta_admission.leave(*waiting);
  }
  MetadataSession(const MetadataSession&) = delete;
  MetadataSession& operator=(const MetadataSession&) = delete;

  /// Reads requests; until one carries the token, within the deadline.
  void start() {
    if (!authorised) {
      std::weak_ptr<MetadataSession> weak = shared_from_this();
      waiting = server->meta_admission.enter([weak] {
        if (auto m = weak.lock()) m->close();
      });
      auth_deadline.expires_after(server->meta_admission.deadline());
      auth_deadline.async_wait([weak](const boost::system::error_code& e) {
        auto m = weak.lock();
        if (e || !m || m->authorised) return;
        m->server->meta_admission.count_timeout();
        m->close();
      });
    }
    read();
  }

  void close() {
    if (waiting) server->meta_admission.leave(*waiting);
    waiting.reset();
    auth_deadline.cancel();
    boost::system::error_code ignored;
    socket.close(ignored);
  }

  void read() {
    auto self = shared_from_this();
    asio::async_read_until(socket, buffer, '\n', [self](const boost::system::error_code& e, std::size_t n) {
      if (e) {
        if (e == asio::error::not_found) return self->reply_and_close("request line longer than 4096 bytes");
        return self->close();
      }
      const std::string line = first_bytes(self->buffer, n);
      self->buffer.consume(n);
      self->answer(line);
    });
  }

 private:
  void answer(const std::string& line) {
    const auto verdict = metadata_request(line, authorised, server->config.token);
    if (verdict.authorised_now) {
      authorised = true;
      server->meta_admission.count_admission();
      if (waiting) server->meta_admission.leave(*waiting);
      waiting.reset();
      auth_deadline.cancel();
    }
    if (verdict.refusal) {
      if (!authorised) server->meta_admission.count_refusal();
      return reply_and_close(*verdict.refusal);
    }
    auto self = shared_from_this();
    auto text = std::make_shared<std::string>(server->metadata() + "\n");
    asio::async_write(socket, asio::buffer(*text), [self, text](const boost::system::error_code& e, std::size_t) {
      if (!e) self->read();
    });
  }

  void reply_and_close(const std::string& error) {
    auto self = shared_from_this();
    auto text = std::make_shared<std::string>(nlohmann::json{{"error", error}}.dump() + "\n");
    asio::async_write(socket, asio::buffer(*text), [self, text](const boost::system::error_code&, std::size_t) {
      self->close();
    });
  }
};

void StreamServer::Impl::listen(tcp::acceptor& a, unsigned short port, std::string_view key) {
  try {
    const tcp::endpoint ep(asio::ip::make_address(config.address), port);
    a.open(ep.protocol());
    a.set_option(tcp::acceptor::reuse_address(true));
    a.bind(ep);
    a.listen();
  } catch (const boost::system::system_error& e) {
    throw std::runtime_error(config.where(key) + ": cannot listen on " + config.address + ":" + std::to_string(port) +
                             ": " + e.code().message());
  }
}

bool StreamServer::Impl::admit(const std::shared_ptr<DataClient>& c) {
  if (clients.size() >= config.max_clients) {
    ++refused_full;
    c->close();  // every slot taken by admitted clients
    return false;
  }
  clients.push_back(c);
  return true;
}

void StreamServer::Impl::accept_data() {
  data_acceptor.async_accept([this](const boost::system::error_code& e, tcp::socket s) {
    if (e == asio::error::operation_aborted) return;
    if (!e) {
      auto c = std::make_shared<DataClient>(this, std::move(s), next_id++);
      if (needs_token()) {
        c->start();  // waits for its token outside the clients
      } else if (admit(c)) {
        c->start();
      }
    }
    // Other errors (out of file descriptors, a connection reset before
    // accept) end one connection, not the accepting.
    accept_data();
  });
}

void StreamServer::Impl::accept_meta() {
  meta_acceptor.async_accept([this](const boost::system::error_code& e, tcp::socket s) {
    if (e == asio::error::operation_aborted) return;
    if (!e) std::make_shared<MetadataSession>(this, std::move(s))->start();
    accept_meta();
  });
}

StreamServer::StreamServer(const DaemonConfig& config, double fs, std::size_t channels, std::function<std::string()> metadata)
    : impl_(std::make_unique<Impl>(config, fs, channels, std::move(metadata))) {
  impl_->listen(impl_->data_acceptor, config.port, "stream.port");
  impl_->listen(impl_->meta_acceptor, config.metadata_port, "stream.metadata_port");
  impl_->accept_data();
  impl_->accept_meta();
}

StreamServer::~StreamServer() = default;

namespace {
std::shared_ptr<const std::string> frame_bytes(bool counter, std::uint64_t sample, std::span<const double> values) {
  std::string bytes;
  bytes.reserve(8 * values.size() + 8);
  if (counter) bytes.append(reinterpret_cast<const char*>(&sample), 8);  // x86-64/arm64: LE
  bytes.append(reinterpret_cast<const char*>(values.data()), 8 * values.size());
  return std::make_shared<const std::string>(std::move(bytes));
}
}  // namespace

void StreamServer::publish(std::uint64_t sample, std::span<const double> values) {
  auto frame = frame_bytes(impl_->config.counter, sample, values);
  asio::post(impl_->io, [this, frame] {
    // Copy: a push may close (and remove) a client.
    const auto snapshot = impl_->clients;
    for (const auto& c : snapshot) c->push({frame});
  });
}

void StreamServer::publish_burst(std::uint64_t first, std::span<const double> values) {
  const std::size_t width = impl_->channels;
  if (width == 0 || values.size() % width != 0) throw std::invalid_argument("publish_burst: not whole frames");
  auto frames = std::make_shared<std::vector<std::shared_ptr<const std::string>>>();
  for (std::size_t k = 0; k * width < values.size(); ++k) {
    frames->push_back(frame_bytes(impl_->config.counter, first + k, values.subspan(k * width, width)));
  }
  asio::post(impl_->io, [this, frames] {
    const auto snapshot = impl_->clients;
    for (const auto& c : snapshot) {
      for (const auto& f : *frames) c->push({f}, true);
    }
  });
}

void StreamServer::publish_repeated(std::uint64_t first, std::span<const double> values, std::uint64_t copies) {
  if (impl_->config.counter) throw std::logic_error("publish_repeated: frames with counters differ");
  if (values.size() != impl_->channels) throw std::invalid_argument("publish_repeated: not one frame");
  if (copies == 0) return;
  const Queued run{frame_bytes(false, first, values), copies};
  asio::post(impl_->io, [this, run] {
    const auto snapshot = impl_->clients;
    for (const auto& c : snapshot) c->push(run, true);
  });
}

void StreamServer::Impl::await_hangup() {
  hangup.async_wait([this](const boost::system::error_code& e, int) {
    if (e) return;
    if (on_hangup) on_hangup();
    await_hangup();
  });
}

void StreamServer::run(std::function<void()> on_signal, std::function<void()> on_hangup) {
  impl_->signals.async_wait([on_signal](const boost::system::error_code& e, int) {
    if (!e && on_signal) on_signal();
  });
  impl_->on_hangup = std::move(on_hangup);
  impl_->await_hangup();
  impl_->io.run();
}

void StreamServer::stop() {
  asio::post(impl_->io, [this] {
    // Send what is queued? No: a stop is a stop; close every connection.
    const auto snapshot = impl_->clients;
    for (const auto& c : snapshot) c->close();
    boost::system::error_code ignored;
    impl_->data_acceptor.close(ignored);
    impl_->meta_acceptor.close(ignored);
    impl_->signals.cancel(ignored);
    impl_->hangup.cancel(ignored);
    impl_->io.stop();
  });
}

std::vector<ClientStats> StreamServer::clients() const {
  std::vector<ClientStats> out;
  for (const auto& c : impl_->clients) out.push_back({c->id, c->peer, c->sent, c->dropped, static_cast<std::size_t>(c->queued)});
  return out;
}

std::uint64_t StreamServer::frames_dropped() const noexcept { return impl_->dropped; }

nlohmann::json StreamServer::connections() const {
  auto data = impl_->data_admission.counters();
  data["refused_no_slot"] = impl_->refused_full;
  return {{"data", data}, {"metadata", impl_->meta_admission.counters()}, {"auth_seconds", impl_->config.auth_seconds}};
}
std::size_t StreamServer::client_count() const { return impl_->clients.size(); }

}  // namespace dnfkit::daemon
