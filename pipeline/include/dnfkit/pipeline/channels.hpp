#pragma once
// Several cleaned channels, one runner: the [[channel]] tables that dnfkitd
// and `dnfkit clean --config` read alike, several chains run over one
// recording in one pass (the chains shared among threads as the live bank
// shares them), and a file that saves and loads every channel's chain.

#include <cstddef>
#include <filesystem>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "dnfkit/pipeline/chain.hpp"
#include "dnfkit/pipeline/chain_settings.hpp"
#include "dnfkit/pipeline/toml_reader.hpp"

namespace dnfkit::pipeline {

/// The keys of a [[channel]] table besides the chain sections.
inline constexpr std::string_view channel_keys[] = {"label", "signal", "reference", "unit"};

/// One [[channel]] table: which source channels it cleans and how.
struct ChannelSpec {
  std::string label;      ///< the cleaned channel's name ("SIGNAL_dnf" by default)
  std::string signal;     ///< source channel label (or 1-based number)
  /// Source channels of the references: one (`reference = "ring"`) or
  /// several (`reference = ["ring", "emg_l"]`), as written.
  std::vector<std::string> references;
  std::string unit = "V";
  ChainSettings settings;  ///< `given`, then the channel's own tables, then the file's
};

/// The [[channel]] tables of `root` (at least one; labels unique). Each
/// channel's settings layer `given` (flags) over its own chain tables over
/// the file's chain sections.
std::vector<ChannelSpec> read_channel_specs(const toml::table& root, const TomlReader& reader,
                                            const ChainSettings& given = {});

/// The index of a channel named by label or by 1-based number among
/// `labels`; throws std::runtime_error "`where`: no source channel 'x' (the
/// source has a, b, or 1..N)".
std::size_t find_channel(std::span<const std::string> labels, std::string_view name, std::string_view where);

/// How `dnfkit clean` labels a chain's columns (Chain::columns(), with or
/// without "time" first) in the files it writes: each by the label of the
/// signal it cleans, `prefix` ("Cz"): the signal as the outputs carry it
/// (pre-filtered, delayed) as "Cz", the computed columns as "Cz_dnf",
/// "Cz_remover", "Cz_lms" ..., the first reference as `reference` ("Ring")
/// when given, else "Cz_reference"; "time" and "trigger" as they are.
std::vector<std::string> output_labels(std::span<const std::string> chain_columns, std::string_view prefix,
                                       std::string_view reference = {});

/// A chain column found among a file's labels: `column` as Chain::columns()
/// names it ("dnf"), at `index`.
struct ChainColumn {
  std::string column;
  std::size_t index = 0;
};
/// The inverse of output_labels, for the analyses: the chain columns of the
/// channel `prefix` among `labels` (a table of one channel or many, any
/// format clean writes). Empty `prefix`: the only channel (one whose "_dnf"
/// column is there), or a file whose labels are the chain's own ("dnf",
/// as dnfkitd's recordings and older files have them). The reference is
/// "PREFIX_reference", else in a table of one channel the one label no
/// other role claims. Throws std::runtime_error naming the channels there
/// when `prefix` is none of them or, empty, several are.
std::vector<ChainColumn> chain_columns_in(std::span<const std::string> labels, std::string_view prefix = {});

/// One channel's inputs over the whole recording.
struct ChannelInputs {
  std::span<const double> signal;
  std::vector<std::span<const double>> references;
};

/// Runs chains[i] over inputs[i] (Chain::run, with the same trigger and
/// gaps), the chains split into `threads` groups of about equal cost
/// (dnf::cost_groups, as the live bank splits them), each group on its own
/// thread; every chain gives exactly what it gives run alone. threads 0:
/// one per hardware thread, at most one per chain.
std::vector<CleanedRecording> run_channels(std::span<Chain> chains, std::span<const ChannelInputs> inputs,
                                           std::span<const double> trigger, std::span<const LinkGap> gaps = {},
                                           std::size_t threads = 1);

/// Every channel's chain in one file: [chains] (format) and one [[channel]]
/// per chain (label, then the chain's tables as Chain::save writes them),
/// written atomically. `running` adds each chain's whole running state
/// (state.running: dnf::NoiseCanceller::running_state), with which a live
/// chain continues bit for bit after a restart (dnfkitd).
void save_chains(const std::filesystem::path& file, std::span<const std::string> labels,
                 std::span<const dnf::NoiseCanceller* const> chains, bool running = false);
struct LabelledChain {
  std::string label;
  Chain chain;  ///< settings and trained weights (filters and delay lines at rest)
  std::vector<double> running;  ///< the saved running state, when there is one
};
/// The chains saved by save_chains (throws naming the file and key).
std::vector<LabelledChain> load_chains(const std::filesystem::path& file);

/// Throws std::runtime_error "`where`: ..." unless `chain` ran at `fs` with
/// `references` references (`input` names what runs at fs).
void check_chain_fits(const Chain& chain, std::string_view where, double fs, std::size_t references,
                      std::string_view input = "the recording");
/// The saved chain of every spec, in the specs' order: found by label in
/// `file`, each spec's given settings agreeing with it
/// (ChainSettings::check_matches), made at `fs` with the spec's number of
/// references. Throws naming the file, the channel and what differs.
std::vector<LabelledChain> load_chains_for(const std::filesystem::path& file, std::span<const ChannelSpec> specs,
                                           double fs, std::string_view input = "the recording");

}  // namespace dnfkit::pipeline
