#include "dnfkit/io/recording_session.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <system_error>
#include <utility>

namespace dnfkit::io {
namespace {

// The conversions a file name may hold: dates and times, nothing that
// depends on the locale or holds a '/' or a space.
constexpr std::string_view kConversions = "YmdHMSjyF%";
// Candidates tried before giving up (NAME-2 ... NAME-9999).
constexpr unsigned kMaxCandidates = 9999;

bool taken(const std::filesystem::path& p) {
  std::error_code error;
  return std::filesystem::symlink_status(p, error).type() != std::filesystem::file_type::not_found;
}

std::filesystem::path with_part(std::filesystem::path p) {
  p += ".part";
  return p;
}

}  // namespace

std::filesystem::path expand_recording_name(const std::filesystem::path& pattern, std::time_t start) {
  const std::string folder = pattern.parent_path().string();
  if (folder.find('%') != std::string::npos) {
    throw std::invalid_argument(pattern.string() + ": time conversions (%) belong in the file name, not in its folder");
  }
  const std::string name = pattern.filename().string();
  for (std::size_t i = 0; i < name.size(); ++i) {
    if (name[i] != '%') continue;
    if (i + 1 == name.size() || kConversions.find(name[i + 1]) == std::string_view::npos) {
      throw std::invalid_argument(pattern.string() + ": '%" + (i + 1 < name.size() ? std::string(1, name[i + 1]) : "") +
                                  "' is not one of the name's conversions (%Y %m %d %H %M %S %j %y %F %%)");
    }
    ++i;
  }
  if (name.find('%') == std::string::npos) return pattern;
  std::tm t{};
  ::localtime_r(&start, &t);
  std::string out(name.size() * 4 + 64, '\0');
  // The format is the user's, checked above to hold only those conversions.
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wformat-nonliteral"
  const auto n = std::strftime(out.data(), out.size(), name.c_str(), &t);
#pragma GCC diagnostic pop
  if (n == 0) throw std::invalid_argument(pattern.string() + ": the name expands to nothing");
  out.resize(n);
  return pattern.parent_path() / out;
}

std::filesystem::path numbered_recording_name(const std::filesystem::path& name, unsigned k) {
  if (k <= 1) return name;
  auto numbered = name;
  numbered.replace_filename(name.stem().string() + "-" + std::to_string(k) + name.extension().string());
  return numbered;
}

void RecordingSessionConfig::validate() const {
  RecorderConfig{.file = file, .fs = fs, .channels = channels, .recording = recording}.validate();
  (void)expand_recording_name(file, std::time(nullptr));
  if (!(first_retry_seconds >= 0 && max_retry_seconds >= first_retry_seconds)) {
    throw std::invalid_argument("recording: retry times must satisfy 0 <= first <= max");
  }
}

RecordingSession::RecordingSession(RecordingSessionConfig config, Log log)
    : config_(std::move(config)), log_(std::move(log)), quantiser_(config_.channels),
      backoff_seconds_(config_.first_retry_seconds) {
  config_.validate();
  if (!log_) log_ = [](const std::string&) {};
  recorder_ = open_free_name(expand_recording_name(config_.file, std::time(nullptr)));
  files_.push_back(recorder_->file());
}

RecordingSession::~RecordingSession() { close(); }

std::unique_ptr<LiveRecorder> RecordingSession::open_free_name(const std::filesystem::path& name) {
  for (unsigned k = 1; k <= kMaxCandidates; ++k) {
    const auto candidate = numbered_recording_name(name, k);
    const auto part = with_part(candidate);
    if (taken(part) && !taken(candidate)) {
      // A crash's leftover: its data made readable, or kept as it is.
      const auto partial = inspect_partial_recording(part);
      if (partial && partial->records > 0 && partial->complete) {
        try {
          finalise_partial_recording(part, candidate);
          log_("recording: finalised " + part.string() + " (left by an earlier run, " +
               std::to_string(partial->records) + " s) as " + candidate.string());
        } catch (const std::exception& e) {
          log_("recording: kept " + part.string() + " as it is (left by an earlier run; " + e.what() + ")");
        }
      } else {
        log_("recording: kept " + part.string() + " beside (left by an earlier run; it holds no complete second)");
      }
    }
    if (taken(candidate) || taken(part)) continue;
    try {
      auto recorder = std::make_unique<LiveRecorder>(
          RecorderConfig{.file = candidate, .fs = config_.fs, .channels = config_.channels, .recording = config_.recording});
      if (k > 1) log_("recording: " + name.string() + " exists and is kept; recording to " + candidate.string());
      return recorder;
    } catch (const RecordingExists&) {
      // Taken between the look and the open: the next name.
    }
  }
  throw RecorderFailure(name.string() + ": no free name among " + std::to_string(kMaxCandidates) + " numbered ones");
}

bool RecordingSession::open_next() {
  try {
    recorder_ = open_free_name(expand_recording_name(config_.file, std::time(nullptr)));
  } catch (const std::exception& e) {
    ++failures_;
    error_ = e.what();
    retry_at_ = Clock::now() + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(backoff_seconds_));
    log_("recording: cannot resume (" + error_ + "); next attempt in " + std::to_string(std::lround(backoff_seconds_)) +
         " s");
    backoff_seconds_ = std::min(std::max(2 * backoff_seconds_, config_.first_retry_seconds), config_.max_retry_seconds);
    return false;
  }
  file_first_ = next_sample_;
  files_.push_back(recorder_->file());
  backoff_seconds_ = config_.first_retry_seconds;
  const auto lost = next_sample_ - stopped_at_;
  // Short enough for one note (80 characters); the log and status say why.
  recorder_->annotate(0, "continues stream sample " + std::to_string(next_sample_) + "; " + std::to_string(lost) +
                             " samples not recorded");
  log_("recording: resumed in " + recorder_->file().string() + " at stream sample " + std::to_string(next_sample_) +
       " (" + std::to_string(lost) + " samples not recorded)");
  return true;
}

void RecordingSession::stop(const std::string& why) {
  // Rows of the record that failed are on no disk: from the end of the
  // file's complete records to this row.
  const auto kept = recorder_->records();
  seconds_closed_ += kept;
  stopped_at_ = file_first_ + kept * record_layout(config_.fs).samples;
  samples_lost_ += next_sample_ + 1 - stopped_at_;
  recorder_.reset();
  ++failures_;
  error_ = why;
  retry_at_ = Clock::now() + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(backoff_seconds_));
  log_("recording stopped: " + why + "; the stream goes on; a new file in " +
       std::to_string(std::lround(backoff_seconds_)) + " s");
  backoff_seconds_ = std::min(std::max(2 * backoff_seconds_, config_.first_retry_seconds), config_.max_retry_seconds);
}

void RecordingSession::write(std::span<const double> row) {
  if (closed_) throw std::logic_error("recording: closed");
  if (!recorder_ && Clock::now() >= retry_at_) (void)open_next();
  if (recorder_) {
    try {
      recorder_->write(row);
    } catch (const RecorderFailure& e) {
      stop(e.what());
    }
  } else {
    ++samples_lost_;
  }
  ++next_sample_;
}

void RecordingSession::annotate(std::uint64_t sample, const std::string& text) {
  if (recorder_ && sample >= file_first_) {
    recorder_->annotate(sample - file_first_, text);
  } else {
    ++notes_lost_;
  }
}

void RecordingSession::close() {
  if (closed_) return;
  closed_ = true;
  if (!recorder_) return;
  try {
    recorder_->close();
  } catch (const std::exception& e) {
    ++failures_;
    error_ = e.what();
    log_(std::string("recording: closing failed: ") + e.what());
  }
  seconds_closed_ += recorder_->records();
  recorder_.reset();
}

RecordingStatus RecordingSession::status() const {
  RecordingStatus s;
  s.recording = recorder_ != nullptr;
  s.files = files_;
  s.file = recorder_ ? recorder_->current_file() : (files_.empty() ? std::filesystem::path() : files_.back());
  s.failures = failures_;
  s.error = error_;
  s.samples_not_recorded = samples_lost_;
  s.notes_not_recorded = notes_lost_;
  s.seconds_recorded = seconds_closed_ + (recorder_ ? recorder_->records() : 0);
  if (!recorder_ && !closed_) {
    s.retry_in_seconds = std::max(0.0, std::chrono::duration<double>(retry_at_ - Clock::now()).count());
  }
  return s;
}

}  // namespace dnfkit::io
