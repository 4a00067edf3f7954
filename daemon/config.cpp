#include "config.hpp"

#include <boost/asio/ip/address.hpp>
#include <cmath>
#include <functional>
#include <set>
#include <stdexcept>
#include <toml++/toml.h>

namespace dnfkit::daemon {
namespace {

struct Reader {
  std::string file;
  [[noreturn]] void fail(const std::string& key, const std::string& problem) const {
    throw std::runtime_error(file + ": " + key + ": " + problem);
  }
  void only(const toml::table& t, const std::string& where, const std::set<std::string>& keys) const {
    for (const auto& [k, v] : t) {
      if (!keys.contains(std::string(k.str()))) fail(where + std::string(k.str()), "unknown key");
    }
  }
  template <class T>
  std::optional<T> get(const toml::table& t, const std::string& where, const char* key) const {
    const auto node = t[key];
    if (!node) return std::nullopt;
    if constexpr (std::is_same_v<T, double>) {
      if (auto v = node.value<double>()) return *v;
    } else if constexpr (std::is_same_v<T, std::string>) {
      if (auto v = node.value<std::string>()) return *v;
    } else if constexpr (std::is_same_v<T, bool>) {
      if (auto v = node.value<bool>()) return *v;
    } else {
      if (auto v = node.value<long long>()) {
        if (*v < 0) fail(where + key, "must not be negative");
        return static_cast<T>(*v);
      }
    }
    fail(where + key, "has the wrong type");
  }
};

}  // namespace

bool is_loopback(const std::string& address) {
  boost::system::error_code e;
  const auto a = boost::asio::ip::make_address(address, e);
  return !e && a.is_loopback();
}

DaemonConfig load_config(const std::filesystem::path& file) {
  const Reader r{file.string()};
  toml::table t;
  try {
    t = toml::parse_file(file.string());
  } catch (const toml::parse_error& e) {
    throw std::runtime_error(file.string() + ":" + std::to_string(e.source().begin.line) + ": " + std::string(e.description()));
  }
  r.only(t, "", {"source", "channel", "stream", "record"});
  DaemonConfig c;
  const auto* source = t["source"].as_table();
  if (!source) r.fail("source", "missing: the [source] table (type = \"attys\" or \"replay\")");
  r.only(*source, "source.", {"type", "device", "rate", "gain", "accel_range", "file", "fs", "real_time", "loop"});
  c.source_type = r.get<std::string>(*source, "source.", "type").value_or("");
  if (c.source_type == "attys") {
    c.attys.device = r.get<std::string>(*source, "source.", "device").value_or("");
    if (c.attys.device.empty()) r.fail("source.device", "missing (a tty/pty path or a Bluetooth address)");
    try {
      c.attys.settings.rate = io::attys::rate_from_hz(r.get<double>(*source, "source.", "rate").value_or(250.0));
    } catch (const std::exception& e) {
      r.fail("source.rate", e.what());
    }
    if (const auto* gain = (*source)["gain"].as_array()) {
      if (gain->size() != 2) r.fail("source.gain", "expected two gains [ch1, ch2]");
      try {
        c.attys.settings.gain1 = io::attys::gain_index((*gain)[0].value<double>().value_or(0));
        c.attys.settings.gain2 = io::attys::gain_index((*gain)[1].value<double>().value_or(0));
      } catch (const std::exception& e) {
        r.fail("source.gain", e.what());
      }
    }
    c.attys.settings.accel_range = static_cast<int>(r.get<std::size_t>(*source, "source.", "accel_range").value_or(3));
    if (c.attys.settings.accel_range > 3) r.fail("source.accel_range", "must be 0..3 (2, 4, 8, 16 g)");
  } else if (c.source_type == "replay") {
    const auto f = r.get<std::string>(*source, "source.", "file");
    if (!f) r.fail("source.file", "missing (the recording to play)");
    c.replay.file = *f;
    if (c.replay.file.is_relative()) c.replay.file = file.parent_path() / c.replay.file;
    if (!std::filesystem::exists(c.replay.file)) r.fail("source.file", c.replay.file.string() + " does not exist");
    c.replay.fs = r.get<double>(*source, "source.", "fs");
    if (c.replay.fs && !(*c.replay.fs > 0)) r.fail("source.fs", "must be positive");
    c.replay.real_time = r.get<bool>(*source, "source.", "real_time").value_or(true);
    c.replay.loop = r.get<bool>(*source, "source.", "loop").value_or(false);
  } else {
    r.fail("source.type", "'" + c.source_type + "': expected \"attys\" or \"replay\"");
  }

  const auto* channels = t["channel"].as_array();
  if (!channels || channels->empty()) r.fail("channel", "missing: at least one [[channel]] with signal and reference");
  std::set<std::string> labels;
  for (std::size_t i = 0; i < channels->size(); ++i) {
    const auto* ch = (*channels)[i].as_table();
    const std::string where = "channel[" + std::to_string(i) + "].";
    if (!ch) r.fail(where, "must be a table");
    r.only(*ch, where, {"label", "signal", "reference", "unit", "taps", "layers", "learning_rate", "signal_highpass",
                        "reference_highpass", "mains"});
    ChannelRoute route;
    route.signal = r.get<std::string>(*ch, where, "signal").value_or("");
    route.reference = r.get<std::string>(*ch, where, "reference").value_or("");
    if (route.signal.empty()) r.fail(where + "signal", "missing (a source channel, e.g. \"ch1\")");
    if (route.reference.empty()) r.fail(where + "reference", "missing (a source channel, e.g. \"ch2\")");
    route.label = r.get<std::string>(*ch, where, "label").value_or(route.signal + "_dnf");
    if (!labels.insert(route.label).second) r.fail(where + "label", "'" + route.label + "' is used twice");
    route.unit = r.get<std::string>(*ch, where, "unit").value_or("V");
    route.taps = r.get<std::size_t>(*ch, where, "taps");
    route.layers = r.get<std::size_t>(*ch, where, "layers");
    route.learning_rate = r.get<double>(*ch, where, "learning_rate");
    route.signal_highpass = r.get<double>(*ch, where, "signal_highpass");
    route.reference_highpass = r.get<double>(*ch, where, "reference_highpass");
    route.mains = r.get<double>(*ch, where, "mains");
    try {
      (void)canceller_config(route, c.source_type == "attys" ? io::attys::rate_hz(c.attys.settings.rate) : c.replay.fs.value_or(250.0));
    } catch (const std::exception& e) {
      r.fail(where.substr(0, where.size() - 1), e.what());
    }
    c.channels.push_back(std::move(route));
  }

  if (const auto* s = t["stream"].as_table()) {
    r.only(*s, "stream.", {"address", "port", "metadata_port", "counter", "max_clients", "queue_seconds", "slow_client",
                           "token", "trigger", "id"});
    c.address = r.get<std::string>(*s, "stream.", "address").value_or(c.address);
    boost::system::error_code e;
    boost::asio::ip::make_address(c.address, e);
    if (e) r.fail("stream.address", "'" + c.address + "' is not an IP address");
    const auto port = r.get<std::size_t>(*s, "stream.", "port").value_or(c.port);
    const auto meta = r.get<std::size_t>(*s, "stream.", "metadata_port").value_or(c.metadata_port);
    if (port < 1 || port > 65535) r.fail("stream.port", "must be 1..65535");
    if (meta < 1 || meta > 65535 || meta == port) r.fail("stream.metadata_port", "must be 1..65535 and differ from port");
    c.port = static_cast<unsigned short>(port);
    c.metadata_port = static_cast<unsigned short>(meta);
    c.counter = r.get<bool>(*s, "stream.", "counter").value_or(false);
    c.max_clients = r.get<std::size_t>(*s, "stream.", "max_clients").value_or(c.max_clients);
    if (c.max_clients < 1 || c.max_clients > 1000) r.fail("stream.max_clients", "must be 1..1000");
    c.queue_seconds = r.get<double>(*s, "stream.", "queue_seconds").value_or(c.queue_seconds);
    if (!(c.queue_seconds > 0 && c.queue_seconds <= 600)) r.fail("stream.queue_seconds", "must be in (0, 600]");
    const auto policy = r.get<std::string>(*s, "stream.", "slow_client").value_or("drop_oldest");
    if (policy == "drop_oldest") {
      c.slow_client = SlowClientPolicy::drop_oldest;
    } else if (policy == "disconnect") {
      c.slow_client = SlowClientPolicy::disconnect;
    } else {
      r.fail("stream.slow_client", "'" + policy + "': expected \"drop_oldest\" or \"disconnect\"");
    }
    c.token = r.get<std::string>(*s, "stream.", "token").value_or("");
    c.trigger = r.get<std::string>(*s, "stream.", "trigger").value_or("");
    c.stream_id = r.get<std::string>(*s, "stream.", "id").value_or("");
  }
  if (!is_loopback(c.address) && c.token.size() < 16) {
    r.fail("stream.token", "binding to " + c.address + " (not loopback) needs a shared token of at least 16 characters");
  }
  if (const auto* rec = t["record"].as_table()) {
    r.only(*rec, "record.", {"file"});
    const auto f = r.get<std::string>(*rec, "record.", "file");
    if (!f || f->empty()) r.fail("record.file", "missing (a .bdf file to write)");
    c.record = *f;
    if (c.record.is_relative()) c.record = file.parent_path() / c.record;
    if (c.record.extension() != ".bdf") r.fail("record.file", "must end in .bdf (BDF+, 24 bit)");
    if (!std::filesystem::is_directory(c.record.parent_path().empty() ? "." : c.record.parent_path())) {
      r.fail("record.file", "the folder " + c.record.parent_path().string() + " does not exist");
    }
  }
  if (c.stream_id.empty()) {
    // Stable across restarts: a hash of what the stream is.
    std::string what = c.source_type + "|" + c.attys.device + "|" + c.replay.file.string();
    for (const auto& ch : c.channels) what += "|" + ch.label + ":" + ch.signal + "-" + ch.reference;
    std::uint64_t h = 1469598103934665603ULL;  // FNV-1a
    for (const char ch : what) h = (h ^ static_cast<unsigned char>(ch)) * 1099511628211ULL;
    char id[32];
    std::snprintf(id, sizeof id, "dnfkit-%016llx", static_cast<unsigned long long>(h));
    c.stream_id = id;
  }
  return c;
}

dnf::CancellerConfig canceller_config(const ChannelRoute& route, double fs) {
  auto c = dnf::CancellerConfig::defaults_for(fs);
  if (route.taps) c.set_taps(*route.taps);
  if (route.layers) c.dnf.layers = *route.layers;
  if (route.learning_rate) c.dnf.learning_rate = *route.learning_rate;
  if (route.signal_highpass) c.prefilter.signal_highpass = *route.signal_highpass;
  if (route.reference_highpass) c.prefilter.reference_highpass = *route.reference_highpass;
  if (route.mains) c.prefilter.mains = *route.mains;
  c.validate();
  return c;
}

}  // namespace dnfkit::daemon
