#pragma once
// The live view's HTTP and WebSocket server (Boost.Beast), on one Asio
// thread: the page (sinks/web/, built into the binary) and Debian's
// dygraphs over HTTP, the viewers over a WebSocket at /ws. What the viewers
// get is the sink's (web_sink.hpp); the server only carries it.
//
// Bounded against peers that misbehave: connections waiting for a request
// use the daemon's waiting room (admission.hpp: kMaxWaiting at once, the
// oldest closed for a newcomer, 10 s each), so idle connections cannot keep
// a person out; at most kMaxWaiting + 1 connections that are not viewers at
// once; a request header of at most kMaxRequestBytes, a viewer's message of
// at most kMaxViewerMessage; a viewer more than kMaxQueued messages behind
// is closed. Loopback only unless a token is set: then every page and
// WebSocket request must carry ?token=... .

#include <atomic>
#include <cstdint>
#include <deque>
#include <functional>
#include <list>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <boost/asio/io_context.hpp>
#include <boost/asio/ip/tcp.hpp>
#include <nlohmann/json.hpp>

#include "admission.hpp"
#include "sinks/web/view_model.hpp"

namespace dnfkit::daemon::web {

struct ServerSettings {
  std::string address = "127.0.0.1";
  unsigned short port = 8080;
  /// Needed on every page and WebSocket request when set (or when the
  /// address is not loopback).
  std::string token;
  std::size_t max_viewers = 8;  ///< WebSocket viewers at once; more are refused (503)
};

/// "%xx" and "+" decoded, as a query string carries them.
std::string url_decode(std::string_view s);

/// A request's target: its path and the query's token=..., decoded.
struct Target {
  std::string path;
  std::string token;
};
Target parse_target(std::string_view target);

class ViewServer {
 public:
  static constexpr std::size_t kMaxQueued = 64;
  static constexpr std::size_t kMaxWaiting = 64;
  static constexpr std::size_t kMaxRequestBytes = 8192;
  static constexpr std::size_t kMaxViewerMessage = 4096;

  /// A connected viewer, as the sink sees it.
  class Viewer {
   public:
    virtual ~Viewer() = default;
    /// Queues a message; a viewer kMaxQueued behind is closed instead.
    virtual void send(const Message& message, bool binary) = 0;
    /// The channels its page has on screen: the sink's to keep.
    std::vector<bool> shown;
  };
  /// What the sink does when a viewer comes, speaks and goes (on the server's thread).
  struct Hooks {
    std::function<void(Viewer&)> joined;
    std::function<void(Viewer&, const std::string&)> said;
    std::function<void()> left;
  };
  /// The page's files besides those built in: Debian's dygraphs.
  struct Library {
    std::string js, css;
  };
  using Log = std::function<void(const std::string&)>;

  ViewServer(ServerSettings settings, Library library, Hooks hooks, Log log);
  ~ViewServer();
  ViewServer(const ViewServer&) = delete;
  ViewServer& operator=(const ViewServer&) = delete;

  /// Binds and listens (throws naming [web] port when it cannot), then accepts.
  void listen();
  /// The server's Asio context, for the sink's timer; run() serves on the
  /// calling thread until stop() (from any thread).
  [[nodiscard]] boost::asio::io_context& io() noexcept { return io_; }
  void run() { io_.run(); }
  void stop() { io_.stop(); }
  [[nodiscard]] bool needs_token() const;
  /// Every viewer (send() may close one: the loop is over a copy).
  void each_viewer(const std::function<void(Viewer&)>& f);
  [[nodiscard]] bool has_viewers() const noexcept { return !viewers_.empty(); }
  /// Closes every viewer's socket (before the io_context goes).
  void close_all();
  /// The counters of the status ("viewers", "refused_token", ...): from any thread.
  [[nodiscard]] nlohmann::json counters() const;

 private:
  struct WsViewer;
  struct HttpSession;
  void accept();

  ServerSettings settings_;
  Library library_;
  Hooks hooks_;
  Log log_;
  std::atomic<std::uint64_t> viewers_now_{0}, viewers_total_{0}, refused_token_{0}, refused_full_{0}, bad_requests_{0},
      viewers_slow_{0};
  // Connections not (yet) viewers, and those waiting for their request:
  // before the context, since the sessions its destructor destroys count
  // themselves out.
  std::size_t http_sessions_ = 0;
  Admission waiting_;
  std::list<std::shared_ptr<WsViewer>> viewers_;
  boost::asio::io_context io_;
  std::optional<boost::asio::ip::tcp::acceptor> acceptor_;
};

}  // namespace dnfkit::daemon::web
