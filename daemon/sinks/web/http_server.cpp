#include "sinks/web/http_server.hpp"

#include <algorithm>
#include <boost/beast/core.hpp>
#include <boost/beast/http.hpp>
#include <boost/beast/websocket.hpp>
#include <cctype>
#include <stdexcept>

#include "config.hpp"
#include "requests.hpp"
#include "sinks/web/web_assets.hpp"

namespace dnfkit::daemon::web {
namespace {

namespace asio = boost::asio;
namespace beast = boost::beast;
namespace http = beast::http;
namespace websocket = beast::websocket;
using tcp = asio::ip::tcp;

// A connection has this long to send its request, as the page's browser does at once.
constexpr double kRequestSeconds = 10;

}  // namespace

std::string url_decode(std::string_view s) {
  std::string out;
  for (std::size_t i = 0; i < s.size(); ++i) {
    if (s[i] == '+') {
      out += ' ';
    } else if (s[i] == '%' && i + 2 < s.size() && std::isxdigit(static_cast<unsigned char>(s[i + 1])) &&
               std::isxdigit(static_cast<unsigned char>(s[i + 2]))) {
      out += static_cast<char>(std::stoi(std::string(s.substr(i + 1, 2)), nullptr, 16));
      i += 2;
    } else {
      out += s[i];
    }
  }
  return out;
}

Target parse_target(std::string_view target) {
  Target t;
  const auto q = target.find('?');
  t.path = std::string(target.substr(0, q));
  if (q == std::string_view::npos) return t;
  auto query = target.substr(q + 1);
  while (!query.empty()) {
    const auto amp = query.find('&');
    const auto pair = query.substr(0, amp);
    if (pair.starts_with("token=")) t.token = url_decode(pair.substr(6));
    if (amp == std::string_view::npos) break;
    query = query.substr(amp + 1);
  }
  return t;
}

// ---------------------------------------------------------------- viewers

struct ViewServer::WsViewer final : Viewer, std::enable_shared_from_this<WsViewer> {
  ViewServer& server;
  websocket::stream<beast::tcp_stream> ws;
  beast::flat_buffer in;
  std::deque<std::pair<Message, bool>> out;  // message, binary
  bool writing = false, closed = false;

  WsViewer(ViewServer& s, beast::tcp_stream&& stream) : server(s), ws(std::move(stream)) {}

  void run(http::request<http::empty_body> req) {
    beast::get_lowest_layer(ws).expires_never();
    auto timeouts = websocket::stream_base::timeout::suggested(beast::role_type::server);
    timeouts.idle_timeout = std::chrono::seconds(20);
    timeouts.keep_alive_pings = true;
    ws.set_option(timeouts);
    ws.read_message_max(kMaxViewerMessage);
    ws.write_buffer_bytes(1 << 16);  // a message in few writes
    ws.async_accept(req, [self = shared_from_this()](beast::error_code e) {
      if (e) return self->close();
      self->server.viewers_.push_back(self);
      ++self->server.viewers_now_;
      ++self->server.viewers_total_;
      self->server.hooks_.joined(*self);
      self->read();
    });
  }

  // Reading notices a viewer's close; a message beyond kMaxViewerMessage closes it.
  void read() {
    ws.async_read(in, [self = shared_from_this()](beast::error_code e, std::size_t) {
      if (e) return self->close();
      self->server.hooks_.said(*self, beast::buffers_to_string(self->in.data()));
      self->in.consume(self->in.size());
      self->read();
    });
  }

  void send(const Message& m, bool binary) override {
    if (closed) return;
    if (out.size() >= kMaxQueued) {
      ++server.viewers_slow_;
      server.log_("web view: closed a viewer that fell " + std::to_string(kMaxQueued) + " messages behind");
      return close();
    }
    out.emplace_back(m, binary);
    if (!writing) write_next();
  }

  void write_next() {
    if (out.empty() || closed) {
      writing = false;
      return;
    }
    writing = true;
    ws.binary(out.front().second);
    ws.async_write(asio::buffer(*out.front().first), [self = shared_from_this()](beast::error_code e, std::size_t) {
      if (e) return self->close();
      self->out.pop_front();
      self->write_next();
    });
  }

  void close() {
    if (closed) return;
    closed = true;
    out.clear();
    beast::error_code ignored;
    beast::get_lowest_layer(ws).socket().close(ignored);
    auto& list = server.viewers_;
    const auto it = std::find(list.begin(), list.end(), shared_from_this());
    if (it != list.end()) {
      list.erase(it);
      --server.viewers_now_;
      server.hooks_.left();
    }
  }
};

// ------------------------------------------------------- the page's requests

struct ViewServer::HttpSession : std::enable_shared_from_this<HttpSession> {
  ViewServer& server;
  beast::tcp_stream stream;
  beast::flat_buffer buffer;
  std::optional<http::request_parser<http::empty_body>> parser;
  bool counted = true;
  std::optional<Admission::Ticket> waiting;  // in the waiting room, for a request

  HttpSession(ViewServer& s, tcp::socket&& socket) : server(s), stream(std::move(socket)) { ++server.http_sessions_; }
  ~HttpSession() {
    if (waiting) server.waiting_.leave(*waiting);
    if (counted) --server.http_sessions_;
  }

  void read() {
    waiting = server.waiting_.enter([weak = weak_from_this()] {
      if (const auto self = weak.lock()) {
        self->waiting.reset();
        self->shut();
      }
    });
    parser.emplace();
    parser->header_limit(kMaxRequestBytes);
    stream.expires_after(server.waiting_.deadline());
    http::async_read(stream, buffer, *parser, [self = shared_from_this()](beast::error_code e, std::size_t) {
      self->on_request(e);
    });
  }

  void on_request(beast::error_code e) {
    if (waiting) server.waiting_.leave(*waiting);
    waiting.reset();
    if (e == http::error::end_of_stream || e == asio::error::operation_aborted || e == beast::error::timeout) {
      return shut();
    }
    if (e) {
      ++server.bad_requests_;
      return respond(http::status::bad_request, "text/plain", "malformed request\n", false, 11);
    }
    auto req = parser->release();
    const auto target = parse_target(std::string_view(req.target().data(), req.target().size()));
    if (req.method() != http::verb::get && req.method() != http::verb::head) {
      return respond(http::status::method_not_allowed, "text/plain", "only GET\n", false, req.version());
    }
    const bool token_ok = !server.needs_token() || same_token(target.token, server.settings_.token);
    if (websocket::is_upgrade(req)) {
      if (target.path != "/ws") return respond(http::status::not_found, "text/plain", "no such socket\n", false, req.version());
      if (!token_ok) {
        ++server.refused_token_;
        return respond(http::status::forbidden, "text/plain", "wrong or missing token\n", false, req.version());
      }
      if (server.viewers_.size() >= server.settings_.max_viewers) {
        ++server.refused_full_;
        return respond(http::status::service_unavailable, "text/plain", "too many viewers ([web] max_viewers)\n", false,
                       req.version());
      }
      counted = false;
      --server.http_sessions_;
      std::make_shared<WsViewer>(server, std::move(stream))->run(std::move(req));
      return;
    }
    const bool keep = req.keep_alive();
    const auto ok = [&](const char* type, std::string_view body) { respond(http::status::ok, type, body, keep, req.version()); };
    if (target.path == "/" || target.path == "/index.html") {
      if (!token_ok) {
        ++server.refused_token_;
        return respond(http::status::forbidden, "text/html", web_assets::refused_html, keep, req.version());
      }
      return ok("text/html; charset=utf-8", web_assets::index_html);
    }
    // The page's code and the library: nothing of the stream's.
    // Every browser asks for one: an empty answer, not a 404 in the console.
    if (target.path == "/favicon.ico") return respond(http::status::no_content, "image/x-icon", {}, keep, req.version());
    if (target.path == "/view.js") return ok("text/javascript", web_assets::view_js);
    if (target.path == "/view.css") return ok("text/css", web_assets::view_css);
    if (target.path == "/dygraph.min.js") return ok("text/javascript", server.library_.js);
    if (target.path == "/dygraph.min.css") return ok("text/css", server.library_.css);
    respond(http::status::not_found, "text/plain", "not found\n", keep, req.version());
  }

  void respond(http::status status, const char* type, std::string_view body, bool keep, unsigned version) {
    auto res = std::make_shared<http::response<http::string_body>>(status, version);
    res->set(http::field::server, "dnfkitd");
    res->set(http::field::content_type, type);
    res->set(http::field::cache_control, "no-store");
    res->keep_alive(keep);
    res->body() = std::string(body);
    res->prepare_payload();
    http::async_write(stream, *res, [self = shared_from_this(), res](beast::error_code e, std::size_t) {
      if (e || !res->keep_alive()) return self->shut();
      self->read();
    });
  }

  void shut() {
    beast::error_code ignored;
    stream.socket().shutdown(tcp::socket::shutdown_both, ignored);
    stream.socket().close(ignored);
  }
};

// ----------------------------------------------------------------- server

ViewServer::ViewServer(ServerSettings settings, Library library, Hooks hooks, Log log)
    : settings_(std::move(settings)), library_(std::move(library)), hooks_(std::move(hooks)),
      log_(std::move(log)), waiting_(kRequestSeconds, kMaxWaiting) {}

ViewServer::~ViewServer() { close_all(); }

bool ViewServer::needs_token() const { return !is_loopback(settings_.address) || !settings_.token.empty(); }

void ViewServer::listen() {
  try {
    const tcp::endpoint at(asio::ip::make_address(settings_.address), settings_.port);
    acceptor_.emplace(io_);
    acceptor_->open(at.protocol());
    acceptor_->set_option(asio::socket_base::reuse_address(true));
    acceptor_->bind(at);
    acceptor_->listen();
  } catch (const std::exception& e) {
    throw std::runtime_error("web.port: cannot serve the view on " + settings_.address + ":" + std::to_string(settings_.port) +
                             ": " + e.what());
  }
  accept();
}

void ViewServer::accept() {
  acceptor_->async_accept([this](beast::error_code e, tcp::socket socket) {
    if (e == asio::error::operation_aborted) return;
    if (!e) {
      if (http_sessions_ >= kMaxWaiting + 1) {
        // A bounded number of sockets: this one is refused, and the oldest
        // idle connection makes room, so that a person's retry gets in.
        waiting_.evict_oldest();
        beast::error_code ignored;
        socket.close(ignored);
      } else {
        std::make_shared<HttpSession>(*this, std::move(socket))->read();
      }
    }
    accept();
  });
}

void ViewServer::each_viewer(const std::function<void(Viewer&)>& f) {
  for (const auto& v : std::vector(viewers_.begin(), viewers_.end())) f(*v);
}

void ViewServer::close_all() {
  for (const auto& v : std::vector(viewers_.begin(), viewers_.end())) {
    v->closed = true;
    beast::error_code ignored;
    beast::get_lowest_layer(v->ws).socket().close(ignored);
  }
  viewers_.clear();
}

nlohmann::json ViewServer::counters() const {
  return {{"address", settings_.address},
          {"port", settings_.port},
          {"viewers", viewers_now_.load()},
          {"viewers_total", viewers_total_.load()},
          {"refused_token", refused_token_.load()},
          {"refused_full", refused_full_.load()},
          {"bad_requests", bad_requests_.load()},
          {"viewers_too_slow", viewers_slow_.load()}};
}

}  // namespace dnfkit::daemon::web
