#include "web_sink.hpp"

#include <pthread.h>
#include <sched.h>

#include <algorithm>
#include <atomic>
#include <bit>
#include <boost/asio/ip/tcp.hpp>
#include <boost/asio/steady_timer.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/http.hpp>
#include <boost/beast/websocket.hpp>
#include <boost/lockfree/spsc_queue.hpp>
#include <cmath>
#include <cstring>
#include <deque>
#include <filesystem>
#include <fstream>
#include <limits>
#include <list>
#include <mutex>
#include <sstream>
#include <stdexcept>
#include <thread>

#include "dnfkit/dsp/delay_line.hpp"
#include "dnfkit/dsp/trigger_onsets.hpp"
#include "dnfkit/dsp/welch.hpp"
#include "dnfkit/pipeline/channels.hpp"
#include "requests.hpp"
#include "web_assets.hpp"

namespace dnfkit::daemon {
namespace {

namespace asio = boost::asio;
namespace beast = boost::beast;
namespace http = beast::http;
namespace websocket = beast::websocket;
using tcp = asio::ip::tcp;

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
// Traces to the viewers 5 times a second, as often as the page redraws: each
// message costs the machine a wake-up of the network stack, whatever its size.
constexpr auto kTick = std::chrono::milliseconds(200);
constexpr int kTicksPerSpectrum = 5;                    // spectra and status once a second
constexpr std::size_t kMaxHttpSessions = 64;            // connections not (yet) viewers
constexpr std::size_t kMaxRequestBytes = 8192;          // a request's header
constexpr std::size_t kMaxViewerMessage = 4096;         // what a viewer may send
constexpr double kSpectrumSegments = 4;                 // seconds of signal for each spectrum (half-overlapped 1 s segments)

// "%xx" and "+" decoded, as a query string carries them.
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

struct Target {
  std::string path;
  std::string token;  // the query's token=..., decoded
};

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

std::string read_file(const std::filesystem::path& file) {
  std::ifstream in(file, std::ios::binary);
  if (!in) throw std::runtime_error("cannot read " + file.string());
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

template <class T>
void put(std::string& out, T value) {
  char bytes[sizeof(T)];
  std::memcpy(bytes, &value, sizeof(T));  // little endian: the hosts dnfkitd builds for
  out.append(bytes, sizeof(T));
}

using Message = std::shared_ptr<const std::string>;

}  // namespace

struct WebSink::Impl {
  struct Viewer;
  struct HttpSession;

  WebSinkSettings settings;
  Status status_of;
  Log log;

  // The layout, from start().
  double fs = 0;
  struct Channel {
    std::string label, unit;
    std::size_t signal = 0;                // in SinkFrame::raw
    std::vector<std::size_t> references;  // in SinkFrame::raw
    std::size_t output = 0;                // in SinkFrame::cleaned
    std::size_t delay = 0;                 // samples: the output's lag behind its inputs
    std::size_t first_series = 0;          // signal, references..., output, remover
  };
  std::vector<Channel> channels;
  std::size_t series = 0;
  std::optional<std::size_t> trigger;  // in SinkFrame::cleaned
  std::size_t record_width = 0;        // sample, the series' values, the trigger
  std::size_t bucket_samples = 1;
  nlohmann::json hello;

  // Source thread -> view thread.
  std::unique_ptr<boost::lockfree::spsc_queue<double>> queue;
  std::vector<double> record;  // the source thread's scratch
  struct GapMark {
    std::uint64_t first, count;
    bool bridged;
    std::string reason;
  };
  std::mutex events_mutex;
  std::vector<GapMark> new_gaps;
  std::vector<std::pair<std::uint64_t, std::string>> new_notes;
  std::atomic<std::uint64_t> frames_dropped{0}, viewers_now{0}, viewers_total{0}, refused_token{0}, refused_full{0},
      bad_requests{0}, viewers_slow{0};
  std::atomic<bool> running{false};

  // The view thread's (the counter before the io_context: the sessions that
  // its destructor destroys count themselves out).
  std::size_t http_sessions = 0;
  // Sessions waiting for a request, oldest first: a newcomer beyond
  // kMaxHttpSessions closes the oldest, so that idle connections cannot
  // keep a person out (the stream's waiting-room rule, admission.hpp).
  std::list<std::weak_ptr<HttpSession>> idle;
  asio::io_context io;
  std::optional<tcp::acceptor> acceptor;
  std::optional<asio::steady_timer> timer;
  std::jthread thread;
  int ticks = 0;
  std::vector<double> drained;
  /// Per series, its last delay + 1 values: the inputs are shown `delay`
  /// samples late, lined up with the output (whose lines have length 1).
  std::vector<dsp::DelayLine<double>> delays;
  std::vector<float> bucket_minmax;
  std::uint64_t bucket_index = ~std::uint64_t{0};
  std::uint64_t bucket_first = 0;
  struct Bucket {
    double first;
    std::vector<float> minmax;  // [series][2]
  };
  std::deque<Bucket> history;
  std::size_t new_buckets = 0;  // the newest in history not yet sent
  std::vector<double> last_values;
  std::uint64_t last_sample = 0;
  bool have_frame = false;
  // The last kSpectrumSegments s of each channel's signal and output.
  std::size_t nperseg = 256, spectrum_length = 1024;
  std::vector<std::vector<float>> spectrum_rings;  // [2 * channel + 0 signal / 1 output]; float: half the cache
  std::size_t spectrum_at = 0, spectrum_filled = 0;
  std::optional<dsp::Welch> welch;
  std::vector<float> spectra;  // [channel][signal, output][bin], filled a group of channels each tick
  std::vector<double> spectrum_input;
  dsp::TriggerOnsets trigger_events;
  std::deque<std::uint64_t> trigger_onsets;
  std::deque<GapMark> gaps;
  std::deque<std::pair<std::uint64_t, std::string>> notes;
  bool marks_changed = false;
  std::uint64_t restarts = 0, bridged = 0;
  std::vector<bool> spectrum_shown;  // channels some viewer shows: their spectra are computed
  std::list<std::shared_ptr<Viewer>> viewers;
  std::string dygraph_js, dygraph_css;

  Impl(WebSinkSettings s, Status st, Log l) : settings(std::move(s)), status_of(std::move(st)), log(std::move(l)) {}

  [[nodiscard]] bool needs_token() const { return !is_loopback(settings.address) || !settings.token.empty(); }
  [[nodiscard]] bool token_ok(const std::string& given) const { return !needs_token() || same_token(given, settings.token); }

  void layout(const StreamDescription& stream);
  void push_record(std::uint64_t sample, std::span<const double> raw, std::span<const double> cleaned,
                   std::span<const double> removers);
  void take_frame(const double* rec);
  void finish_bucket();
  void tick();
  void compute_spectra(int group);
  void send_spectra_and_status();
  Message traces_message(std::size_t from, const std::vector<bool>& shown) const;
  Message spectra_message(const std::vector<bool>& shown) const;
  void update_spectrum_channels();
  Message marks_message() const;
  template <class F>
  void each_viewer(F&& f);
  void broadcast(const Message& m, bool binary);
  void accept();
  void welcome(const std::shared_ptr<Viewer>& v);
};

// ---------------------------------------------------------------- viewers

struct WebSink::Impl::Viewer : std::enable_shared_from_this<Viewer> {
  Impl& impl;
  websocket::stream<beast::tcp_stream> ws;
  beast::flat_buffer in;
  std::deque<std::pair<Message, bool>> out;  // message, binary
  bool writing = false, closed = false;
  /// The channels whose traces and spectra it gets: those the page has on
  /// screen ({"visible": [0, 1, ...]}), the first kDefaultShown until it says.
  std::vector<bool> shown;

  Viewer(Impl& i, beast::tcp_stream&& stream) : impl(i), ws(std::move(stream)) {
    shown.assign(i.channels.size(), false);
    for (std::size_t c = 0; c < std::min(kDefaultShown, shown.size()); ++c) shown[c] = true;
  }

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
      self->impl.viewers.push_back(self);
      ++self->impl.viewers_now;
      ++self->impl.viewers_total;
      self->impl.welcome(self);
      self->read();
    });
  }

  // A viewer says nothing the daemon needs; reading notices its close, and
  // a message beyond kMaxViewerMessage closes it.
  void read() {
    ws.async_read(in, [self = shared_from_this()](beast::error_code e, std::size_t) {
      if (e) return self->close();
      self->take_request(beast::buffers_to_string(self->in.data()));
      self->in.consume(self->in.size());
      self->read();
    });
  }

  // {"visible": [channel indices]}: from then on those channels, and their
  // history at once for those newly shown. Anything else is ignored.
  void take_request(const std::string& text) {
    const auto j = nlohmann::json::parse(text, nullptr, false);
    if (!j.is_object() || !j.contains("visible") || !j["visible"].is_array()) return;
    std::vector<bool> now(shown.size(), false);
    for (const auto& c : j["visible"]) {
      if (c.is_number_unsigned() && c.get<std::size_t>() < now.size()) now[c.get<std::size_t>()] = true;
    }
    std::vector<bool> added(now.size(), false);
    bool any = false;
    for (std::size_t c = 0; c < now.size(); ++c) any = any || (added[c] = now[c] && !shown[c]);
    shown = std::move(now);
    impl.update_spectrum_channels();
    if (any) send(impl.traces_message(0, added), true);
  }

  void send(const Message& m, bool binary) {
    if (closed) return;
    if (out.size() >= kMaxQueued) {
      ++impl.viewers_slow;
      impl.log("web view: closed a viewer that fell " + std::to_string(kMaxQueued) + " messages behind");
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
    auto& list = impl.viewers;
    const auto it = std::find(list.begin(), list.end(), shared_from_this());
    if (it != list.end()) {
      list.erase(it);
      --impl.viewers_now;
      impl.update_spectrum_channels();
    }
  }
};

// ------------------------------------------------------- the page's requests

struct WebSink::Impl::HttpSession : std::enable_shared_from_this<HttpSession> {
  Impl& impl;
  beast::tcp_stream stream;
  beast::flat_buffer buffer;
  std::optional<http::request_parser<http::empty_body>> parser;
  bool counted = true;
  std::optional<std::list<std::weak_ptr<HttpSession>>::iterator> idle_at;

  HttpSession(Impl& i, tcp::socket&& socket) : impl(i), stream(std::move(socket)) { ++impl.http_sessions; }
  ~HttpSession() {
    busy();
    if (counted) --impl.http_sessions;
  }

  void busy() {
    if (idle_at) impl.idle.erase(*idle_at);
    idle_at.reset();
  }

  void read() {
    idle_at = impl.idle.insert(impl.idle.end(), weak_from_this());
    parser.emplace();
    parser->header_limit(kMaxRequestBytes);
    stream.expires_after(std::chrono::seconds(10));
    http::async_read(stream, buffer, *parser, [self = shared_from_this()](beast::error_code e, std::size_t) {
      self->on_request(e);
    });
  }

  void on_request(beast::error_code e) {
    busy();
    if (e == http::error::end_of_stream || e == asio::error::operation_aborted || e == beast::error::timeout) {
      return shut();
    }
    if (e) {
      ++impl.bad_requests;
      return respond(http::status::bad_request, "text/plain", "malformed request\n", false, 11);
    }
    auto req = parser->release();
    const auto target = parse_target(std::string_view(req.target().data(), req.target().size()));
    if (req.method() != http::verb::get && req.method() != http::verb::head) {
      return respond(http::status::method_not_allowed, "text/plain", "only GET\n", false, req.version());
    }
    if (websocket::is_upgrade(req)) {
      if (target.path != "/ws") return respond(http::status::not_found, "text/plain", "no such socket\n", false, req.version());
      if (!impl.token_ok(target.token)) {
        ++impl.refused_token;
        return respond(http::status::forbidden, "text/plain", "wrong or missing token\n", false, req.version());
      }
      if (impl.viewers.size() >= impl.settings.max_viewers) {
        ++impl.refused_full;
        return respond(http::status::service_unavailable, "text/plain", "too many viewers ([web] max_viewers)\n", false,
                       req.version());
      }
      counted = false;
      --impl.http_sessions;
      std::make_shared<Viewer>(impl, std::move(stream))->run(std::move(req));
      return;
    }
    const bool keep = req.keep_alive();
    if (target.path == "/" || target.path == "/index.html") {
      if (!impl.token_ok(target.token)) {
        ++impl.refused_token;
        return respond(http::status::forbidden, "text/html", web_assets::refused_html, keep, req.version());
      }
      return respond(http::status::ok, "text/html; charset=utf-8", web_assets::index_html, keep, req.version());
    }
    // The page's code and the library: nothing of the stream's.
    // Every browser asks for one: an empty answer, not a 404 in the console.
    if (target.path == "/favicon.ico") return respond(http::status::no_content, "image/x-icon", {}, keep, req.version());
    if (target.path == "/view.js") return respond(http::status::ok, "text/javascript", web_assets::view_js, keep, req.version());
    if (target.path == "/view.css") return respond(http::status::ok, "text/css", web_assets::view_css, keep, req.version());
    if (target.path == "/dygraph.min.js") return respond(http::status::ok, "text/javascript", impl.dygraph_js, keep, req.version());
    if (target.path == "/dygraph.min.css") return respond(http::status::ok, "text/css", impl.dygraph_css, keep, req.version());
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

// ---------------------------------------------------------------- the view

void WebSink::Impl::layout(const StreamDescription& stream) {
  fs = stream.fs;
  bucket_samples = std::max<std::size_t>(1, static_cast<std::size_t>(std::ceil(fs / kBucketsPerSecond)));
  hello = {{"type", "hello"},           {"stream_id", stream.id},
           {"fs", fs},                  {"bucket_samples", bucket_samples},
           {"history_seconds", kHistorySeconds}, {"token_required", needs_token()}};
  auto& jc = hello["channels"] = nlohmann::json::array();
  auto& js = hello["series"] = nlohmann::json::array();
  std::vector<std::string> labels;
  for (const auto& r : stream.raw) labels.push_back(r.label);
  const auto raw_index = [&](const std::string& name) { return pipeline::find_channel(labels, name, "web view"); };
  double mains = 0;
  for (std::size_t k = 0; k < stream.cleaned.size(); ++k) {
    const auto& s = stream.cleaned_settings[k];
    if (s.value("output", "") != "dnf") continue;
    Channel c;
    c.label = stream.cleaned[k].label;
    c.unit = stream.cleaned[k].unit;
    c.output = k;
    c.signal = raw_index(s["signal"].get<std::string>());
    const auto& refs = s["reference"];
    std::vector<std::string> names = refs.is_array() ? refs.get<std::vector<std::string>>() : std::vector{refs.get<std::string>()};
    for (const auto& r : names) c.references.push_back(raw_index(r));
    c.delay = s["filter"].value("delay_samples", std::size_t{0});
    mains = s["filter"].value("mains_hz", 0.0);
    c.first_series = series;
    const auto add = [&](const std::string& kind, const std::string& source) {
      js.push_back({{"channel", channels.size()}, {"kind", kind}, {"source", source}});
      ++series;
    };
    add("signal", s["signal"].get<std::string>());
    for (const auto& r : names) add("reference", r);
    add("output", c.label);
    add("remover", c.label);
    jc.push_back({{"label", c.label}, {"unit", c.unit}, {"signal", s["signal"]}, {"references", names},
                  {"delay_samples", c.delay}, {"warmup_samples", s["filter"].value("warmup_samples", std::size_t{0})},
                  {"first_series", c.first_series}, {"series", names.size() + 3}});
    channels.push_back(std::move(c));
  }
  hello["mains_hz"] = mains;
  if (stream.trigger) trigger = stream.cleaned.size();
  hello["trigger"] = stream.trigger ? nlohmann::json(stream.trigger->label) : nlohmann::json();
  record_width = 1 + series + (trigger ? 1 : 0);
  // Half a second of frames may wait for the view's thread (it takes them
  // every 0.2 s): a small footprint beside the chains' weights in the cache.
  queue = std::make_unique<boost::lockfree::spsc_queue<double>>(
      static_cast<std::size_t>(std::ceil(0.5 * fs)) * record_width + record_width);
  record.resize(record_width);
  drained.resize(record_width);
  for (const auto& c : channels) {
    for (std::size_t k = 0; k < c.references.size() + 3; ++k) {
      const bool input = k < 1 + c.references.size();
      auto& line = delays.emplace_back(input ? c.delay + 1 : 1);
      for (std::size_t n = 0; n < line.size(); ++n) line.push(kNaN);  // nothing to show until the line is full
    }
  }
  bucket_minmax.assign(2 * series, std::numeric_limits<float>::quiet_NaN());
  last_values.assign(series, kNaN);
  nperseg = std::bit_ceil(static_cast<std::size_t>(std::max(16.0, std::round(fs))));
  spectrum_length = static_cast<std::size_t>(kSpectrumSegments) * nperseg;
  spectrum_rings.assign(2 * channels.size(), std::vector<float>(spectrum_length, 0.0F));
  spectra.assign(2 * channels.size() * (nperseg / 2 + 1), std::numeric_limits<float>::quiet_NaN());
  spectrum_shown.assign(channels.size(), false);
  welch.emplace(dsp::WelchConfig{.fs = fs, .window = {}, .nperseg = nperseg, .noverlap = {}, .nfft = {},
                                 .detrend = dsp::Detrend::constant, .scaling = dsp::SpectrumScaling::density,
                                 .average = dsp::SpectrumAverage::mean});
}

void WebSink::Impl::finish_bucket() {
  if (bucket_index == ~std::uint64_t{0}) return;
  history.push_back({static_cast<double>(bucket_first), bucket_minmax});
  ++new_buckets;
  const auto keep = static_cast<std::size_t>(kHistorySeconds * fs / static_cast<double>(bucket_samples)) + 1;
  while (history.size() > keep) history.pop_front();
  new_buckets = std::min(new_buckets, history.size());
  std::fill(bucket_minmax.begin(), bucket_minmax.end(), std::numeric_limits<float>::quiet_NaN());
  bucket_index = ~std::uint64_t{0};
}

void WebSink::Impl::take_frame(const double* rec) {
  const auto sample = static_cast<std::uint64_t>(rec[0]);
  const double* values = rec + 1;
  // Buckets are aligned to the counter, so that a gap ends one.
  const auto index = sample / bucket_samples;
  if (index != bucket_index) {
    finish_bucket();
    bucket_index = index;
    bucket_first = sample;
  }
  for (std::size_t s = 0; s < series; ++s) {
    delays[s].push(values[s]);
    const double v = delays[s][delays[s].size() - 1];
    last_values[s] = v;
    if (!std::isfinite(v)) continue;
    const auto f = static_cast<float>(v);
    float& lo = bucket_minmax[2 * s];
    float& hi = bucket_minmax[2 * s + 1];
    if (std::isnan(lo) || f < lo) lo = f;
    if (std::isnan(hi) || f > hi) hi = f;
  }
  for (std::size_t c = 0; c < channels.size(); ++c) {
    spectrum_rings[2 * c][spectrum_at] = static_cast<float>(values[channels[c].first_series]);
    spectrum_rings[2 * c + 1][spectrum_at] = static_cast<float>(values[channels[c].first_series + 1 + channels[c].references.size()]);
  }
  spectrum_at = (spectrum_at + 1) % spectrum_length;
  spectrum_filled = std::min(spectrum_filled + 1, spectrum_length);
  if (trigger) {
    if (trigger_events.onset(values[series])) {
      trigger_onsets.push_back(sample);
      marks_changed = true;
    }
  }
  last_sample = sample;
  have_frame = true;
}

// The channels' indices, padded to 8 bytes.
void put_channels(std::string& m, const std::vector<std::size_t>& list) {
  for (const auto c : list) put<std::uint32_t>(m, static_cast<std::uint32_t>(c));
  if (list.size() % 2 == 1) put<std::uint32_t>(m, 0);
}

std::vector<std::size_t> chosen(const std::vector<bool>& shown) {
  std::vector<std::size_t> list;
  for (std::size_t c = 0; c < shown.size(); ++c) {
    if (shown[c]) list.push_back(c);
  }
  return list;
}

Message WebSink::Impl::traces_message(std::size_t from, const std::vector<bool>& shown) const {
  const auto list = chosen(shown);
  std::vector<std::size_t> picked;  // the series of those channels
  for (const auto c : list) {
    const auto& ch = channels[c];
    for (std::size_t k = 0; k < ch.references.size() + 3; ++k) picked.push_back(ch.first_series + k);
  }
  const std::size_t b = history.size() - from;
  auto m = std::make_shared<std::string>();
  m->reserve(24 + 4 * list.size() + 8 * (picked.size() + b) + 8 * b * picked.size());
  put<std::uint32_t>(*m, 1);
  put<std::uint32_t>(*m, static_cast<std::uint32_t>(picked.size()));
  put<std::uint32_t>(*m, static_cast<std::uint32_t>(b));
  put<std::uint32_t>(*m, static_cast<std::uint32_t>(list.size()));
  put_channels(*m, list);
  put<double>(*m, static_cast<double>(last_sample));
  for (const auto s : picked) put<double>(*m, last_values[s]);
  for (std::size_t k = from; k < history.size(); ++k) put<double>(*m, history[k].first);
  for (std::size_t k = from; k < history.size(); ++k) {
    for (const auto s : picked) {
      put<float>(*m, history[k].minmax[2 * s]);
      put<float>(*m, history[k].minmax[2 * s + 1]);
    }
  }
  return m;
}

Message WebSink::Impl::spectra_message(const std::vector<bool>& shown) const {
  const auto list = chosen(shown);
  const std::size_t bins = nperseg / 2 + 1;
  auto m = std::make_shared<std::string>();
  put<std::uint32_t>(*m, 2);
  put<std::uint32_t>(*m, static_cast<std::uint32_t>(list.size()));
  put<std::uint32_t>(*m, static_cast<std::uint32_t>(bins));
  put<std::uint32_t>(*m, 0);
  put_channels(*m, list);
  for (std::size_t k = 0; k < bins; ++k) put<float>(*m, static_cast<float>(static_cast<double>(k) * fs / static_cast<double>(nperseg)));
  for (const auto c : list) {
    m->append(reinterpret_cast<const char*>(spectra.data() + 2 * c * bins), 2 * bins * sizeof(float));
  }
  return m;
}

void WebSink::Impl::update_spectrum_channels() {
  std::fill(spectrum_shown.begin(), spectrum_shown.end(), false);
  for (const auto& v : viewers) {
    for (std::size_t c = 0; c < spectrum_shown.size(); ++c) spectrum_shown[c] = spectrum_shown[c] || v->shown[c];
  }
}

Message WebSink::Impl::marks_message() const {
  nlohmann::json j{{"type", "marks"}, {"restarts", restarts}, {"bridged", bridged}};
  auto& g = j["gaps"] = nlohmann::json::array();
  for (const auto& x : gaps) g.push_back({{"first", x.first}, {"count", x.count}, {"bridged", x.bridged}, {"reason", x.reason}});
  j["triggers"] = trigger_onsets;
  auto& n = j["notes"] = nlohmann::json::array();
  for (const auto& [sample, text] : notes) n.push_back({{"sample", sample}, {"text", text}});
  return std::make_shared<std::string>(j.dump());
}

template <class F>
void WebSink::Impl::each_viewer(F&& f) {
  // send() may close a viewer, which leaves the list.
  for (const auto& v : std::vector(viewers.begin(), viewers.end())) f(*v);
}

void WebSink::Impl::broadcast(const Message& m, bool binary) {
  each_viewer([&](Viewer& v) { v.send(m, binary); });
}

void WebSink::Impl::welcome(const std::shared_ptr<Viewer>& v) {
  v->send(std::make_shared<std::string>(hello.dump()), false);
  v->send(traces_message(0, v->shown), true);
  v->send(marks_message(), false);
  update_spectrum_channels();
}

void WebSink::Impl::tick() {
  while (queue->read_available() >= record_width) {
    queue->pop(drained.data(), record_width);
    take_frame(drained.data());
  }
  {
    std::lock_guard lock(events_mutex);
    for (auto& g : new_gaps) {
      (g.bridged ? bridged : restarts) += 1;
      if (!g.bridged) finish_bucket();
      gaps.push_back(std::move(g));
      marks_changed = true;
    }
    for (auto& n : new_notes) notes.push_back(std::move(n));
    marks_changed = marks_changed || !new_notes.empty();
    new_gaps.clear();
    new_notes.clear();
  }
  // Marks older than the history are of no use to a view.
  const auto oldest = history.empty() ? 0.0 : history.front().first;
  while (!trigger_onsets.empty() && static_cast<double>(trigger_onsets.front()) < oldest) trigger_onsets.pop_front();
  while (!gaps.empty() && static_cast<double>(gaps.front().first + gaps.front().count) < oldest) gaps.pop_front();
  while (notes.size() > 20) notes.pop_front();
  if (new_buckets > 0) {
    each_viewer([&](Viewer& v) { v.send(traces_message(history.size() - new_buckets, v.shown), true); });
  }
  new_buckets = 0;
  if (marks_changed && !viewers.empty()) broadcast(marks_message(), false);
  marks_changed = false;
  if (viewers.empty()) return;
  const int group = ticks++ % kTicksPerSpectrum;
  compute_spectra(group);
  if (group == kTicksPerSpectrum - 1) send_spectra_and_status();
}

// A fifth of the channels' spectra each tick, so that the view's thread
// never takes a core for long at once.
void WebSink::Impl::compute_spectra(int group) {
  if (spectrum_filled < nperseg) return;
  const std::size_t n = spectrum_filled, bins = nperseg / 2 + 1;
  spectrum_input.resize(n);
  const std::size_t c0 = channels.size() * static_cast<std::size_t>(group) / kTicksPerSpectrum;
  const std::size_t c1 = channels.size() * static_cast<std::size_t>(group + 1) / kTicksPerSpectrum;
  for (std::size_t r = 2 * c0; r < 2 * c1; ++r) {
    if (!spectrum_shown[r / 2]) continue;
    const auto& ring = spectrum_rings[r];
    // The ring from its oldest sample on.
    bool finite = true;
    for (std::size_t k = 0; k < n; ++k) {
      spectrum_input[k] = ring[(spectrum_at + spectrum_length - n + k) % spectrum_length];
      finite = finite && std::isfinite(spectrum_input[k]);
    }
    float* out = spectra.data() + r * bins;
    if (!finite) {
      std::fill(out, out + bins, std::numeric_limits<float>::quiet_NaN());
      continue;
    }
    const auto psd = welch->estimate(spectrum_input);
    for (std::size_t k = 0; k < bins; ++k) out[k] = static_cast<float>(psd.power[k]);
  }
}

void WebSink::Impl::send_spectra_and_status() {
  if (spectrum_filled >= nperseg) {
    each_viewer([&](Viewer& v) { v.send(spectra_message(v.shown), true); });
  }
  nlohmann::json j{{"type", "status"}};
  try {
    std::vector<std::string> shown;
    for (std::size_t c = 0; c < channels.size(); ++c) {
      if (spectrum_shown[c]) shown.push_back(channels[c].label);
    }
    j["metadata"] = status_of(shown);
  } catch (const std::exception& e) {
    j["error"] = e.what();
  }
  // The recording's size, as the file system has it.
  if (const auto* rec = j["metadata"]["counters"].contains("recording") ? &j["metadata"]["counters"]["recording"] : nullptr) {
    std::error_code e;
    const auto size = std::filesystem::file_size(rec->value("file", ""), e);
    j["recording_bytes"] = e ? nlohmann::json() : nlohmann::json(size);
  }
  broadcast(std::make_shared<std::string>(j.dump()), false);
}

void WebSink::Impl::accept() {
  acceptor->async_accept([this](beast::error_code e, tcp::socket socket) {
    if (e == asio::error::operation_aborted) return;
    if (!e) {
      if (http_sessions >= kMaxHttpSessions && !idle.empty()) {
        if (const auto oldest = idle.front().lock()) {
          oldest->busy();
          oldest->shut();
        } else {
          idle.pop_front();
        }
      }
      if (http_sessions >= kMaxHttpSessions + 1) {
        beast::error_code ignored;
        socket.close(ignored);  // every session busy: a bounded number of sockets
      } else {
        std::make_shared<HttpSession>(*this, std::move(socket))->read();
      }
    }
    accept();
  });
}

// ------------------------------------------------------------------- sink

WebSink::WebSink(const WebSinkSettings& settings, Status status, Log log)
    : impl_(std::make_unique<Impl>(settings, std::move(status), std::move(log))) {}

WebSink::~WebSink() {
  stop();
  join();
  impl_->viewers.clear();  // their sockets closed while the io_context lives
}

void WebSink::start(const StreamDescription& stream) {
  auto& i = *impl_;
  const std::filesystem::path lib = kDygraphsDir;
  try {
    i.dygraph_js = read_file(lib / "dygraph.min.js");
    i.dygraph_css = read_file(lib / "dygraph.min.css");
  } catch (const std::exception& e) {
    throw std::runtime_error(std::string("web.enabled: the live view needs Debian's libjs-dygraphs (") + e.what() + ")");
  }
  i.layout(stream);
  try {
    const tcp::endpoint at(asio::ip::make_address(i.settings.address), i.settings.port);
    i.acceptor.emplace(i.io);
    i.acceptor->open(at.protocol());
    i.acceptor->set_option(asio::socket_base::reuse_address(true));
    i.acceptor->bind(at);
    i.acceptor->listen();
  } catch (const std::exception& e) {
    throw std::runtime_error("web.port: cannot serve the view on " + i.settings.address + ":" +
                             std::to_string(i.settings.port) + ": " + e.what());
  }
  i.accept();
  i.timer.emplace(i.io);
  i.running = true;
  i.thread = std::jthread([&i] {
    // The view is best effort: SCHED_IDLE, whatever scheduling the daemon
    // runs with ([processing] realtime_priority), so that any thread of the
    // chains or the source that wakes takes its core at once (a nice value
    // alone left the chains' p99 handling time 25 % higher with a viewer).
    // On a machine with no idle time the view falls behind and drops
    // frames for itself only (counted), never for the stream.
    const sched_param idle{};
    (void)pthread_setschedparam(pthread_self(), SCHED_IDLE, &idle);
    std::function<void(beast::error_code)> on_tick = [&](beast::error_code e) {
      if (e) return;
      i.tick();
      i.timer->expires_after(kTick);
      i.timer->async_wait(on_tick);
    };
    i.timer->expires_after(kTick);
    i.timer->async_wait(on_tick);
    i.io.run();
  });
}

// One instant into the queue (the source's thread): the series' values and
// the trigger. No removers: a bridged instant's, shown as none.
void WebSink::Impl::push_record(std::uint64_t sample, std::span<const double> raw, std::span<const double> cleaned,
                                std::span<const double> removers) {
  double* r = record.data();
  r[0] = static_cast<double>(sample);
  double* v = r + 1;
  for (std::size_t c = 0; c < channels.size(); ++c) {
    const auto& ch = channels[c];
    *v++ = raw[ch.signal];
    for (const auto ref : ch.references) *v++ = raw[ref];
    *v++ = cleaned[ch.output];
    *v++ = removers.empty() ? kNaN : removers[c];
  }
  if (trigger) *v = cleaned[*trigger];
  if (queue->write_available() < record_width) {
    ++frames_dropped;
    return;
  }
  queue->push(r, record_width);
}

void WebSink::frame(const SinkFrame& f) {
  if (impl_->running) impl_->push_record(f.sample, f.raw, f.cleaned, f.removers);
}

void WebSink::gap(const SinkGap& g) {
  auto& i = *impl_;
  if (!i.running) return;
  {
    std::lock_guard lock(i.events_mutex);
    i.new_gaps.push_back({g.first, g.count, g.bridged, std::string(g.reason)});
  }
  if (!g.bridged || g.frames.empty()) return;
  // The frames the chains made for a bridged gap: held inputs, no remover.
  const std::size_t width = g.frames.size() / g.count;
  for (std::uint64_t k = 0; k < g.count; ++k) i.push_record(g.first + k, g.held_raw, g.frames.subspan(k * width, width), {});
}

void WebSink::note(std::uint64_t sample, const std::string& text) {
  auto& i = *impl_;
  if (!i.running) return;
  std::lock_guard lock(i.events_mutex);
  i.new_notes.emplace_back(sample, text);
}

void WebSink::status(nlohmann::json& counters) const {
  const auto& i = *impl_;
  counters["web"] = {{"address", i.settings.address},
                     {"port", i.settings.port},
                     {"viewers", i.viewers_now.load()},
                     {"viewers_total", i.viewers_total.load()},
                     {"refused_token", i.refused_token.load()},
                     {"refused_full", i.refused_full.load()},
                     {"bad_requests", i.bad_requests.load()},
                     {"viewers_too_slow", i.viewers_slow.load()},
                     {"frames_dropped", i.frames_dropped.load()}};
}

void WebSink::stop() {
  impl_->running = false;
  impl_->io.stop();
}

void WebSink::join() {
  if (impl_->thread.joinable()) impl_->thread.join();
}

std::unique_ptr<FrameSink> make_web_sink(const DaemonConfig& config, WebSink::Status status, WebSink::Log log) {
  if (!config.web.enabled) return nullptr;
  return std::make_unique<WebSink>(config.web, std::move(status), std::move(log));
}

}  // namespace dnfkit::daemon
