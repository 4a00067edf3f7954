#pragma once
// What the LSL parts of io (outlet, inlet source, resolver) share of Asio:
// the aliases, and seconds given as a double as the steady clock's
// duration. Private to io/src.

#include <chrono>

#include <boost/asio.hpp>

namespace dnfkit::lsl::detail {

namespace asio = boost::asio;
using tcp = asio::ip::tcp;
using udp = asio::ip::udp;
using Clock = std::chrono::steady_clock;

inline Clock::duration seconds(double s) {
  return std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(s));
}

}  // namespace dnfkit::lsl::detail
