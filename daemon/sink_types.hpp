#pragma once
// The sink types of dnfkitd, one row each, as source_types.hpp has the
// sources: the TOML table that configures the sink, its keys, how it reads
// them into its settings (errors name file, line and key), and how the
// settings make the sink once the pipeline and the stream server exist.
//
// Adding a sink takes one file and one line:
//   - daemon/sinks/NAME_sink.cpp (or a folder, as sinks/web/): the class
//     implementing FrameSink (frame_sink.hpp), a SinkSettings for what its
//     keys hold, and a `const SinkType NAME_sink_type`
//     (sinks/recording_sink.cpp is a short model);
//   - its line in sink_types() (sink_types.cpp); daemon/CMakeLists.txt
//     takes every file under sinks/ by itself.
// Everything else comes from the table: the check that every key of the
// table is the sink's own (`dnfkitd --list-keys`), the tables that
// `dnfkit clean --config` accepts and ignores (config_tables()), the
// start-up line, and the order in which the sinks start.
//
// [stream] is not a row: its server is the daemon's main loop and answers
// the metadata port, which every sink's status reaches; its sink
// (sinks/stream_sink.hpp) is always there.

#include <filesystem>
#include <functional>
#include <memory>
#include <span>
#include <string>
#include <string_view>

#include "dnfkit/pipeline/toml_reader.hpp"

namespace dnfkit::daemon {

struct DaemonConfig;
class FrameSink;
class Pipeline;
class StreamServer;
struct StreamDescription;

/// What a sink may take when it is made: the whole configuration, the
/// pipeline (its status, for a view), the stream server (its clients), the log.
struct SinkContext {
  const DaemonConfig& config;
  Pipeline& pipeline;
  const StreamServer& server;
  std::function<void(const std::string&)> log;
};

/// A sink's table as its type read it.
class SinkSettings {
 public:
  virtual ~SinkSettings() = default;
  /// What the start-up line says of the sink: "off", a file, an address.
  [[nodiscard]] virtual std::string summary() const = 0;
  /// The sink, or nothing when its table does not turn it on.
  [[nodiscard]] virtual std::unique_ptr<FrameSink> make(const SinkContext& context) const = 0;
  /// What the sink would refuse of the stream the pipeline makes (its rate,
  /// its channels), found before anything starts: at `--check` and at the
  /// start alike. Throws std::runtime_error naming where its key was given.
  virtual void check(const DaemonConfig& /*config*/, const StreamDescription& /*stream*/) const {}
};

struct SinkType {
  std::string_view table;                  ///< its TOML table: [NAME]
  std::string_view title;                  ///< in the start-up line: "recording", "LSL"
  std::span<const std::string_view> keys;  ///< the keys of its table
  /// Reads its table, or the defaults when the configuration has none
  /// (`table` null). `config` holds what is read before the sinks: the
  /// file, [source], [[channel]], [processing], [stream] and the stream id.
  /// Throws "FILE:LINE: TABLE.KEY: problem" (TomlReader::fail).
  std::unique_ptr<SinkSettings> (*read)(const toml::table* table, const pipeline::TomlReader& reader,
                                        const DaemonConfig& config);
};

/// Every sink type, in the order the daemon starts them: the ones that bind
/// ports first, so that a taken port stops the daemon before a recording
/// is opened.
std::span<const SinkType* const> sink_types();

}  // namespace dnfkit::daemon
