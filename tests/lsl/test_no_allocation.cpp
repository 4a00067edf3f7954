// LslOutlet::push, the acquisition thread's path, never allocates: counted
// by a replaced global operator new, on the pushing thread only (the
// outlet's server thread allocates for its connections as it likes).
// AddressSanitizer owns operator new, so the count runs without it.

#include <arpa/inet.h>
#include <gtest/gtest.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cstdlib>
#include <new>
#include <thread>

#include "dnfkit/lsl/outlet.hpp"
#include "dnfkit/lsl/protocol.hpp"

namespace {
thread_local std::size_t allocations_here = 0;
}

#ifndef __SANITIZE_ADDRESS__
void* operator new(std::size_t n) {
  ++allocations_here;
  if (void* p = std::malloc(n ? n : 1)) return p;
  throw std::bad_alloc();
}
void operator delete(void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
#endif

namespace {

using namespace dnfkit;
using namespace dnfkit::io;
using namespace dnfkit::lsl;

dnfkit::lsl::LslConfig ports() {
  auto c = loopback_lsl_config();
  c.multicast_port = 26571;
  c.base_port = 26572;
  return c;
}

// A reader of the feed on a thread of its own: the path with an inlet connected.
struct Reader {
  int fd = ::socket(AF_INET, SOCK_STREAM, 0);
  std::jthread thread;
  explicit Reader(const LslOutlet& outlet) {
    sockaddr_in a{};
    a.sin_family = AF_INET;
    a.sin_port = htons(outlet.data_port());
    a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    EXPECT_EQ(::connect(fd, reinterpret_cast<const sockaddr*>(&a), sizeof a), 0);
    const auto request = lsl::feed_request_text(outlet.info(), 100000, 0);
    EXPECT_EQ(::send(fd, request.data(), request.size(), 0), static_cast<ssize_t>(request.size()));
    thread = std::jthread([this] {
      char buffer[65536];
      while (::recv(fd, buffer, sizeof buffer, 0) > 0) {
      }
    });
    while (outlet.inlets().empty()) std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  ~Reader() {
    ::shutdown(fd, SHUT_RDWR);
    thread.join();
    ::close(fd);
  }
};

void require_counting() {
#ifdef __SANITIZE_ADDRESS__
  GTEST_SKIP() << "AddressSanitizer owns operator new: counted in the release build";
#else
  const auto before = allocations_here;
  ::operator delete(::operator new(16));  // (a new-expression may be elided; this call may not)
  ASSERT_EQ(allocations_here, before + 1) << "the replaced operator new counts";
#endif
}

}  // namespace

TEST(LslNoAllocation, NumericPush) {
  require_counting();
  if (IsSkipped()) return;
  LslOutletConfig c;
  c.name = "no-allocation";
  c.nominal_srate = 1000;
  c.lsl = ports();
  for (int i = 0; i < 64; ++i) c.channels.push_back({.label = "ch" + std::to_string(i)});
  LslOutlet outlet(c);
  Reader reader(outlet);
  std::vector<double> frame(64, 1.0);
  for (int i = 0; i < 100; ++i) outlet.push(frame);
  const auto before = allocations_here;
  for (int i = 0; i < 5000; ++i) outlet.push(frame, 1.0 + i);
  EXPECT_EQ(allocations_here, before);
}

TEST(LslNoAllocation, MarkerPush) {
  require_counting();
  if (IsSkipped()) return;
  auto c = LslOutletConfig::markers("no-allocation-markers", "m");
  c.lsl = ports();
  LslOutlet outlet(c);
  Reader reader(outlet);
  const std::string long_marker(10000, 'x');  // cut to max_string_bytes
  for (int i = 0; i < 10; ++i) outlet.push_marker("warm-up");
  const auto before = allocations_here;
  for (int i = 0; i < 1000; ++i) outlet.push_marker(i % 2 ? std::string_view("gap 12 samples (EOF), bridged") : std::string_view(long_marker));
  EXPECT_EQ(allocations_here, before);
}
