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
#include <string>
#include <string_view>
#include <vector>

#include "dnfkit/lsl/config.hpp"
#include "dnfkit/lsl/stream_info.hpp"
#include "dnfkit/pipeline/channels.hpp"
#include "source_types.hpp"

namespace dnfkit::daemon {

enum class SlowClientPolicy { drop_oldest, disconnect };

/// One cleaned channel: what it is called and where its inputs come from.
using ChannelSpec = pipeline::ChannelSpec;

/// [lsl]: the streamed frames as a Lab Streaming Layer outlet, with a
/// second outlet of markers (lsl_sink.hpp).
struct LslSinkSettings {
  bool enabled = false;
  std::string name = "dnfkit";  ///< the markers' outlet: name + "-markers"
  std::string type = "EEG";
  /// Stable across restarts, so that inlets recover by themselves: the
  /// stream id unless given (the markers': source_id + "-markers").
  std::string source_id;
  lsl::ChannelFormat channel_format = lsl::ChannelFormat::double64;  ///< or float32
  /// Sockets on 127.0.0.1 only, as the TCP stream's default: other
  /// machines neither find nor reach the outlets.
  bool loopback_only = true;
  /// The data outlet's stamps on the fitted sample clock (dsp::StampClock),
  /// not as the source gave them: a regular stream's jitter removed. Either
  /// way a stamp off the clock (a glitch) is replaced.
  bool dejitter = true;
  /// [lsl] config: an lsl_api.cfg (ports, SessionID, the scope) read when
  /// the configuration is; empty: liblsl's defaults.
  std::filesystem::path api_file;
  lsl::LslConfig api;
};

/// [web]: the live view in the browser (web_sink.hpp).
struct WebSinkSettings {
  bool enabled = false;
  std::string address = "127.0.0.1";
  unsigned short port = 8080;
  /// Needed on every page and WebSocket request when set (or when the
  /// address is not loopback): [stream] token unless [web] gives its own.
  std::string token;
  std::size_t max_viewers = 8;  ///< WebSocket viewers at once; more are refused (503)
};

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
  /// The recording's name, or a pattern with the start time (%Y%m%d-%H%M%S,
  /// io::RecordingSession); empty: no recording.
  std::filesystem::path record;
  /// [record] chains: every channel's chain with its whole running state,
  /// written on SIGHUP and at shutdown, and continued from at start when the
  /// file exists; empty: none.
  std::filesystem::path chains;
  std::string stream_id;         ///< default: derived from the source and channel map
  LslSinkSettings lsl;
  WebSinkSettings web;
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

}  // namespace dnfkit::daemon
