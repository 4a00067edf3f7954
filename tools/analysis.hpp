#pragma once
// What the analysis commands (psd, p300, snr, report) share: reading a
// recording with its sampling rate, choosing columns by label or number,
// and refusing non-finite samples and unusable trigger columns with a
// message that names the file and line.

#include <filesystem>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "dnfkit/io/recording.hpp"

namespace dnfkit::tools {

struct LoadedRecording {
  std::filesystem::path file;
  io::Recording data;
  double fs = 0.0;
  /// The cleaned channel whose columns the chain's names ("dnf", "signal",
  /// "lms") choose in a file `dnfkit clean` wrote (--channel; empty: the
  /// only one there): pipeline::chain_columns_in.
  std::string channel;
};

/// fs: the command line's --fs; must agree with the rate of files that
/// carry one (EDF, audio). Text tables take --fs, else the rate of their
/// "time" column (seconds, uniform steps; throws FILE:LINE where not).
/// read: how a file of several streams is read (XDF: --stream).
LoadedRecording load_recording(const std::filesystem::path& file, std::optional<double> fs,
                               const io::ReadOptions& read = {});

/// --fs against the rate of the table's time column, if it gives one: throws
/// naming the file and both rates when they differ by more than 1 %.
void check_time_column_rate(const std::filesystem::path& file, double fs, std::optional<double> time_column_fs);

/// spec: a label of the file ("Cz_dnf"), a 1-based column number ("3"), or
/// the chain's name of a column of the channel r.channel ("dnf" for
/// "Cz_dnf", "signal" for "Cz").
std::size_t column_index(const LoadedRecording& r, const std::string& spec, const char* role);

/// The recording with the columns of its cleaned channel r.channel under
/// the chain's names ("Cz_dnf" as "dnf") and a time column if it had none
/// (EDF): as the report draws a cleaned recording.
io::Recording with_chain_labels(LoadedRecording r);

/// The column, after checking every sample is finite.
std::span<const double> finite_column(const LoadedRecording& r, std::size_t index, const char* role);

/// The trigger signal: the column `spec` if given; otherwise a column named
/// "trigger" if there is one, else the file's events (EDF annotations) as
/// unit pulses. Throws when there is none or it is constant.
std::vector<double> trigger_signal(const LoadedRecording& r, const std::optional<std::string>& spec);

/// Writes text to the file atomically, or to stdout when path is empty.
void write_text(const std::string& path, const std::string& text);

/// Two columns as tab-separated text under a header line, with every digit
/// needed to read the doubles back exactly.
std::string two_column_text(const std::string& header, const std::vector<double>& a, const std::vector<double>& b);

/// "a:b" -> {a, b} (a band in Hz or an interval in s); throws naming `what`.
std::pair<double, double> parse_range(const std::string& text, const char* what);

/// Whole seconds that `dnfkit clean` with its defaults spends before the DNF
/// learns (pre-filter settling, then filling the delay line): where `report`
/// and `snr` start scoring unless told (--start).
double default_warmup_seconds(double fs);

}  // namespace dnfkit::tools
