#pragma once
// dnfkitd's configuration (TOML), checked completely before anything is
// opened: every problem names its key.

#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "dnfkit/dnf/noise_canceller.hpp"
#include "dnfkit/io/attys_source.hpp"
#include "dnfkit/io/replay_source.hpp"

namespace dnfkit::daemon {

enum class SlowClientPolicy { drop_oldest, disconnect };

struct ChannelRoute {
  std::string label;      ///< the cleaned channel's name in the stream
  std::string signal;     ///< source channel label (or 1-based number)
  std::string reference;
  std::string unit = "V";
  std::optional<std::size_t> taps, layers;
  std::optional<double> learning_rate, signal_highpass, reference_highpass, mains;
};

struct DaemonConfig {
  std::string source_type;  ///< "attys" or "replay"
  io::AttysSourceConfig attys;
  io::ReplayConfig replay;
  std::vector<ChannelRoute> channels;
  std::string trigger;  ///< source channel appended to the stream (empty: none)
  std::string address = "127.0.0.1";
  unsigned short port = 5555, metadata_port = 5556;
  bool counter = false;
  std::size_t max_clients = 16;
  double queue_seconds = 2.0;
  SlowClientPolicy slow_client = SlowClientPolicy::drop_oldest;
  std::string token;
  std::filesystem::path record;  ///< empty: no recording
  std::string stream_id;         ///< default: derived from the source and channel map
};

/// Throws std::runtime_error "FILE: key: problem".
DaemonConfig load_config(const std::filesystem::path& file);

/// The canceller settings of one channel: `dnfkit clean`'s defaults for fs
/// with the channel's overrides.
dnf::CancellerConfig canceller_config(const ChannelRoute& route, double fs);

bool is_loopback(const std::string& address);

}  // namespace dnfkit::daemon
