#include "config.hpp"

#include <algorithm>

#include <stdlib.h>  // mkstemp
#include <unistd.h>

#include <boost/asio/ip/address.hpp>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <ctime>
#include <set>
#include <span>
#include <stdexcept>

#include "dnfkit/dnf/canceller.hpp"
#include "dnfkit/io/fingerprint.hpp"
#include "dnfkit/io/recording_session.hpp"

namespace dnfkit::daemon {
namespace {

using pipeline::TomlReader;

// The keys of each table, for the readers below and config_keys().
constexpr std::string_view stream_keys[] = {"address", "port",        "metadata_port", "counter",
                                            "max_clients", "queue_seconds", "slow_client", "stuck_client_seconds",
                                            "token", "auth_seconds", "trigger", "id"};
constexpr std::string_view processing_keys[] = {"threads", "realtime_priority"};
constexpr std::string_view record_keys[] = {"file", "chains"};
constexpr std::string_view lsl_keys[] = {"enabled", "name", "type", "source_id", "channel_format", "loopback_only", "dejitter",
                                         "config"};
constexpr std::string_view web_keys[] = {"enabled", "address", "port", "token", "max_viewers"};
constexpr std::string_view source_common_keys[] = {"type", "bridge_seconds"};

// Where each key of `table` stands, for messages given once the source is open.
void note_positions(const toml::table& table, std::string_view where, const TomlReader& r, DaemonConfig& c) {
  for (const auto& [key, node] : table) c.positions[std::string(where) + std::string(key.str())] = r.position(&node);
}

// '"attys" or "replay"': the source types as messages list them.
std::string source_type_names() {
  const auto types = source_types();
  std::string names;
  for (std::size_t i = 0; i < types.size(); ++i) {
    names += (i == 0 ? "" : i + 1 == types.size() ? " or " : ", ") + ("\"" + std::string(types[i]->name) + "\"");
  }
  return names;
}

bool has_key(std::span<const std::string_view> keys, std::string_view key) {
  return std::find(keys.begin(), keys.end(), key) != keys.end();
}

// Every key of [source] belongs to its type: an Attys key beside a replay is
// a mistake (which rate did the user mean?), not something to ignore.
void check_source_keys(const toml::table& source, const TomlReader& r, const SourceType& type) {
  const std::string name(type.name);
  std::string keys = std::string(source_common_keys[0]) + ", " + std::string(source_common_keys[1]);
  for (const auto key : type.keys) keys += ", " + std::string(key);
  for (const auto& [k, v] : source) {
    const auto key = k.str();
    if (has_key(source_common_keys, key) || has_key(type.keys, key)) continue;
    const auto types = source_types();
    const auto other = std::find_if(types.begin(), types.end(), [&](const SourceType* t) { return has_key(t->keys, key); });
    r.fail(&v, "source." + std::string(key),
           other != types.end() ? "a key of the \"" + std::string((*other)->name) + "\" source, not of type = \"" + name +
                                      "\" (which takes " + keys + ")"
                                : "unknown key (a \"" + name + "\" source takes " + keys + ")");
  }
}

void read_source(const toml::table& t, const TomlReader& r, const std::filesystem::path& file, DaemonConfig& c) {
  const auto* source = r.table(t, "", "source");
  if (!source) r.fail(nullptr, "source", "missing: the [source] table (type = " + source_type_names() + ")");
  note_positions(*source, "source.", r, c);
  const auto type = r.string(*source, "source.", "type").value_or("");
  c.source_type = find_source_type(type);
  if (!c.source_type) {
    r.fail(source->get("type") ? source->get("type") : source, "source.type", "'" + type + "': expected " + source_type_names());
  }
  check_source_keys(*source, r, *c.source_type);
  c.bridge_seconds = r.number(*source, "source.", "bridge_seconds").value_or(c.bridge_seconds);
  if (!(c.bridge_seconds >= 0.0 && c.bridge_seconds <= 60.0)) {
    r.fail(source->get("bridge_seconds"), "source.bridge_seconds", "must lie in 0..60 s");
  }
  c.source = c.source_type->read(*source, r, file);
}

// The daemon streams what it computes: baselines only where asked for
// (every registered one off unless the configuration turns it on).
void add_daemon_defaults(pipeline::ChainSettings& s) {
  for (const auto* type : dnf::baseline_types()) s.set(type->enabled_key, false, "dnfkitd's default");
}

void read_channels(const toml::table& t, const TomlReader& r, DaemonConfig& c) {
  c.channels = pipeline::read_channel_specs(t, r);
  const auto& tables = *t["channel"].as_array();
  for (std::size_t i = 0; i < c.channels.size(); ++i) {
    const auto* ch = tables[i].as_table();
    const std::string where = "channel[" + std::to_string(i) + "].";
    c.positions[where.substr(0, where.size() - 1)] = r.position(ch);
    note_positions(*ch, where, r, c);
    auto& spec = c.channels[i];
    add_daemon_defaults(spec.settings);
    // At the rate the configuration promises; a replay whose file tells the
    // rate is checked at that rate once opened (also by --check).
    if (const auto fs = c.source->nominal_fs()) {
      try {
        (void)spec.settings.resolve(*fs, spec.references.size());
      } catch (const std::exception& e) {
        r.fail(ch, where.substr(0, where.size() - 1), e.what());
      }
    }
  }
}

// `table`'s address key over `value`, which must be an IP address.
void read_address(const toml::table& table, std::string_view where, const TomlReader& r, std::string& value) {
  value = r.string(table, where, "address").value_or(value);
  boost::system::error_code e;
  boost::asio::ip::make_address(value, e);
  if (e) r.fail(table.get("address"), std::string(where) + "address", "'" + value + "' is not an IP address");
}

void read_stream(const toml::table& t, const TomlReader& r, DaemonConfig& c) {
  if (const auto* s = r.table(t, "", "stream")) {
    r.only(*s, "stream.", stream_keys);
    note_positions(*s, "stream.", r, c);
    read_address(*s, "stream.", r, c.address);
    const auto port = r.count(*s, "stream.", "port").value_or(c.port);
    const auto meta = r.count(*s, "stream.", "metadata_port").value_or(c.metadata_port);
    if (port < 1 || port > 65535) r.fail(s->get("port"), "stream.port", "must be 1..65535");
    if (meta < 1 || meta > 65535 || meta == port) {
      r.fail(s->get("metadata_port"), "stream.metadata_port", "must be 1..65535 and differ from port");
    }
    c.port = static_cast<unsigned short>(port);
    c.metadata_port = static_cast<unsigned short>(meta);
    c.counter = r.boolean(*s, "stream.", "counter").value_or(false);
    c.max_clients = r.count(*s, "stream.", "max_clients").value_or(c.max_clients);
    if (c.max_clients < 1 || c.max_clients > 1000) r.fail(s->get("max_clients"), "stream.max_clients", "must be 1..1000");
    c.queue_seconds = r.number(*s, "stream.", "queue_seconds").value_or(c.queue_seconds);
    if (!(c.queue_seconds > 0 && c.queue_seconds <= 600)) {
      r.fail(s->get("queue_seconds"), "stream.queue_seconds", "must be in (0, 600]");
    }
    c.stuck_client_seconds = r.number(*s, "stream.", "stuck_client_seconds").value_or(c.stuck_client_seconds);
    if (!(c.stuck_client_seconds > 0 && c.stuck_client_seconds <= 3600)) {
      r.fail(s->get("stuck_client_seconds"), "stream.stuck_client_seconds", "must be in (0, 3600]");
    }
    const auto policy = r.string(*s, "stream.", "slow_client").value_or("drop_oldest");
    if (policy == "drop_oldest") {
      c.slow_client = SlowClientPolicy::drop_oldest;
    } else if (policy == "disconnect") {
      c.slow_client = SlowClientPolicy::disconnect;
    } else {
      r.fail(s->get("slow_client"), "stream.slow_client", "'" + policy + "': expected \"drop_oldest\" or \"disconnect\"");
    }
    c.token = r.string(*s, "stream.", "token").value_or("");
    c.auth_seconds = r.number(*s, "stream.", "auth_seconds").value_or(c.auth_seconds);
    if (!(c.auth_seconds >= 0.1 && c.auth_seconds <= 60)) {
      r.fail(s->get("auth_seconds"), "stream.auth_seconds", "must lie in 0.1..60 s");
    }
    c.trigger = r.string(*s, "stream.", "trigger").value_or("");
    c.stream_id = r.string(*s, "stream.", "id").value_or("");
  }
  if (!is_loopback(c.address) && c.token.size() < 16) {
    r.fail(nullptr, "stream.token",
           "binding to " + c.address + " (not loopback) needs a shared token of at least 16 characters");
  }
}

void read_processing(const toml::table& t, const TomlReader& r, DaemonConfig& c) {
  const auto* p = r.table(t, "", "processing");
  if (!p) return;
  r.only(*p, "processing.", processing_keys);
  c.threads = r.count(*p, "processing.", "threads").value_or(c.threads);
  if (c.threads > 256) r.fail(p->get("threads"), "processing.threads", "must be 0 (automatic) .. 256");
  const auto priority = r.count(*p, "processing.", "realtime_priority").value_or(0);
  if (priority > 99) {
    r.fail(p->get("realtime_priority"), "processing.realtime_priority", "must be 0 (off) .. 99 (SCHED_FIFO priority)");
  }
  c.realtime_priority = static_cast<int>(priority);
}

// Whether a file can be created in `folder` (the permission bits do not say
// it for root, nor for a read-only mount): by creating one.
std::optional<std::string> cannot_create_in(const std::filesystem::path& folder) {
  std::string probe = (folder / ".dnfkitd-check-XXXXXX").string();
  const int fd = ::mkstemp(probe.data());
  if (fd < 0) return std::string(std::strerror(errno));
  ::close(fd);
  ::unlink(probe.c_str());
  return std::nullopt;
}

// A file the daemon writes: absolute (the log and the status name it
// wherever the daemon runs, e.g. systemd's WorkingDirectory), in a folder
// that exists and takes new files.
std::filesystem::path writable_path(const std::string& name, const std::filesystem::path& config_file,
                                    const toml::node* at, const TomlReader& r, const std::string& key) {
  std::filesystem::path path = name;
  if (path.is_relative()) path = std::filesystem::absolute(config_file.parent_path() / path);
  const auto folder = path.parent_path().empty() ? std::filesystem::path(".") : path.parent_path();
  if (!std::filesystem::is_directory(folder)) r.fail(at, key, "the folder " + folder.string() + " does not exist");
  if (const auto why = cannot_create_in(folder)) r.fail(at, key, "cannot create files in " + folder.string() + ": " + *why);
  return path;
}

void read_record(const toml::table& t, const TomlReader& r, const std::filesystem::path& file, DaemonConfig& c) {
  const auto* rec = r.table(t, "", "record");
  if (!rec) return;
  r.only(*rec, "record.", record_keys);
  note_positions(*rec, "record.", r, c);
  const auto f = r.string(*rec, "record.", "file");
  const auto chains = r.string(*rec, "record.", "chains");
  if ((!f || f->empty()) && (!chains || chains->empty())) {
    r.fail(rec, "record.file", "missing (a .bdf file to write, or chains = a file for the trained chains)");
  }
  if (chains) {
    if (chains->empty()) r.fail(rec->get("chains"), "record.chains", "must name a file");
    c.chains = writable_path(*chains, file, rec->get("chains"), r, "record.chains");
    if (std::filesystem::is_directory(c.chains)) {
      r.fail(rec->get("chains"), "record.chains", c.chains.string() + " is a directory (give a file name in it)");
    }
  }
  if (!f) return;
  const auto* at = rec->get("file");
  if (f->empty()) r.fail(at, "record.file", "must name a .bdf file");
  c.record = writable_path(*f, file, at, r, "record.file");
  std::filesystem::path first;
  try {
    first = io::expand_recording_name(c.record, std::time(nullptr));
  } catch (const std::invalid_argument& e) {
    r.fail(at, "record.file", e.what());
  }
  if (first.extension() != ".bdf") r.fail(at, "record.file", "must end in .bdf (BDF+, 24 bit)");
  if (std::filesystem::is_directory(first)) {
    r.fail(at, "record.file", first.string() + " is a directory (give a file name in it)");
  }
}

void read_lsl(const toml::table& t, const TomlReader& r, const std::filesystem::path& file, DaemonConfig& c) {
  const auto* l = r.table(t, "", "lsl");
  if (!l) return;
  r.only(*l, "lsl.", lsl_keys);
  note_positions(*l, "lsl.", r, c);
  auto& s = c.lsl;
  s.enabled = r.boolean(*l, "lsl.", "enabled").value_or(s.enabled);
  // Inlets find the streams by these: an empty one matches nothing.
  for (auto [key, value] : {std::pair{"name", &s.name}, std::pair{"type", &s.type}, std::pair{"source_id", &s.source_id}}) {
    *value = r.string(*l, "lsl.", key).value_or(*value);
    if (l->get(key) && value->empty()) r.fail(l->get(key), std::string("lsl.") + key, "must not be empty");
  }
  const auto format = r.string(*l, "lsl.", "channel_format").value_or("double64");
  if (format == "double64") {
    s.channel_format = lsl::ChannelFormat::double64;
  } else if (format == "float32") {
    s.channel_format = lsl::ChannelFormat::float32;
  } else {
    r.fail(l->get("channel_format"), "lsl.channel_format", "'" + format + "': expected \"double64\" or \"float32\"");
  }
  s.loopback_only = r.boolean(*l, "lsl.", "loopback_only").value_or(s.loopback_only);
  s.dejitter = r.boolean(*l, "lsl.", "dejitter").value_or(s.dejitter);
  if (const auto api = r.string(*l, "lsl.", "config")) {
    if (api->empty()) r.fail(l->get("config"), "lsl.config", "must name an lsl_api.cfg");
    s.api_file = *api;
    if (s.api_file.is_relative()) s.api_file = file.parent_path() / s.api_file;
    if (!std::filesystem::is_regular_file(s.api_file)) r.fail(l->get("config"), "lsl.config", s.api_file.string() + " does not exist");
    try {
      s.api = lsl::load_lsl_config(s.api_file);
    } catch (const std::exception& e) {
      r.fail(l->get("config"), "lsl.config", e.what());
    }
  } else {
    // Without the key, the file every liblsl program of the lab reads.
    try {
      s.api = lsl::load_lsl_config();
    } catch (const std::exception& e) {
      r.fail(l, "lsl.config", std::string("liblsl's configuration: ") + e.what());
    }
  }
}

void read_web(const toml::table& t, const TomlReader& r, DaemonConfig& c) {
  const auto* w = r.table(t, "", "web");
  if (!w) return;
  r.only(*w, "web.", web_keys);
  note_positions(*w, "web.", r, c);
  auto& s = c.web;
  s.enabled = r.boolean(*w, "web.", "enabled").value_or(s.enabled);
  read_address(*w, "web.", r, s.address);
  const auto port = r.count(*w, "web.", "port").value_or(s.port);
  if (port < 1 || port > 65535 || (s.enabled && (port == c.port || port == c.metadata_port))) {
    r.fail(w->get("port"), "web.port", "must be 1..65535 and differ from the stream's ports");
  }
  s.port = static_cast<unsigned short>(port);
  s.max_viewers = r.count(*w, "web.", "max_viewers", 1).value_or(s.max_viewers);
  if (s.max_viewers > 64) r.fail(w->get("max_viewers"), "web.max_viewers", "must be 1..64");
  // The stream's token unless the view has its own: one secret to hand out.
  s.token = r.string(*w, "web.", "token").value_or(c.token);
  if (s.enabled && !is_loopback(s.address) && s.token.size() < 16) {
    r.fail(w->get("address"), "web.token",
           "serving the view on " + s.address + " (not loopback) needs a token of at least 16 characters");
  }
}

// Stable across restarts: a hash of what the stream is.
std::string derived_stream_id(const DaemonConfig& c) {
  std::string what = std::string(c.source_type->name) + "|" + c.source->identity();
  for (const auto& ch : c.channels) {
    what += "|" + ch.label + ":" + ch.signal;
    for (const auto& r : ch.references) what += "-" + r;  // one reference: as it always was
  }
  char id[32];
  std::snprintf(id, sizeof id, "dnfkit-%016llx", static_cast<unsigned long long>(io::fnv1a64(what)));
  return id;
}

}  // namespace

bool is_loopback(const std::string& address) {
  boost::system::error_code e;
  const auto a = boost::asio::ip::make_address(address, e);
  return !e && a.is_loopback();
}

std::vector<std::string> config_keys() {
  std::vector<std::string> keys;
  const auto add = [&](std::string_view table, std::span<const std::string_view> names) {
    for (const auto name : names) keys.push_back(std::string(table) + "." + std::string(name));
  };
  add("source", source_common_keys);
  for (const auto* type : source_types()) add("source", type->keys);
  add("channel", pipeline::channel_keys);
  for (auto& k : pipeline::chain_keys()) keys.push_back(std::move(k));
  add("processing", processing_keys);
  add("stream", stream_keys);
  add("record", record_keys);
  add("lsl", lsl_keys);
  add("web", web_keys);
  std::sort(keys.begin(), keys.end());
  keys.erase(std::unique(keys.begin(), keys.end()), keys.end());
  return keys;
}

std::string DaemonConfig::where(std::string_view key) const {
  const auto it = positions.find(key);
  return (it != positions.end() ? it->second : file.string()) + ": " + std::string(key);
}

DaemonConfig load_config(const std::filesystem::path& file) {
  const auto t = TomlReader::parse_file(file);
  const TomlReader r(file.string());
  r.only(t, "", pipeline::with_chain_sections(pipeline::daemon_sections));
  DaemonConfig c;
  c.file = file;
  read_source(t, r, file, c);
  read_channels(t, r, c);
  read_processing(t, r, c);
  read_stream(t, r, c);
  read_record(t, r, file, c);
  read_lsl(t, r, file, c);
  read_web(t, r, c);
  if (c.stream_id.empty()) c.stream_id = derived_stream_id(c);
  if (c.lsl.source_id.empty()) c.lsl.source_id = c.stream_id;
  return c;
}

}  // namespace dnfkit::daemon
