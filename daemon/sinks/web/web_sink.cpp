#include "sinks/web/web_sink.hpp"

#include <pthread.h>
#include <sched.h>

#include <atomic>
#include <boost/asio/steady_timer.hpp>
#include <boost/lockfree/spsc_queue.hpp>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <mutex>
#include <optional>
#include <sstream>
#include <stdexcept>
#include <thread>

#include "config.hpp"
#include "pipeline.hpp"
#include "sinks/stream_sink.hpp"

namespace dnfkit::daemon {
namespace {

// Traces to the viewers 5 times a second, as often as the page redraws: each
// message costs the machine a wake-up of the network stack, whatever its size.
constexpr auto kTick = std::chrono::milliseconds(200);

std::string read_file(const std::filesystem::path& file) {
  std::ifstream in(file, std::ios::binary);
  if (!in) throw std::runtime_error("cannot read " + file.string());
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

}  // namespace

struct WebSink::Impl {
  web::ServerSettings settings;
  Status status_of;
  Log log;

  // From start().
  std::optional<web::ViewModel> model;
  // Source thread -> view thread.
  std::unique_ptr<boost::lockfree::spsc_queue<double>> queue;
  std::vector<double> record;  // the source thread's scratch
  std::mutex events_mutex;
  std::vector<web::ViewModel::GapMark> new_gaps;
  std::vector<std::pair<std::uint64_t, std::string>> new_notes;
  std::atomic<std::uint64_t> frames_dropped{0};
  std::atomic<bool> running{false};

  // The view thread's.
  std::optional<web::ViewServer> server;
  std::optional<boost::asio::steady_timer> timer;
  std::jthread thread;
  int ticks = 0;
  std::vector<double> drained;
  std::vector<bool> spectrum_shown;  // channels some viewer shows: their spectra are computed

  Impl(web::ServerSettings s, Status st, Log l) : settings(std::move(s)), status_of(std::move(st)), log(std::move(l)) {}

  void push_record(std::uint64_t sample, std::span<const double> raw, std::span<const double> cleaned,
                   std::span<const double> removers);
  void update_spectrum_channels();
  void joined(web::ViewServer::Viewer& v);
  void said(web::ViewServer::Viewer& v, const std::string& text);
  void tick();
  void send_spectra_and_status();
};

void WebSink::Impl::update_spectrum_channels() {
  std::fill(spectrum_shown.begin(), spectrum_shown.end(), false);
  server->each_viewer([&](web::ViewServer::Viewer& v) {
    for (std::size_t c = 0; c < spectrum_shown.size(); ++c) spectrum_shown[c] = spectrum_shown[c] || v.shown[c];
  });
}

void WebSink::Impl::joined(web::ViewServer::Viewer& v) {
  v.shown.assign(model->channels(), false);
  for (std::size_t c = 0; c < std::min(kDefaultShown, v.shown.size()); ++c) v.shown[c] = true;
  v.send(model->hello(), false);
  v.send(model->traces(0, v.shown), true);
  v.send(model->marks(), false);
  update_spectrum_channels();
}

// {"visible": [channel indices]}: from then on those channels, and their
// history at once for those newly shown. Anything else is ignored: a
// viewer says nothing else the daemon needs.
void WebSink::Impl::said(web::ViewServer::Viewer& v, const std::string& text) {
  const auto j = nlohmann::json::parse(text, nullptr, false);
  if (!j.is_object() || !j.contains("visible") || !j["visible"].is_array()) return;
  std::vector<bool> now(v.shown.size(), false);
  for (const auto& c : j["visible"]) {
    if (c.is_number_unsigned() && c.get<std::size_t>() < now.size()) now[c.get<std::size_t>()] = true;
  }
  std::vector<bool> added(now.size(), false);
  bool any = false;
  for (std::size_t c = 0; c < now.size(); ++c) any = any || (added[c] = now[c] && !v.shown[c]);
  v.shown = std::move(now);
  update_spectrum_channels();
  if (any) v.send(model->traces(0, added), true);
}

void WebSink::Impl::tick() {
  while (queue->read_available() >= drained.size()) {
    queue->pop(drained.data(), drained.size());
    model->take(drained);
  }
  {
    std::lock_guard lock(events_mutex);
    for (auto& g : new_gaps) model->add_gap(std::move(g));
    for (auto& [sample, text] : new_notes) model->add_note(sample, std::move(text));
    new_gaps.clear();
    new_notes.clear();
  }
  const bool marks_changed = model->take_marks_changed();
  if (const auto fresh = model->new_buckets(); fresh > 0) {
    const auto from = model->history_size() - fresh;
    server->each_viewer([&](web::ViewServer::Viewer& v) { v.send(model->traces(from, v.shown), true); });
  }
  model->forget_new_buckets();
  if (!server->has_viewers()) return;
  if (marks_changed) {
    const auto marks = model->marks();
    server->each_viewer([&](web::ViewServer::Viewer& v) { v.send(marks, false); });
  }
  const int group = ticks++ % web::ViewModel::kSpectrumGroups;
  model->compute_spectra(group, spectrum_shown);
  if (group == web::ViewModel::kSpectrumGroups - 1) send_spectra_and_status();
}

void WebSink::Impl::send_spectra_and_status() {
  if (model->spectra_ready()) {
    server->each_viewer([&](web::ViewServer::Viewer& v) { v.send(model->spectra(v.shown), true); });
  }
  nlohmann::json j{{"type", "status"}};
  try {
    std::vector<std::string> shown;
    for (std::size_t c = 0; c < model->channels(); ++c) {
      if (spectrum_shown[c]) shown.push_back(model->label(c));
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
  const auto message = std::make_shared<std::string>(j.dump());
  server->each_viewer([&](web::ViewServer::Viewer& v) { v.send(message, false); });
}

// One instant into the queue (the source's thread).
void WebSink::Impl::push_record(std::uint64_t sample, std::span<const double> raw, std::span<const double> cleaned,
                                std::span<const double> removers) {
  model->pack(sample, raw, cleaned, removers, record);
  if (queue->write_available() < record.size()) {
    ++frames_dropped;
    return;
  }
  queue->push(record.data(), record.size());
}

WebSink::WebSink(web::ServerSettings settings, Status status, Log log)
    : impl_(std::make_unique<Impl>(std::move(settings), std::move(status), std::move(log))) {}

WebSink::~WebSink() {
  stop();
  join();
}

void WebSink::start(const StreamDescription& stream) {
  auto& i = *impl_;
  const std::filesystem::path lib = kDygraphsDir;
  web::ViewServer::Library library;
  try {
    library.js = read_file(lib / "dygraph.min.js");
    library.css = read_file(lib / "dygraph.min.css");
  } catch (const std::exception& e) {
    throw std::runtime_error(std::string("web.enabled: the live view needs Debian's libjs-dygraphs (") + e.what() + ")");
  }
  i.server.emplace(i.settings, std::move(library),
                   web::ViewServer::Hooks{.joined = [&i](web::ViewServer::Viewer& v) { i.joined(v); },
                                          .said = [&i](web::ViewServer::Viewer& v, const std::string& t) { i.said(v, t); },
                                          .left = [&i] { i.update_spectrum_channels(); }},
                   i.log);
  i.model.emplace(stream, i.server->needs_token());
  const auto width = i.model->record_width();
  // Half a second of frames may wait for the view's thread (it takes them
  // every 0.2 s): a small footprint beside the chains' weights in the cache.
  i.queue = std::make_unique<boost::lockfree::spsc_queue<double>>(static_cast<std::size_t>(std::ceil(0.5 * stream.fs)) *
                                                                       width + width);
  i.record.resize(width);
  i.drained.resize(width);
  i.spectrum_shown.assign(i.model->channels(), false);
  i.server->listen();
  i.timer.emplace(i.server->io());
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
    std::function<void(boost::system::error_code)> on_tick = [&](boost::system::error_code e) {
      if (e) return;
      i.tick();
      i.timer->expires_after(kTick);
      i.timer->async_wait(on_tick);
    };
    i.timer->expires_after(kTick);
    i.timer->async_wait(on_tick);
    i.server->run();
  });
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
  auto web = i.server ? i.server->counters()
                      : nlohmann::json{{"address", i.settings.address}, {"port", i.settings.port}};
  web["frames_dropped"] = i.frames_dropped.load();
  counters["web"] = std::move(web);
}

void WebSink::stop() {
  impl_->running = false;
  if (impl_->server) impl_->server->stop();
}

void WebSink::join() {
  if (impl_->thread.joinable()) impl_->thread.join();
}

// ------------------------------------------------------------ the table row

std::string WebSinkSettings::summary() const {
  return enabled ? "http://" + server.address + ":" + std::to_string(server.port) + "/" : "off";
}

std::unique_ptr<FrameSink> WebSinkSettings::make(const SinkContext& context) const {
  if (!enabled) return nullptr;
  const auto& config = context.config;
  auto& pipeline = context.pipeline;
  const auto& stream_server = context.server;
  auto status = [&config, &pipeline, &stream_server](const std::vector<std::string>& shown) {
    const auto wanted = [&](std::string_view label) { return std::find(shown.begin(), shown.end(), label) != shown.end(); };
    return nlohmann::json{{"counters", pipeline.status(wanted)},
                          {"fs", pipeline.description().fs},
                          {"source", {{"type", config.source_type->name}, {"origin", config.source->origin()}}},
                          {"clients", stream_clients(stream_server)}};
  };
  return std::make_unique<WebSink>(server, std::move(status), context.log);
}

namespace {

constexpr std::string_view keys[] = {"enabled", "address", "port", "token", "max_viewers"};

std::unique_ptr<SinkSettings> read(const toml::table* w, const pipeline::TomlReader& r, const DaemonConfig& c) {
  auto settings = std::make_unique<WebSinkSettings>();
  auto& s = settings->server;
  // The stream's token unless the view has its own: one secret to hand out.
  s.token = c.token;
  if (!w) return settings;
  settings->enabled = r.boolean(*w, "web.", "enabled").value_or(settings->enabled);
  read_address(*w, "web.", r, s.address);
  const auto port = r.count(*w, "web.", "port").value_or(s.port);
  if (port < 1 || port > 65535 || (settings->enabled && (port == c.port || port == c.metadata_port))) {
    r.fail(w->get("port"), "web.port", "must be 1..65535 and differ from the stream's ports");
  }
  s.port = static_cast<unsigned short>(port);
  s.max_viewers = r.count(*w, "web.", "max_viewers", 1).value_or(s.max_viewers);
  if (s.max_viewers > 64) r.fail(w->get("max_viewers"), "web.max_viewers", "must be 1..64");
  s.token = r.string(*w, "web.", "token").value_or(s.token);
  if (settings->enabled && !is_loopback(s.address) && s.token.size() < 16) {
    r.fail(w->get("address"), "web.token",
           "serving the view on " + s.address + " (not loopback) needs a token of at least 16 characters");
  }
  return settings;
}

}  // namespace

extern const SinkType web_sink_type{.table = "web", .title = "web view", .keys = keys, .read = read};

}  // namespace dnfkit::daemon
