#pragma once
// dnfkitd's configuration (TOML), checked completely before anything is
// opened: every problem names its file, line and key. The chain sections
// [dnf], [prefilter] and [baselines] are the pipeline's schema, the same as
// `dnfkit clean --config`; a [[channel]] may carry its own (as
// [channel.dnf] ...), which win over the file's.

#include <filesystem>
#include <map>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include "dnfkit/pipeline/channels.hpp"
#include "sink_types.hpp"
#include "source_types.hpp"

namespace dnfkit::daemon {

enum class SlowClientPolicy { drop_oldest, disconnect };

/// One cleaned channel: what it is called and where its inputs come from.
using ChannelSpec = pipeline::ChannelSpec;

struct DaemonConfig {
  std::filesystem::path file;  ///< the configuration file itself
  /// [source]: its type (source_types.hpp) and what that type read.
  const SourceType* source_type = nullptr;
  std::shared_ptr<const SourceSettings> source;
  /// Gaps up to this long are bridged (the last samples held, no learning);
  /// longer ones restart the chains (dnf::BasicNoiseCanceller::bridge/restart).
  double bridge_seconds = 0.5;
  std::vector<ChannelSpec> channels;
  /// Threads that share the chains ([processing] threads); 0 = automatic:
  /// one per hardware thread, but only as many as the bank has work for
  /// (dnf::CancellerBank::automatic_threads).
  std::size_t threads = 0;
  /// [processing] realtime_priority: 1..99 runs every thread of the daemon
  /// under SCHED_FIFO at this priority (it needs CAP_SYS_NICE), so that on a
  /// loaded host the chains and the stream are not queued behind ordinary
  /// processes; 0 = the ordinary scheduler.
  int realtime_priority = 0;
  std::string trigger;  ///< source channel appended to the stream (empty: none)
  std::string address = "127.0.0.1";
  unsigned short port = 5555, metadata_port = 5556;
  bool counter = false;
  std::size_t max_clients = 16;
  double queue_seconds = 2.0;
  SlowClientPolicy slow_client = SlowClientPolicy::drop_oldest;
  /// A client that takes no byte for this long is disconnected (stuck or
  /// gone without a word), whatever the slow-client policy.
  double stuck_client_seconds = 5.0;
  std::string token;
  /// A connection that must send the token and has not sent it this long
  /// after connecting is closed ([stream] auth_seconds); until then it holds
  /// no client slot.
  double auth_seconds = 2.0;
  /// [record] chains: every channel's chain with its whole running state,
  /// written on SIGHUP and at shutdown, and continued from at start when the
  /// file exists; empty: none.
  std::filesystem::path chains;
  std::string stream_id;         ///< default: derived from the source and channel map
  /// Per sink type (sink_types(), in its order), what it read from its table.
  struct ConfiguredSink {
    const SinkType* type = nullptr;
    std::shared_ptr<const SinkSettings> settings;
  };
  std::vector<ConfiguredSink> sinks;
  /// The settings that the sink of table `table` read, as its type's
  /// settings class `S`; throws std::logic_error when there is no such sink.
  template <class S>
  [[nodiscard]] const S& sink(std::string_view table) const {
    for (const auto& s : sinks) {
      if (s.type->table == table) {
        if (const auto* settings = dynamic_cast<const S*>(s.settings.get())) return *settings;
      }
    }
    throw std::logic_error("no sink of table [" + std::string(table) + "] with these settings");
  }
  /// "FILE:LINE" of each key given ("source.fs", "channel[0].signal", ...),
  /// for the problems found only once the source is open.
  std::map<std::string, std::string, std::less<>> positions;
  /// "FILE:LINE: KEY" (the file alone for a key not given), to start a message.
  [[nodiscard]] std::string where(std::string_view key) const;
};

/// Throws std::runtime_error "FILE:LINE: key: problem".
DaemonConfig load_config(const std::filesystem::path& file);

bool is_loopback(const std::string& address);

/// Every key a configuration may hold, as "table.key" (a source type's keys
/// under "source.", a chain setting as "dnf.taps"; a [[channel]] may also
/// hold the chain settings), sorted: `dnfkitd --list-keys`.
std::vector<std::string> config_keys();

/// The top-level tables of a configuration besides [[channel]] and the
/// chain sections: [source], [processing], [stream], [record] and every
/// sink's. `dnfkit clean --config` accepts and ignores them, so that a
/// daemon's recording is cleaned as it streamed.
std::vector<std::string_view> config_tables();

/// A file the daemon writes, named by `name` at `at` (key `key`): absolute
/// (the log and the status name it wherever the daemon runs, e.g.
/// systemd's WorkingDirectory), relative names beside `config_file`, in a
/// folder that exists and takes new files.
std::filesystem::path writable_path(const std::string& name, const std::filesystem::path& config_file,
                                    const toml::node* at, const pipeline::TomlReader& reader, const std::string& key);

/// `table`'s address key (prefix `where`, "web.") over `value`, which must be an IP address.
void read_address(const toml::table& table, std::string_view where, const pipeline::TomlReader& reader,
                  std::string& value);

}  // namespace dnfkit::daemon
