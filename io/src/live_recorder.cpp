#include "dnfkit/io/live_recorder.hpp"

#include <charconv>

#include <fcntl.h>
#include <stdio.h>  // renameat2
#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <ctime>
#include <fstream>
#include <limits>
#include <stdexcept>
#include <utility>

#include "text_number.hpp"

namespace dnfkit::io {
namespace {

// A symmetric digital range (not down to -8388608) with symmetric physical
// bounds puts 0 V on a digital step exactly: the offset is 0.
constexpr double kDigitalMin = -8388607.0, kDigitalMax = 8388607.0;
constexpr double kAnnotationDigitalMin = -8388608.0;  // BDF+ requires the full range there
// The annotation signal's samples per record of n samples. A gap needs a
// delivered sample between it and the next, so at most n / 2 gaps a record,
// each a note of about 60 bytes: 10 n samples (30 n bytes) hold every note
// of the worst link in the record it belongs to. (400, about 20 notes, lost
// the notes of a link with 30 % bad lines, and with them the gaps that
// `dnfkit clean` must bridge to reproduce the stream.)
std::size_t annotation_samples(std::size_t record_samples) { return std::max<std::size_t>(400, 10 * record_samples); }

std::string field(const std::string& text, std::size_t width) {
  std::string f = text.substr(0, width);
  f.resize(width, ' ');
  return f;
}

std::string number(double v, std::size_t width) {
  char text[32];
  std::snprintf(text, sizeof text, "%.*g", static_cast<int>(width), v);
  std::string s = text;
  if (s.size() > width) throw std::invalid_argument("BDF: the number " + s + " does not fit in " + std::to_string(width) + " characters");
  return field(s, width);
}

void write_all(int fd, const void* data, std::size_t size, off_t at) {
  const auto* p = static_cast<const std::uint8_t*>(data);
  while (size > 0) {
    const auto n = ::pwrite(fd, p, size, at);
    if (n < 0) {
      if (errno == EINTR) continue;
      throw RecorderFailure(std::string("write failed: ") + std::strerror(errno));
    }
    p += n;
    at += n;
    size -= static_cast<std::size_t>(n);
  }
}

// `from` to `to` unless `to` exists (RENAME_NOREPLACE; link + unlink where a
// file system lacks it): a recording never replaces another.
void rename_without_replacing(const std::filesystem::path& from, const std::filesystem::path& to) {
  if (::renameat2(AT_FDCWD, from.c_str(), AT_FDCWD, to.c_str(), RENAME_NOREPLACE) == 0) return;
  int error = errno;
  if (error == EINVAL || error == ENOSYS) {
    if (::link(from.c_str(), to.c_str()) == 0) {
      ::unlink(from.c_str());
      return;
    }
    error = errno;
  }
  if (error == EEXIST) throw RecordingExists(to.string() + " exists: a recording is never overwritten");
  throw RecorderFailure(to.string() + ": cannot rename the recording into place: " + std::strerror(error));
}

// The fixed-width header fields of a BDF file as numbers.
std::optional<std::uint64_t> header_number(const std::string& header, std::size_t at, std::size_t width) {
  if (header.size() < at + width) return std::nullopt;
  std::uint64_t value = 0;
  const char* begin = header.data() + at;
  const char* end = begin + width;
  while (begin < end && *begin == ' ') ++begin;
  const auto [stop, ec] = std::from_chars(begin, end, value);
  if (ec != std::errc() || stop == begin) return std::nullopt;
  for (const char* p = stop; p < end; ++p) {
    if (*p != ' ') return std::nullopt;
  }
  return value;
}

RecorderConfig validated(RecorderConfig config) {
  config.validate();
  return config;
}

}  // namespace

RecorderChannel recorder_channel(const ChannelInfo& source_channel) {
  if (source_channel.unit.empty()) return {source_channel.label, "", kDigitalMin, kDigitalMax};
  constexpr double kHeadroom = 1.0001;
  constexpr double kLargestBound = 1e7;  // 7 digits: the 8-character field with the sign
  const double full_scale = (source_channel.full_scale > 0 ? source_channel.full_scale : 1.0) * kHeadroom;
  std::string unit = source_channel.unit;
  double per_unit = 1.0;  // recorded units per source unit
  if (source_channel.unit == "V") {
    // The finest unit whose bound fits; V even if it does not (then the header check reports it).
    for (const auto& [candidate, factor] : {std::pair{"uV", 1e6}, std::pair{"mV", 1e3}, std::pair{"V", 1.0}}) {
      unit = candidate;
      per_unit = factor;
      if (std::ceil(full_scale * factor) < kLargestBound) break;
    }
  }
  const double bound = std::ceil(full_scale * per_unit);
  if (source_channel.unit != "V") {
    return {"MISC " + source_channel.label, unit, -bound, bound, "source channel " + source_channel.label};
  }
  return {source_channel.label, unit, -bound, bound, {}};
}

std::vector<RecorderChannel> recorder_channels(std::span<const ChannelInfo> source_channels) {
  std::vector<RecorderChannel> out;
  std::vector<std::size_t> digital;
  bool trigger_name_taken = false;
  for (const auto& c : source_channels) {
    if (c.unit.empty()) digital.push_back(out.size());
    const auto named = [&](std::string_view name) {
      return std::ranges::equal(c.label, name, [](unsigned char a, unsigned char b) { return std::tolower(a) == b; });
    };
    trigger_name_taken = trigger_name_taken || named("status") || named("trigger");
    out.push_back(recorder_channel(c));
  }
  if (digital.size() == 1 && !trigger_name_taken) {
    auto& din = out[digital.front()];
    din.transducer = "digital input " + din.label;
    din.label = "Status";
  }
  return out;
}

RecorderChannel cleaned_recorder_channel(const std::string& label) { return {label, "uV", -100000, 100000}; }

RecordLayout record_layout(double fs) {
  if (!std::isfinite(fs) || !(fs > 0.0)) {
    throw std::invalid_argument("the sampling rate " + detail::format_number(fs) + " Hz must be positive");
  }
  for (std::uint32_t seconds = 1; seconds <= kMaxRecordSeconds; ++seconds) {
    const double samples = fs * seconds;
    // A declared rate is a decimal such as 250.5 or 0.25: whole to 1e-9 of itself.
    if (samples >= 1.0 && std::abs(samples - std::round(samples)) <= 1e-9 * samples) {
      return {seconds, static_cast<std::size_t>(std::llround(samples))};
    }
  }
  throw std::invalid_argument("at " + detail::format_number(fs) + " Hz no record of 1 to " +
                              std::to_string(kMaxRecordSeconds) + " s holds a whole number of samples");
}

void RecorderConfig::validate() const {
  if (file.empty()) throw std::invalid_argument("recorder: no file");
  try {
    (void)record_layout(fs);
  } catch (const std::invalid_argument& e) {
    throw std::invalid_argument(std::string("recorder: ") + e.what());
  }
  if (channels.empty()) throw std::invalid_argument("recorder: no channels");
  for (const auto& c : channels) {
    if (!(c.physical_max > c.physical_min)) {
      throw std::invalid_argument("recorder: channel '" + c.label + "' needs physical_max > physical_min");
    }
  }
}

SampleQuantiser::SampleQuantiser(const std::vector<RecorderChannel>& channels) {
  for (const auto& c : channels) {
    // EDFlib's reading formula: phys = bitvalue * (offset + digital).
    const double bitvalue = (c.physical_max - c.physical_min) / (kDigitalMax - kDigitalMin);
    // The same units as the readers scale (MNE's convention): uV, mV, else as is.
    const double to_si = c.unit == "uV" ? 1e-6 : c.unit == "mV" ? 1e-3 : 1.0;
    mapping_.push_back({bitvalue, c.physical_max / bitvalue - kDigitalMax, to_si});
  }
}

std::int32_t SampleQuantiser::digital(std::size_t c, double value) const {
  const auto& m = mapping_[c];
  const double unit_value = std::isfinite(value) ? value / m.to_si : 0.0;
  return static_cast<std::int32_t>(std::clamp(std::round(unit_value / m.bitvalue - m.offset), kDigitalMin, kDigitalMax));
}

double SampleQuantiser::quantise(std::size_t c, double value) const {
  const auto& m = mapping_.at(c);
  return m.bitvalue * (m.offset + digital(c, value)) * m.to_si;
}

std::optional<PartialRecording> inspect_partial_recording(const std::filesystem::path& file) {
  std::ifstream in(file, std::ios::binary);
  std::string fixed(256, '\0');
  if (!in.read(fixed.data(), 256) || fixed.compare(0, 8, "\xff" "BIOSEMI") != 0) return std::nullopt;
  const auto header = header_number(fixed, 184, 8);
  const auto records = header_number(fixed, 236, 8);
  const auto signals = header_number(fixed, 252, 4);
  if (!header || !records || !signals || *signals == 0 || *signals > 4096 || *header != 256 * (*signals + 1)) return std::nullopt;
  // Samples per record of each signal: the header's 8-character fields at
  // 256 + 216 ns (after labels, transducers, units, four ranges, filters).
  std::string fields(*signals * 8, '\0');
  in.seekg(static_cast<std::streamoff>(256 + 216 * *signals));
  if (!in.read(fields.data(), static_cast<std::streamsize>(fields.size()))) return std::nullopt;
  std::uint64_t record_bytes = 0;
  for (std::uint64_t k = 0; k < *signals; ++k) {
    const auto n = header_number(fields, static_cast<std::size_t>(8 * k), 8);
    if (!n) return std::nullopt;
    record_bytes += 3 * *n;
  }
  std::error_code error;
  const auto size = std::filesystem::file_size(file, error);
  if (error) return std::nullopt;
  const bool fits = record_bytes == 0 || *records <= (std::numeric_limits<std::uint64_t>::max() - *header) / record_bytes;
  return PartialRecording{*records, fits && size >= *header + *records * record_bytes};
}

void finalise_partial_recording(const std::filesystem::path& part, const std::filesystem::path& file) {
  rename_without_replacing(part, file);
}

LiveRecorder::LiveRecorder(RecorderConfig config)
    : config_(validated(std::move(config))), layout_(record_layout(config_.fs)), quantiser_(config_.channels) {
  const std::size_t ns = config_.channels.size() + 1;
  std::error_code error;
  if (std::filesystem::symlink_status(config_.file, error).type() != std::filesystem::file_type::not_found) {
    throw RecordingExists(config_.file.string() + " exists: a recording is never overwritten");
  }
  std::string h;
  std::time_t now = std::time(nullptr);
  std::tm t{};
  ::localtime_r(&now, &t);
  char date[32], clock[16], start[48];
  // EDF's start date has a two-digit year (1985-2084, by the spec's clipping rule).
  std::snprintf(date, sizeof date, "%02d.%02d.%02d", t.tm_mday, t.tm_mon + 1, t.tm_year % 100);
  std::strftime(clock, sizeof clock, "%H.%M.%S", &t);
  static const char* months[] = {"JAN", "FEB", "MAR", "APR", "MAY", "JUN", "JUL", "AUG", "SEP", "OCT", "NOV", "DEC"};
  std::snprintf(start, sizeof start, "Startdate %02d-%s-%04d", t.tm_mday, months[t.tm_mon], t.tm_year + 1900);
  h += '\xff';
  h += "BIOSEMI";
  h += field("X X X X", 80);
  h += field(std::string(start) + " X X " + config_.recording, 80);
  h += field(date, 8) + field(clock, 8);
  h += number(static_cast<double>(256 * (ns + 1)), 8);
  h += field("BDF+C", 44);
  h += field("0", 8);  // records: rewritten after each record
  h += number(static_cast<double>(layout_.seconds), 8);  // the record's duration in s
  h += number(static_cast<double>(ns), 4);
  const auto each = [&](auto&& text_of, std::size_t width) {
    for (std::size_t s = 0; s < ns; ++s) h += field(text_of(s), width);
  };
  const auto is_annotation = [&](std::size_t s) { return s == ns - 1; };
  each([&](std::size_t s) { return is_annotation(s) ? std::string("BDF Annotations") : config_.channels[s].label; }, 16);
  each([&](std::size_t s) { return is_annotation(s) ? std::string() : config_.channels[s].transducer; }, 80);
  each([&](std::size_t s) { return is_annotation(s) ? std::string() : config_.channels[s].unit; }, 8);
  each([&](std::size_t s) { return is_annotation(s) ? number(-1, 8) : number(config_.channels[s].physical_min, 8); }, 8);
  each([&](std::size_t s) { return is_annotation(s) ? number(1, 8) : number(config_.channels[s].physical_max, 8); }, 8);
  each([&](std::size_t s) { return number(is_annotation(s) ? kAnnotationDigitalMin : kDigitalMin, 8); }, 8);
  each([](std::size_t) { return number(kDigitalMax, 8); }, 8);
  each([](std::size_t) { return std::string(); }, 80);
  const auto tal_samples = static_cast<double>(annotation_samples(layout_.samples));
  each([&](std::size_t s) { return number(is_annotation(s) ? tal_samples : static_cast<double>(layout_.samples), 8); }, 8);
  each([](std::size_t) { return std::string(); }, 32);

  // O_EXCL: a FILE.part left by a crash holds data of its own.
  fd_ = ::open(partial_file().c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0644);
  if (fd_ < 0) {
    const int e = errno;
    if (e == EEXIST) throw RecordingExists(partial_file().string() + " exists: a recording is never overwritten");
    throw RecorderFailure(partial_file().string() + ": cannot create: " + std::strerror(e));
  }
  try {
    write_all(fd_, h.data(), h.size(), 0);
  } catch (const RecorderFailure& e) {
    // Only a header of ours: nothing to keep.
    ::close(fd_);
    fd_ = -1;
    ::unlink(partial_file().c_str());
    throw RecorderFailure(partial_file().string() + ": " + e.what());
  }
  annotation_bytes_ = 3 * annotation_samples(layout_.samples);
  record_.assign(3 * layout_.samples * config_.channels.size() + annotation_bytes_, 0);
}

LiveRecorder::~LiveRecorder() {
  try {
    close();
  } catch (...) {
    // A destructor must not throw; close() explicitly to see errors.
  }
}

void LiveRecorder::write(std::span<const double> values) {
  if (fd_ < 0) throw std::logic_error("recorder: closed");
  if (values.size() != config_.channels.size()) throw std::invalid_argument("recorder: wrong number of values");
  const std::size_t n = layout_.samples;
  for (std::size_t c = 0; c < values.size(); ++c) {
    const auto u = static_cast<std::uint32_t>(quantiser_.digital(c, values[c]));
    std::uint8_t* p = record_.data() + 3 * (c * n + filled_);
    p[0] = static_cast<std::uint8_t>(u);
    p[1] = static_cast<std::uint8_t>(u >> 8);
    p[2] = static_cast<std::uint8_t>(u >> 16);
  }
  ++samples_;
  if (++filled_ == n) write_record();
}

std::filesystem::path LiveRecorder::partial_file() const {
  auto p = config_.file;
  p += ".part";
  return p;
}

std::string gap_annotation(std::uint64_t count, const std::string& reason, bool bridged) {
  return "gap " + std::to_string(count) + " samples (" + reason + "), " + (bridged ? "bridged" : "restarted");
}

std::optional<GapNote> parse_gap_annotation(std::string_view text) {
  constexpr std::string_view prefix = "gap ";
  if (!text.starts_with(prefix)) return std::nullopt;
  GapNote note;
  const auto* begin = text.data() + prefix.size();
  const auto [end, ec] = std::from_chars(begin, text.data() + text.size(), note.count);
  if (ec != std::errc() || end == begin) return std::nullopt;
  note.bridged = text.ends_with(", bridged");
  return note;
}

bool is_recorder_note(std::string_view text) {
  return parse_gap_annotation(text).has_value() || text.starts_with("no data") ||
         text.starts_with("continues stream sample ") || text.starts_with("guard ");
}

std::string guard_annotation(const std::string& channel, const std::string& state) {
  return "guard " + channel + ": " + state;
}

void LiveRecorder::annotate(std::uint64_t sample, const std::string& text) { annotations_.emplace_back(sample, text); }

void LiveRecorder::write_record() {
  const std::size_t n = layout_.samples;
  const std::size_t data_bytes = 3 * n * config_.channels.size();
  std::uint8_t* tal = record_.data() + data_bytes;
  std::memset(tal, 0, annotation_bytes_);
  char text[64];
  std::snprintf(text, sizeof text, "+%llu\x14\x14", static_cast<unsigned long long>(records_ * layout_.seconds));
  std::size_t used = std::strlen(text) + 1;  // the time-keeping TAL and its 0
  std::memcpy(tal, text, used - 1);
  // Annotations that fit go into this record; the rest wait for the next.
  std::vector<std::pair<std::uint64_t, std::string>> later;
  for (const auto& [sample, what] : annotations_) {
    char onset[64];
    std::snprintf(onset, sizeof onset, "+%.6f\x14", static_cast<double>(sample) / config_.fs);
    if (sample == kPaddingMark) {
      // The padding of the last record: onset and duration (0x15) in seconds.
      std::snprintf(onset, sizeof onset, "+%.6f\x15%.6f\x14",
                    static_cast<double>(records_ * n + padding_from_) / config_.fs,
                    static_cast<double>(n - padding_from_) / config_.fs);
    }
    std::string entry = onset + what.substr(0, 80) + "\x14";
    if (used + entry.size() + 1 <= annotation_bytes_) {
      std::memcpy(tal + used, entry.data(), entry.size());
      used += entry.size() + 1;
    } else {
      later.emplace_back(sample, what);
    }
  }
  annotations_ = std::move(later);
  // The next record starts empty whatever happens to this one.
  filled_ = 0;
  const auto reset = [&] { std::fill(record_.begin(), record_.begin() + static_cast<std::ptrdiff_t>(data_bytes), std::uint8_t{0}); };
  try {
    write_all(fd_, record_.data(), record_.size(), header_bytes() + static_cast<off_t>(records_ * record_.size()));
    const std::string count = field(std::to_string(records_ + 1), 8);
    write_all(fd_, count.data(), count.size(), 236);
    ++records_;
    if (!renamed_) {
      rename_without_replacing(partial_file(), config_.file);
      renamed_ = true;
    }
  } catch (const std::runtime_error& e) {
    reset();
    const auto where = current_file().string();
    abandon();
    throw RecorderFailure(where + ": " + e.what() + " (" + std::to_string(records_) + " complete records kept)");
  }
  reset();
}

std::int64_t LiveRecorder::header_bytes() const noexcept {
  return static_cast<std::int64_t>(256 * (config_.channels.size() + 2));
}

void LiveRecorder::abandon() noexcept {
  if (fd_ < 0) return;
  // A record written only in part, or written but not counted, is cut off:
  // the file is what its header says. Shrinking needs no space.
  (void)::ftruncate(fd_, header_bytes() + static_cast<off_t>(records_ * record_.size()));
  ::close(fd_);
  fd_ = -1;
  annotations_.clear();
  // Nothing of ours to keep: the header alone is no recording.
  if (records_ == 0) ::unlink(partial_file().c_str());
}

void LiveRecorder::close() {
  if (fd_ < 0) return;
  if (filled_ > 0) {
    // The last, partial second: padded with zeros so that it is a record,
    // and the padding annotated so that readers know it holds no data.
    padding_from_ = filled_;
    annotations_.emplace_back(kPaddingMark, "no data (padding of the last record)");
    filled_ = layout_.samples;
    write_record();
  } else if (records_ > 0 && !annotations_.empty()) {
    // Notes after the last record: a record of padding carries them.
    padding_from_ = 0;
    annotations_.emplace_back(kPaddingMark, "no data (padding of the last record)");
    write_record();
  }
  // Notes that did not fit (never with the size above, but a note must
  // not be lost): more padding records carry them.
  while (!annotations_.empty() && records_ > 0) {
    padding_from_ = 0;
    write_record();
  }
  if (::fsync(fd_) != 0 && errno != EINVAL) {
    const std::string why = std::strerror(errno);
    const auto where = current_file().string();
    abandon();
    throw RecorderFailure(where + ": fsync failed: " + why);
  }
  ::close(fd_);
  fd_ = -1;
  // Nothing recorded: no file at all rather than one without data.
  if (records_ == 0) std::filesystem::remove(partial_file());
}

}  // namespace dnfkit::io
