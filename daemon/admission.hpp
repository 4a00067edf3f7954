#pragma once
// The waiting room of a port whose clients must send the token: each
// connection has `deadline` from its accept to do so, and holds no client
// slot meanwhile; at most `capacity` wait at once, the oldest being closed to
// make room for a newcomer. So peers that connect and say nothing (or talk
// slowly) cost one waiting place each for a bounded time, and a real client,
// which sends its token at once, always gets in. Every port of the daemon
// that takes a token uses one (data, metadata, and those added later).
//
// Single-threaded: used on the server's Asio thread only.

#include <chrono>
#include <cstdint>
#include <functional>
#include <list>

#include <nlohmann/json.hpp>

namespace dnfkit::daemon {

class Admission {
 public:
  using Ticket = std::uint64_t;
  /// Connections allowed to wait at once on one port.
  static constexpr std::size_t kDefaultCapacity = 128;

  explicit Admission(double deadline_seconds, std::size_t capacity = kDefaultCapacity);

  [[nodiscard]] std::chrono::steady_clock::duration deadline() const noexcept { return deadline_; }
  /// A connection starts waiting; `close` ends it if room is needed. When the
  /// room is full the oldest waiting connection is closed first.
  Ticket enter(std::function<void()> close);
  /// The connection stops waiting (admitted, refused or gone); a ticket
  /// already gone is ignored.
  void leave(Ticket ticket) noexcept;
  /// Closes the oldest waiting connection (counted as evicted), when one
  /// waits: room for a newcomer where the port has no other bound to free.
  void evict_oldest();
  /// Counted reasons for closing a waiting connection.
  void count_timeout() noexcept { ++timed_out_; }
  void count_refusal() noexcept { ++refused_; }
  void count_admission() noexcept { ++admitted_; }

  [[nodiscard]] std::size_t waiting() const noexcept { return waiting_.size(); }
  /// {"waiting", "admitted", "timed_out", "refused", "evicted"} for the status.
  [[nodiscard]] nlohmann::json counters() const;

 private:
  struct Waiting {
    Ticket ticket;
    std::function<void()> close;
  };
  std::chrono::steady_clock::duration deadline_;
  std::size_t capacity_;
  std::list<Waiting> waiting_;  // oldest first
  Ticket next_ = 1;
  std::uint64_t admitted_ = 0, timed_out_ = 0, refused_ = 0, evicted_ = 0;
};

}  // namespace dnfkit::daemon
