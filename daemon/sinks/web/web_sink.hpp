#pragma once
// [web]: the live view in the browser. dnfkitd serves a page (sinks/web/,
// built into the binary) and Debian's dygraphs (libjs-dygraphs, from
// /usr/share/javascript/dygraphs) over HTTP, and the data over a WebSocket
// (http_server.hpp), on a thread of its own; what it shows is the view
// model's (view_model.hpp: decimated traces, spectra, marks), and once a
// second the daemon's status (the metadata's counters).
//
// The source's thread only copies each frame's values into a lock-free
// queue (no allocation, no lock); the decimation, the spectra and the
// network all run on the view's thread. A full queue drops frames for the
// view only (counted).
//
// Each viewer gets the channels its page has on screen (it sends
// {"visible": [indices]}; the first kDefaultShown until then), and the 10 s
// history of a channel when it comes into view: at 64 channels a browser
// showing 5 panels gets a twelfth of the data, and only the spectra some
// viewer shows are computed. Text messages are JSON: {"type":
// "hello"|"marks"|"status", ...}.

#include <functional>
#include <memory>
#include <string>

#include <nlohmann/json.hpp>

#include "frame_sink.hpp"
#include "sinks/web/http_server.hpp"
#include "sink_types.hpp"

namespace dnfkit::daemon {

/// [web]'s keys: the server's settings and whether it is on.
struct WebSinkSettings final : SinkSettings {
  bool enabled = false;
  /// token: [stream] token unless [web] gives its own, one secret to hand out.
  web::ServerSettings server;

  [[nodiscard]] std::string summary() const override;
  /// The view when enabled, else nothing; its status line is the daemon's metadata.
  [[nodiscard]] std::unique_ptr<FrameSink> make(const SinkContext& context) const override;
};

class WebSink final : public FrameSink {
 public:
  /// Channels a viewer gets until its page says which it has on screen.
  static constexpr std::size_t kDefaultShown = 8;
  /// The dygraphs of Debian's libjs-dygraphs.
  static constexpr const char* kDygraphsDir = "/usr/share/javascript/dygraphs";

  /// The status line's metadata (counters, source, fs, clients) with the
  /// weight distances of these channels (labels) only: those some viewer
  /// shows, since each reads all of its net's weights under the chains' lock.
  using Status = std::function<nlohmann::json(const std::vector<std::string>& shown)>;
  using Log = std::function<void(const std::string&)>;
  /// `status` is called on the view's thread, once a second while someone watches.
  WebSink(web::ServerSettings settings, Status status, Log log);
  ~WebSink() override;

  [[nodiscard]] std::string_view name() const override { return "web view"; }
  /// Binds the port (throws naming [web] port when taken) and starts the thread.
  void start(const StreamDescription& stream) override;
  void frame(const SinkFrame& frame) override;
  void gap(const SinkGap& gap) override;
  void note(std::uint64_t sample, const std::string& text) override;
  void status(nlohmann::json& counters) const override;
  void stop() override;
  void join() override;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace dnfkit::daemon
