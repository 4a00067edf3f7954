#pragma once
// What the files of `dnfkit clean` share: the options and their reading
// (clean_options.cpp), the columns a run reads and writes (clean_columns.cpp),
// the summaries (clean_summary.cpp) and the run (clean.cpp).

#include <chrono>
#include <cstddef>
#include <filesystem>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "dnfkit/dnf/noise_canceller.hpp"
#include "dnfkit/io/recording.hpp"
#include "dnfkit/pipeline/chain.hpp"
#include "dnfkit/pipeline/channels.hpp"

namespace dnfkit::tools {

// What the command line gave. Chain settings go straight into `settings`
// as they are parsed, so that they win over the config file read after.
struct CleanOptions {
  std::vector<std::string> inputs;
  std::string output, output_dir, config_file, weight_distances, save_chain, load_chain, channel;
  std::string output_format = "tsv";
  unsigned jobs = 1;
  bool quiet = false;
  bool json = false;         ///< --json: the summary as JSON on stdout, no prose
  std::string summary_file;  ///< --summary F: the JSON into F as well
  std::optional<double> fs;
  /// Columns by label or 1-based number (trigger 0: none); several
  /// references: a chain of K references.
  std::optional<std::string> signal_column, trigger_column;
  std::vector<std::string> reference_columns;
  std::size_t threads = 0;                     ///< chains at once in a multi-channel run (0: automatic)
  pipeline::ChainSettings settings;
  /// A --config's [[channel]] tables, when every one of them is cleaned (no
  /// --channel, no column given), each with its settings over the flags.
  std::vector<pipeline::ChannelSpec> channels;
  /// --channel LABEL: that [[channel]], whose source channels are found by
  /// name in each input unless columns are given.
  std::optional<pipeline::ChannelSpec> selected;
  std::optional<std::string> trigger_name;  ///< a --config's [stream] trigger
  io::ReadOptions read;                     ///< --stream: an XDF file's stream
};

struct Columns {
  std::size_t signal = 0, trigger = 0;  // 1-based, trigger 0 = none
  std::vector<std::size_t> references;
};

// How the files clean writes name one channel's columns
// (pipeline::output_labels: "Cz", "Cz_dnf", ..., the reference "Ring") and
// their units: the signal's for the signal and what is computed from it,
// the reference's for the reference, the trigger column's for the trigger
// ("": a trigger made of the input's events is a count).
struct ChannelNaming {
  std::string prefix, reference;  ///< reference empty: PREFIX_reference
  std::string signal_unit{io::volts}, reference_unit{io::volts}, trigger_unit;
  /// The label of the input's trigger column whose rising edges the
  /// output's events mark; empty: the events are the input's own.
  std::string trigger_label;

  [[nodiscard]] std::vector<std::string> labels(std::span<const std::string> chain_columns) const {
    return pipeline::output_labels(chain_columns, prefix, reference);
  }
  [[nodiscard]] std::vector<std::string> units(std::span<const std::string> chain_columns) const {
    std::vector<std::string> u;
    for (const auto& c : chain_columns) {
      u.push_back(c == pipeline::time_label       ? "s"
                  : c == dnf::trigger_column      ? trigger_unit
                  : c == dnf::reference_column    ? reference_unit
                                                  : signal_unit);
    }
    return u;
  }
};

// What cleaning one input did: the prose `clean` prints, and its figures
// (--json, --summary): input, channels (each with its labels, output and
// figures), wall_s, samples_per_s.
struct FileSummary {
  std::string prose;
  nlohmann::json figures;
};

// clean_options.cpp

// A --config is usage: its problems ("FILE:LINE: KEY: ...") exit 2 as a
// bad flag does.
void read_config(CleanOptions& o);

// clean_columns.cpp

// The trigger of a [[channel]] run: the column given, else the
// configuration's [stream] trigger by name; 0 = the file's events.
std::size_t named_trigger_column(const CleanOptions& o, const io::Recording& in);
// The columns of `input` a run of one chain cleans: a --channel's by their
// names, else the column flags', else the data sets' layout.
Columns columns_for(const CleanOptions& o, const std::filesystem::path& input, const io::Recording& in);
// The column `one_based` of `r`; one that does not exist is an error naming
// `file`, the column's role and how many the file has.
const std::vector<double>& channel(const io::Recording& r, std::size_t one_based, const char* role,
                                   const std::filesystem::path& file);
// The trigger of a recording: a column, else its events (EDF annotations,
// without the daemon's own notes) as unit pulses.
std::vector<double> trigger_of(const io::Recording& in, std::size_t column, const std::filesystem::path& input);
// The naming of a run of one chain over `in`'s columns `cols`: by the
// signal's label; the reference by its own unless that would clash with
// the signal's columns (a signal cleaned against itself).
ChannelNaming naming_for(const io::Recording& in, const Columns& cols);
// The events of an output: the input's own (EDF annotations without the
// daemon's notes) with their texts, each at the row where the delayed
// outputs carry its instant; or, with a trigger column, the chain's
// events at its rising edges under the column's label.
std::vector<io::Event> output_events(const io::Recording& in, const ChannelNaming& naming,
                                     std::vector<io::Event> chain_events, std::size_t delay, std::size_t rows);
// The notes of the gaps bridged where the input was non-finite, as dnfkitd
// notes the gaps of its link ("gap 3 samples (non-finite), bridged"):
// EDF/BDF annotations, comment lines of a text table.
std::vector<io::Event> gap_notes(std::span<const pipeline::LinkGap> gaps, const std::string& reason);
// `gaps` (rows from `offset`) among `into`, in row order: runs that touch
// or overlap are one (a run across two blocks of rows, the rows of a table
// where any of its channels was bridged).
void add_gaps(std::vector<pipeline::LinkGap>& into, std::span<const pipeline::LinkGap> gaps, std::size_t offset);
// `notes` among `events`, in row order.
void add_events(std::vector<io::Event>& events, const std::vector<io::Event>& notes);

// clean_summary.cpp

// What one cleaned channel did: the line `clean` prints, and its figures
// (`figures`, given the channel's names, gains the rest: --json).
std::string channel_summary(const std::string& what, const pipeline::Chain& chain, const pipeline::CleanedRecording& cleaned,
                            const std::string& loaded_from, nlohmann::json& figures);
// The speed, said and into `figures`.
std::string timing(std::chrono::steady_clock::time_point start, std::size_t samples, nlohmann::json& figures);
// The channels a one-channel run cleaned, by their labels: " (signal Cz, reference Ring)".
std::string channels_named(const nlohmann::json& figures);
// The run's figures as one JSON document (docs/cleaning.md): on stdout
// with --json, into --summary's file (atomically). `files` in input order.
void write_json_summary(const CleanOptions& o, const std::vector<nlohmann::json>& files,
                        const std::vector<std::string>& failures);

// clean.cpp

// The command's action (add_clean_command's): every input cleaned, its exit status.
int run_clean(CleanOptions& o);

}  // namespace dnfkit::tools
