#pragma once
// A live stream's recording as a series of BDF+ files (LiveRecorder) that
// survives its own failures: a write that fails (a full disk, a file-size
// limit, a vanished folder) stops the recording, not the stream. The file
// written so far stays valid, the failure is logged and reported, and the
// session retries with backoff (1 s, doubling, at most 60 s by default) in a
// new file, never under a name that exists.
//
// Names. `file` may hold strftime conversions in its last part (%Y %m %d %H
// %M %S %j %y %F %%), filled in with the local start time of each file, as
// the BDF header's start date and time are. A name that is taken (a file, a
// directory, a FILE.part) is never overwritten: the file is NAME-2.bdf,
// NAME-3.bdf, ... (the first free one). A FILE.part left by a crash is
// finalised as FILE when it holds at least one complete record (its data is
// then readable), and kept beside, untouched, when it holds none; either way
// the log says which.
//
// Stream samples. Rows are written in stream order, one per sample counter
// from 0; a file opened later (a retry) starts at the counter it resumes at,
// and its first note says so. annotate() takes stream counters.

#include <chrono>
#include <cstdint>
#include <ctime>
#include <filesystem>
#include <functional>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "dnfkit/io/live_recorder.hpp"

namespace dnfkit::io {

/// `pattern` with its strftime conversions filled in for `start` (local time).
/// Throws std::invalid_argument for a conversion other than the documented
/// ones, or one outside the last part of the path.
std::filesystem::path expand_recording_name(const std::filesystem::path& pattern, std::time_t start);
/// The k-th candidate name for a recording: `name` itself for k = 1, else
/// NAME-k.EXT ("rec.bdf" -> "rec-2.bdf").
std::filesystem::path numbered_recording_name(const std::filesystem::path& name, unsigned k);

struct RecordingSessionConfig {
  std::filesystem::path file;  ///< name or strftime pattern (see above)
  double fs = 250;  ///< Hz
  std::vector<RecorderChannel> channels;
  std::string recording = "dnfkitd";  ///< the header's recording field
  double first_retry_seconds = 1.0;   ///< after a failure; doubled after each failed retry
  double max_retry_seconds = 60.0;
  void validate() const;
};

struct RecordingStatus {
  bool recording = false;                     ///< a file is open and being written
  std::filesystem::path file;                 ///< the file being written, or the last one
  std::vector<std::filesystem::path> files;   ///< every file this session wrote, in order
  std::uint64_t failures = 0;                 ///< writes or retries that failed
  std::string error;                          ///< why the recording stopped last ("" if it never did)
  std::uint64_t samples_not_recorded = 0;     ///< stream samples that fell into a stop
  std::uint64_t notes_not_recorded = 0;       ///< annotations that did
  std::uint64_t seconds_recorded = 0;         ///< complete 1 s records over all files
  std::optional<double> retry_in_seconds;     ///< while stopped: time to the next attempt
};

class RecordingSession {
 public:
  using Log = std::function<void(const std::string&)>;
  using Clock = std::chrono::steady_clock;

  /// Opens the first file. Throws when it cannot: at start an operator is
  /// there to see it, and no data has been lost yet.
  RecordingSession(RecordingSessionConfig config, Log log);
  ~RecordingSession();
  RecordingSession(const RecordingSession&) = delete;
  RecordingSession& operator=(const RecordingSession&) = delete;

  /// What a reader of the recording gets back for a value on each channel;
  /// the same whether a file is open or not.
  [[nodiscard]] const SampleQuantiser& quantiser() const noexcept { return quantiser_; }
  /// The next stream sample's row. Never throws for a file's failure.
  void write(std::span<const double> row);
  /// A note at stream sample `sample` (not before the current file's start).
  void annotate(std::uint64_t sample, const std::string& text);
  /// Closes the current file (padding its last record); errors are logged.
  void close();
  [[nodiscard]] RecordingStatus status() const;

 private:
  /// A new file at the next free name; false (logged) when it cannot be opened.
  bool open_next();
  [[nodiscard]] std::unique_ptr<LiveRecorder> open_free_name(const std::filesystem::path& name);
  void stop(const std::string& why);

  RecordingSessionConfig config_;
  Log log_;
  SampleQuantiser quantiser_;
  std::unique_ptr<LiveRecorder> recorder_;
  std::uint64_t next_sample_ = 0;   // stream counter of the next row
  std::uint64_t file_first_ = 0;    // stream counter of the current file's first row
  std::uint64_t stopped_at_ = 0;    // stream counter where the last stop began
  std::uint64_t seconds_closed_ = 0;  // complete records of the files closed
  std::vector<std::filesystem::path> files_;
  std::uint64_t failures_ = 0, samples_lost_ = 0, notes_lost_ = 0;
  std::string error_;
  double backoff_seconds_;
  Clock::time_point retry_at_{};
  bool closed_ = false;
};

}  // namespace dnfkit::io
