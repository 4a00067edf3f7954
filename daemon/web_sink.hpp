#pragma once
// [web]: the live view in the browser. dnfkitd serves a page (daemon/web/,
// built into the binary) and Debian's dygraphs (libjs-dygraphs, from
// /usr/share/javascript/dygraphs) over HTTP, and the data over a WebSocket
// (Boost.Beast), on a thread of its own:
//  - per channel the inner signal and its references (delayed by the
//    chain's delay, so that they line up with the output), the DNF's output
//    and its remover, decimated to min/max pairs of kBucketsPerSecond buckets
//    a second (a spike of one sample stays in its bucket's max), 10 s kept
//    for a new viewer; with each update the exact last values;
//  - once a second a Welch spectrum per channel of the inner signal and the
//    output (dsp::Welch, 1 s Hann segments with half overlap over the last
//    4 s), and the daemon's status (the metadata's counters);
//  - gaps (bridged or restarted), trigger onsets and the guard's notes as marks.
//
// The source's thread only copies each frame's values into a lock-free
// queue (no allocation, no lock); the decimation, the spectra and the
// network all run on the view's thread. A viewer that falls behind by more
// than kMaxQueued messages is closed; a full queue drops frames for the
// view only (counted). Loopback only unless a token is set (the stream's
// rule, [web] token or else [stream] token): then every page and WebSocket
// request must carry ?token=... .
//
// The binary messages (little endian), for daemon/web/view.js:
//  - traces: u32 1, u32 series S, u32 buckets B, u32 channels C,
//    u32[C] the channels (then u32 0 if C is odd), f64 last sample, f64[S]
//    the last values, f64[B] each bucket's first sample, f32[B][S][2] min,
//    max (NaN where a series had no finite value), S being the series of
//    those C channels in order;
//  - spectra: u32 2, u32 channels C, u32 bins N, u32 0, u32[C] (then u32 0
//    if C is odd), f32[N] frequencies, f32[C][2][N] power (V^2/Hz) of the
//    signal, then of the output.
// Each viewer gets the channels its page has on screen (it sends
// {"visible": [indices]}; the first kDefaultShown until then), and the 10 s
// history of a channel when it comes into view: at 64 channels a browser
// showing 5 panels gets a twelfth of the data, and only the spectra some
// viewer shows are computed.
// Text messages are JSON: {"type": "hello"|"marks"|"status", ...}.

#include <functional>
#include <memory>
#include <string>

#include <nlohmann/json.hpp>

#include "config.hpp"
#include "frame_sink.hpp"

namespace dnfkit::daemon {

class WebSink final : public FrameSink {
 public:
  static constexpr double kBucketsPerSecond = 100;
  static constexpr double kHistorySeconds = 10;
  static constexpr std::size_t kMaxQueued = 64;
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
  WebSink(const WebSinkSettings& settings, Status status, Log log);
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

/// The web view when [web] enabled, else nothing.
std::unique_ptr<FrameSink> make_web_sink(const DaemonConfig& config, WebSink::Status status, WebSink::Log log);

}  // namespace dnfkit::daemon
