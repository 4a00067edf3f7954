#pragma once
// `dnfkit clean` of one file, for the commands that clean files as a part
// of their work (`dnfkit bids`): what `dnfkit clean INPUT -o OUTPUT --config
// CONFIG -q` writes, and its summary's figures (--json's "files" entry).

#include <cstddef>
#include <filesystem>

#include <nlohmann/json.hpp>

namespace dnfkit::tools {

/// Cleans `input` into `output` (its format by its extension) with the
/// settings and [[channel]] tables of `config`; `threads` shares a
/// multi-channel run's chains (0: one per core). Throws what clean reports:
/// CLI::Error for a bad configuration, std::exception for bad data.
nlohmann::json clean_file(const std::filesystem::path& input, const std::filesystem::path& output,
                          const std::filesystem::path& config, std::size_t threads);

/// Whether `config` has [[channel]] tables (a multi-channel run).
bool config_has_channels(const std::filesystem::path& config);

}  // namespace dnfkit::tools
