#pragma once
// The source types of dnfkitd's [source] table, one entry each: the name
// that `type = "NAME"` picks, the keys the type takes, how it reads them
// into its settings (errors name file, line and key), the sampling rate the
// configuration alone promises, and how it opens the source as an
// io::Source.
//
// Adding a source type takes one file and one line:
//   - daemon/sources/NAME.cpp: a SourceSettings for what its keys hold and a
//     `const SourceType NAME_source` (sources/replay.cpp is a short model);
//   - its line in source_types() (source_types.cpp); daemon/CMakeLists.txt
//     takes every file of sources/ by itself.
// Everything else (the type's name in messages, the check that every key of
// [source] is the type's own, the channels and chains checked at the
// source's rate, the stream id) comes from the table.

#include <cstddef>
#include <filesystem>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <string_view>

#include "dnfkit/io/source.hpp"
#include "dnfkit/pipeline/toml_reader.hpp"

namespace dnfkit::daemon {

struct DaemonConfig;

/// The largest rate and channel count a source may declare: the fastest
/// EEG amplifiers sample at 100 kHz (actiCHamp), the largest caps carry 256
/// electrodes and their extras. A declared rate sizes the outlets' buffers,
/// the recording's records and the bridged gaps: an absurd one is refused
/// where --check and the start both see it.
inline constexpr double max_source_rate = 100000.0;
inline constexpr std::size_t max_source_channels = 1024;

/// A [source] table as its type read it.
class SourceSettings {
 public:
  virtual ~SourceSettings() = default;
  /// The sampling rate the configuration promises, when it alone knows it
  /// (the Attys rate, a replay's fs); nothing when only the opened source
  /// can tell (a file's header or time column, a stream's description).
  /// Chains are checked at this rate while the configuration is read, else
  /// at the source's once it is open (also by --check).
  [[nodiscard]] virtual std::optional<double> nominal_fs() const = 0;
  /// What the source reads from, for the log: a device, a file.
  [[nodiscard]] virtual std::string origin() const = 0;
  /// What names the source in the derived stream id, which must stay the
  /// same across restarts and versions.
  [[nodiscard]] virtual std::string identity() const = 0;
  /// Opens the source. Complaints about the configuration name the key they
  /// concern (config.where("source.KEY")). With `check_only` (dnfkitd
  /// --check) a problem that start-up would refuse but that may be gone by
  /// then (a device not yet bound) is a warning on stderr.
  [[nodiscard]] virtual std::unique_ptr<io::Source> open(const DaemonConfig& config, bool check_only) const = 0;
};

struct SourceType {
  std::string_view name;                   ///< [source] type = NAME
  std::span<const std::string_view> keys;  ///< the keys it takes besides type and bridge_seconds
  /// Reads [source], whose keys are already known to be the type's own;
  /// relative paths are relative to `config_file`'s folder. Throws
  /// "FILE:LINE: source.KEY: problem" (TomlReader::fail).
  std::unique_ptr<SourceSettings> (*read)(const toml::table& source, const pipeline::TomlReader& reader,
                                          const std::filesystem::path& config_file);
};

/// Every source type, in the order messages list them.
std::span<const SourceType* const> source_types();
/// The type called `name`, or nullptr.
const SourceType* find_source_type(std::string_view name);

}  // namespace dnfkit::daemon
