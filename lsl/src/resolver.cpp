#include "dnfkit/lsl/resolver.hpp"

#include <utility>  // before Boost 1.74 Asio, which uses std::exchange without it
#include <boost/asio.hpp>

#include <algorithm>
#include <array>
#include <chrono>
#include <functional>
#include <random>
#include <set>
#include <stdexcept>

#include "dnfkit/lsl/protocol.hpp"
#include "dnfkit/lsl/query.hpp"
#include "asio_support.hpp"

namespace dnfkit::lsl {

namespace {

using namespace detail;  // the Asio aliases, Clock and seconds() (asio_support.hpp)

constexpr std::size_t kMaxFullinfoBytes = std::size_t{1} << 20;

}  // namespace

std::string LslResolver::session_query() const {
  const auto literal = lsl::query_literal(config_.session_id);
  return literal.empty() ? std::string() : "session_id=" + literal;
}

std::vector<LslResolvedStream> LslResolver::resolve(std::string_view query, double timeout_seconds, std::size_t minimum,
                                                    double linger_seconds, std::stop_token stop) const {
  (void)lsl::Query::parse(query);  // an error here, not silence from every outlet
  asio::io_context io;
  udp::socket socket(io);
  boost::system::error_code ec;
  socket.open(udp::v4(), ec);
  if (!ec) socket.bind(udp::endpoint(asio::ip::address_v4::any(), 0), ec);
  if (ec) throw std::runtime_error("LSL resolver: cannot open a UDP socket: " + ec.message());
  socket.set_option(asio::socket_base::broadcast(true), ec);
  socket.set_option(asio::ip::multicast::hops(config_.multicast_ttl()), ec);
  socket.set_option(asio::ip::multicast::enable_loopback(true), ec);

  // Targets: the discovery addresses on MulticastPort, each KnownPeer on the port range.
  std::vector<udp::endpoint> multicast_targets, unicast_targets;
  for (const auto& a : config_.discovery_addresses()) {
    boost::system::error_code bad;
    const auto address = asio::ip::make_address_v4(a, bad);
    if (bad) continue;
    (address.is_multicast() ? multicast_targets : unicast_targets).emplace_back(address, config_.multicast_port);
  }
  udp::resolver names(io);
  for (const auto& peer : config_.known_peers) {
    boost::system::error_code unknown;
    auto address = asio::ip::make_address_v4(peer, unknown);
    if (unknown) {
      // A host name: its first IPv4 address (a peer not up, or not in DNS, now is skipped).
      const auto found = names.resolve(udp::v4(), peer, std::to_string(config_.base_port), unknown);
      if (unknown || found.empty()) continue;
      address = found.begin()->endpoint().address().to_v4();
    }
    for (std::uint32_t p = config_.base_port; p < std::uint32_t{config_.base_port} + config_.port_range; ++p) {
      unicast_targets.emplace_back(address, static_cast<std::uint16_t>(p));
    }
  }

  std::random_device device;
  const std::string query_id = std::to_string((std::uint64_t{device()} << 32) | device());
  const std::string datagram = lsl::shortinfo_query_datagram(query, socket.local_endpoint().port(), query_id);
  const auto send_wave = [&] {
    boost::system::error_code ignored;
    for (const auto& t : unicast_targets) socket.send_to(asio::buffer(datagram), t, 0, ignored);
    for (const auto& t : multicast_targets) {
      if (config_.interfaces.empty()) {
        socket.send_to(asio::buffer(datagram), t, 0, ignored);
        continue;
      }
      for (const auto& i : config_.interfaces) {
        boost::system::error_code bad;
        const auto interface_address = asio::ip::make_address_v4(i, bad);
        if (bad) continue;
        socket.set_option(asio::ip::multicast::outbound_interface(interface_address), ignored);
        socket.send_to(asio::buffer(datagram), t, 0, ignored);
      }
    }
  };

  std::vector<LslResolvedStream> found;
  std::set<std::string> uids;
  std::array<char, lsl::kMaxDatagram> buffer{};
  udp::endpoint sender;
  std::function<void()> receive = [&] {
    socket.async_receive_from(asio::buffer(buffer), sender, [&](const boost::system::error_code& e, std::size_t n) {
      if (e == asio::error::operation_aborted) return;
      if (!e) {
        const auto body = lsl::shortinfo_reply_body(std::string_view(buffer.data(), n), query_id);
        if (body) {
          try {
            auto info = lsl::parse_stream_info(*body);
            if (uids.insert(info.uid).second) {
              if (info.v4address.empty()) info.v4address = sender.address().to_string();
              found.push_back({std::move(info)});
            }
          } catch (const std::runtime_error&) {
            // A malformed reply costs nothing but itself.
          }
        }
      }
      receive();
    });
  };
  receive();

  const auto start = Clock::now();
  const auto deadline = start + seconds(timeout_seconds);
  auto next_wave = start;
  std::optional<Clock::time_point> done_at;
  for (;;) {
    const auto now = Clock::now();
    if (now >= deadline || stop.stop_requested()) break;
    if (minimum > 0 && found.size() >= minimum) {
      if (!done_at) done_at = now + seconds(linger_seconds);
      if (now >= *done_at) break;
    }
    if (now >= next_wave) {
      send_wave();
      next_wave += seconds(0.5);
    }
    auto until = std::min({deadline, next_wave, now + std::chrono::milliseconds(50)});
    if (done_at) until = std::min(until, *done_at);
    io.run_for(until - Clock::now());
    if (io.stopped()) io.restart();
  }
  std::sort(found.begin(), found.end(), [](const LslResolvedStream& a, const LslResolvedStream& b) {
    return a.info.name != b.info.name ? a.info.name < b.info.name : a.info.uid < b.info.uid;
  });
  return found;
}

lsl::StreamInfo fetch_fullinfo(const std::string& address, std::uint16_t port, double timeout_seconds) {
  const std::string where = address + ":" + std::to_string(port);
  asio::io_context io;
  tcp::socket socket(io);
  boost::system::error_code bad;
  const auto ip = asio::ip::make_address(address, bad);
  if (bad) throw std::runtime_error("LSL fullinfo: '" + address + "' is not an IP address");
  std::string received;
  std::array<char, 8192> chunk{};
  std::optional<std::string> failure;
  bool finished = false;
  static const std::string request = "LSL:fullinfo\r\n";
  std::function<void()> read = [&] {
    socket.async_read_some(asio::buffer(chunk), [&](const boost::system::error_code& e, std::size_t n) {
      if (finished) return;  // given up: the close cancelled it
      received.append(chunk.data(), n);
      if (received.size() > kMaxFullinfoBytes) {
        failure = "more than 1 MiB";
        finished = true;
      } else if (e == asio::error::eof) {
        finished = true;
      } else if (e) {
        failure = e.message();
        finished = true;
      } else {
        read();
      }
    });
  };
  socket.async_connect(tcp::endpoint(ip, port), [&](const boost::system::error_code& e) {
    if (finished) return;
    if (e) {
      failure = "cannot connect: " + e.message();
      finished = true;
      return;
    }
    asio::async_write(socket, asio::buffer(request), [&](const boost::system::error_code& w, std::size_t) {
      if (finished) return;
      if (w) {
        failure = w.message();
        finished = true;
        return;
      }
      read();
    });
  });
  const auto deadline = Clock::now() + seconds(timeout_seconds);
  while (!finished && Clock::now() < deadline) {
    io.run_one_until(deadline);
  }
  if (!finished) {
    failure = "no complete answer within " + std::to_string(timeout_seconds) + " s";
    finished = true;
  }
  boost::system::error_code ignored;
  socket.close(ignored);
  io.run();  // the cancelled operations' handlers
  if (failure) throw std::runtime_error("LSL fullinfo from " + where + ": " + *failure);
  try {
    auto info = lsl::parse_stream_info(received);
    if (info.v4address.empty()) info.v4address = address;
    return info;
  } catch (const std::runtime_error& e) {
    throw std::runtime_error("LSL fullinfo from " + where + ": " + e.what());
  }
}

}  // namespace dnfkit::lsl
