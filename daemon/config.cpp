#include "config.hpp"

#include <algorithm>

#include <stdlib.h>  // mkstemp
#include <unistd.h>

#include <boost/asio/ip/address.hpp>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <span>
#include <stdexcept>

#include "dnfkit/dnf/canceller.hpp"
#include "dnfkit/io/fingerprint.hpp"

namespace dnfkit::daemon {
namespace {

using pipeline::TomlReader;

// The keys of each table, for the readers below and config_keys().
constexpr std::string_view stream_keys[] = {"address", "port",        "metadata_port", "counter",
                                            "max_clients", "queue_seconds", "slow_client", "stuck_client_seconds",
                                            "token", "auth_seconds", "trigger", "id"};
constexpr std::string_view processing_keys[] = {"threads", "realtime_priority"};
// [record] is shared: the chains' file is the pipeline's, the recording a sink's.
constexpr std::string_view record_keys[] = {"chains"};
// The daemon's own tables; each sink brings its own (sink_types()).
constexpr std::string_view own_tables[] = {"source", "channel", "processing", "stream", "record"};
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

// The keys `table` may hold: the daemon's own and those of the sinks it configures.
std::vector<std::string_view> table_keys(std::string_view table) {
  std::vector<std::string_view> keys;
  if (table == "record") keys.assign(std::begin(record_keys), std::end(record_keys));
  for (const auto* type : sink_types()) {
    if (type->table == table) keys.insert(keys.end(), type->keys.begin(), type->keys.end());
  }
  return keys;
}

// [record] chains: the file that keeps the trained chains (the recording's
// own key is its sink's, sinks/recording_sink.cpp).
void read_record(const toml::table& t, const TomlReader& r, const std::filesystem::path& file, DaemonConfig& c) {
  const auto* rec = r.table(t, "", "record");
  if (!rec) return;
  const auto chains = r.string(*rec, "record.", "chains");
  if (!chains) return;
  if (chains->empty()) r.fail(rec->get("chains"), "record.chains", "must name a file");
  c.chains = writable_path(*chains, file, rec->get("chains"), r, "record.chains");
  if (std::filesystem::is_directory(c.chains)) {
    r.fail(rec->get("chains"), "record.chains", c.chains.string() + " is a directory (give a file name in it)");
  }
}

// Every sink type's table (or its defaults when absent), in the table's order.
void read_sinks(const toml::table& t, const TomlReader& r, DaemonConfig& c) {
  for (const auto* type : sink_types()) {
    const std::string prefix = std::string(type->table) + ".";
    const auto* table = r.table(t, "", type->table);
    if (table) {
      r.only(*table, prefix, table_keys(type->table));
      note_positions(*table, prefix, r, c);
    }
    c.sinks.push_back({type, type->read(table, r, c)});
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

// `table`'s address key over `value`, which must be an IP address.
void read_address(const toml::table& table, std::string_view where, const TomlReader& r, std::string& value) {
  value = r.string(table, where, "address").value_or(value);
  boost::system::error_code e;
  boost::asio::ip::make_address(value, e);
  if (e) r.fail(table.get("address"), std::string(where) + "address", "'" + value + "' is not an IP address");
}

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
  for (const auto* type : sink_types()) add(type->table, type->keys);
  std::sort(keys.begin(), keys.end());
  keys.erase(std::unique(keys.begin(), keys.end()), keys.end());
  return keys;
}

std::vector<std::string_view> config_tables() {
  std::vector<std::string_view> tables(std::begin(own_tables), std::end(own_tables));
  for (const auto* type : sink_types()) {
    if (std::find(tables.begin(), tables.end(), type->table) == tables.end()) tables.push_back(type->table);
  }
  return tables;
}

std::string DaemonConfig::where(std::string_view key) const {
  const auto it = positions.find(key);
  return (it != positions.end() ? it->second : file.string()) + ": " + std::string(key);
}

DaemonConfig load_config(const std::filesystem::path& file) {
  const auto t = TomlReader::parse_file(file);
  const TomlReader r(file.string());
  r.only(t, "", pipeline::with_chain_sections(config_tables()));
  DaemonConfig c;
  c.file = file;
  read_source(t, r, file, c);
  read_channels(t, r, c);
  read_processing(t, r, c);
  read_stream(t, r, c);
  read_record(t, r, file, c);
  if (c.stream_id.empty()) c.stream_id = derived_stream_id(c);
  read_sinks(t, r, c);
  return c;
}

}  // namespace dnfkit::daemon
