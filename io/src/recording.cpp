#include "dnfkit/io/recording.hpp"

#include <edflib.h>
#include <sndfile.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <iterator>
#include <mutex>
#include <stdexcept>

#include "dnfkit/io/atomic_file.hpp"
#include "dnfkit/io/brainvision.hpp"
#include "dnfkit/io/live_recorder.hpp"
#include "dnfkit/io/xdf.hpp"
#include "dnfkit/io/table.hpp"
#include "text_number.hpp"

namespace dnfkit::io {
namespace {

using detail::format_number;

std::string lower_extension(const std::filesystem::path& file) {
  std::string ext = file.extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return ext;
}

// EDF's physical dimension: the volts per unit of a voltage ("uV", "mV",
// "V"), none for any other; MNE scales the same and takes the rest as is.
std::optional<double> volts_per_unit(std::string_view dimension) {
  if (dimension.starts_with("uV") || dimension.starts_with("\xb5V") || dimension.starts_with("\xc2\xb5V")) return 1e-6;
  if (dimension.starts_with("mV")) return 1e-3;
  if (dimension == "V") return 1.0;
  return std::nullopt;
}

std::string trimmed(const char* text) {
  std::string s = text;
  s.erase(s.find_last_not_of(' ') + 1);
  return s;
}

// EDFlib keeps its open files in global tables without locking; one EDF
// file at a time, so that `dnfkit clean -j N` may read and write EDF safely.
std::mutex& edflib_mutex() {
  static std::mutex m;
  return m;
}

Recording read_edf(const std::filesystem::path& file) {
  std::lock_guard lock(edflib_mutex());
  edf_hdr_struct hdr{};
  if (edfopen_file_readonly(file.c_str(), &hdr, EDFLIB_READ_ALL_ANNOTATIONS) < 0) {
    throw std::runtime_error(file.string() + ": not a readable EDF/BDF file (EDFlib error " +
                             std::to_string(hdr.filetype) + ")");
  }
  const int handle = hdr.handle;
  Recording r;
  try {
    if (hdr.edfsignals < 1) throw std::runtime_error(file.string() + ": no signals");
    const auto& first = hdr.signalparam[0];
    r.fs = static_cast<double>(first.smp_in_datarecord) * static_cast<double>(EDFLIB_TIME_DIMENSION) /
           static_cast<double>(hdr.datarecord_duration);
    for (int s = 0; s < hdr.edfsignals; ++s) {
      const auto& p = hdr.signalparam[s];
      if (p.smp_in_datarecord != first.smp_in_datarecord) {
        throw std::runtime_error(file.string() + ": signal '" + p.label +
                                 "' has another sampling rate than the first; resample to one rate first");
      }
      std::vector<double> x(static_cast<std::size_t>(p.smp_in_file));
      if (edfread_physical_samples(handle, s, static_cast<int>(x.size()), x.data()) != static_cast<int>(x.size())) {
        throw std::runtime_error(file.string() + ": cannot read signal '" + std::string(p.label) + "'");
      }
      const auto dimension = trimmed(p.physdimension);
      const auto scale = volts_per_unit(dimension);
      if (scale) {
        for (auto& v : x) v *= *scale;
      }
      r.units.push_back(scale ? std::string(volts) : dimension);
      r.labels.push_back(trimmed(p.label));
      r.channels.push_back(std::move(x));
    }
    r.start = StartTime{hdr.startdate_year,    hdr.startdate_month,  hdr.startdate_day,     hdr.starttime_hour,
                        hdr.starttime_minute,  hdr.starttime_second, hdr.starttime_subsecond};
    for (long long a = 0; a < hdr.annotations_in_file; ++a) {
      edf_annotation_struct annot{};
      if (edf_get_annotation(handle, static_cast<int>(a), &annot) == 0) {
        const double t = static_cast<double>(annot.onset) / static_cast<double>(EDFLIB_TIME_DIMENSION);
        r.events.push_back({static_cast<std::size_t>(std::llround(t * r.fs)), annot.annotation});
      }
    }
  } catch (...) {
    edfclose_file(handle);
    throw;
  }
  edfclose_file(handle);
  return r;
}

void write_edf(const std::filesystem::path& file, const Recording& r, bool bdf) {
  // 250.5 Hz: records of 2 s, 501 samples each.
  RecordLayout layout;
  try {
    layout = record_layout(r.fs);
  } catch (const std::invalid_argument& e) {
    throw std::runtime_error(file.string() + ": EDF: " + e.what());
  }
  const int fs = static_cast<int>(layout.samples);
  AtomicFile out(file);
  std::lock_guard lock(edflib_mutex());
  const int nsig = static_cast<int>(r.channels.size());
  const int handle = edfopen_file_writeonly(out.temporary_path().c_str(),
                                            bdf ? EDFLIB_FILETYPE_BDFPLUS : EDFLIB_FILETYPE_EDFPLUS, nsig);
  if (handle < 0) throw std::runtime_error(file.string() + ": EDFlib cannot create the file (error " + std::to_string(handle) + ")");
  const int dig_max = bdf ? 8388607 : 32767;
  // Volts are stored in uV; any other unit as it is.
  std::vector<double> scales;
  for (int s = 0; s < nsig; ++s) scales.push_back(r.unit(static_cast<std::size_t>(s)) == volts ? 1e6 : 1.0);
  // EDFlib's duration is in units of 10 us.
  bool ok = layout.seconds == 1 || edf_set_datarecord_duration(handle, static_cast<int>(layout.seconds) * 100000) == 0;
  for (int s = 0; s < nsig; ++s) {
    const auto& x = r.channels[static_cast<std::size_t>(s)];
    const double scale = scales[static_cast<std::size_t>(s)];
    double lo = 0, hi = 0;
    if (!x.empty()) {
      const auto [mn, mx] = std::minmax_element(x.begin(), x.end());
      lo = *mn * scale;
      hi = *mx * scale;
    }
    if (!(hi - lo > 1e-3)) {  // flat channel: any non-empty range
      lo -= 1.0;
      hi += 1.0;
    }
    const auto unit = r.unit(static_cast<std::size_t>(s));
    ok = ok && edf_set_samplefrequency(handle, s, fs) == 0 && edf_set_physical_maximum(handle, s, hi) == 0 &&
         edf_set_physical_minimum(handle, s, lo) == 0 && edf_set_digital_maximum(handle, s, dig_max) == 0 &&
         edf_set_digital_minimum(handle, s, -dig_max - 1) == 0 &&
         edf_set_label(handle, s, s < static_cast<int>(r.labels.size()) ? r.labels[static_cast<std::size_t>(s)].c_str() : "") == 0 &&
         edf_set_physical_dimension(handle, s, unit == volts ? "uV" : std::string(unit).c_str()) == 0;
  }
  if (r.start) {
    const auto& t = *r.start;
    ok = ok && edf_set_startdatetime(handle, t.year, t.month, t.day, t.hour, t.minute, t.second) == 0 &&
         edf_set_subsecond_starttime(handle, static_cast<int>(t.subsecond)) == 0;
  }
  // Whole records: the last one is padded with its final value.
  std::vector<double> record(static_cast<std::size_t>(fs));
  const std::size_t n = r.samples();
  for (std::size_t start = 0; ok && start < n; start += record.size()) {
    for (int s = 0; s < nsig && ok; ++s) {
      const auto& x = r.channels[static_cast<std::size_t>(s)];
      const double scale = scales[static_cast<std::size_t>(s)];
      for (std::size_t i = 0; i < record.size(); ++i) record[i] = x[std::min(start + i, n - 1)] * scale;
      ok = edfwrite_physical_samples(handle, record.data()) == 0;
    }
  }
  for (const auto& e : r.events) {
    const auto onset = static_cast<long long>(std::llround(static_cast<double>(e.sample) / r.fs * 10000.0));
    ok = ok && edfwrite_annotation_utf8(handle, onset, -1, e.text.c_str()) == 0;
  }
  ok = (edfclose_file(handle) == 0) && ok;
  if (!ok) throw std::runtime_error(file.string() + ": EDFlib failed while writing");
  out.commit();
}

Recording read_audio(const std::filesystem::path& file) {
  SF_INFO info{};
  SNDFILE* sf = sf_open(file.c_str(), SFM_READ, &info);
  if (sf == nullptr) throw std::runtime_error(file.string() + ": " + sf_strerror(nullptr));
  if (info.channels < 1 || info.channels > 1024) {
    sf_close(sf);
    throw std::runtime_error(file.string() + ": " + std::to_string(info.channels) + " audio channels (1..1024)");
  }
  // In blocks until the data ends: the header's frame count is a claim (a
  // 42-byte file may announce terabytes), not a size to allocate.
  const auto nch = static_cast<std::size_t>(info.channels);
  Recording r;
  r.fs = info.samplerate;
  r.channels.assign(nch, {});
  std::vector<double> block(4096 * nch);
  sf_count_t total = 0;
  for (sf_count_t got; (got = sf_readf_double(sf, block.data(), 4096)) > 0;) {
    total += got;
    for (std::size_t i = 0; i < static_cast<std::size_t>(got); ++i) {
      for (std::size_t c = 0; c < nch; ++c) r.channels[c].push_back(block[i * nch + c]);
    }
  }
  sf_close(sf);
  if (total != info.frames) throw std::runtime_error(file.string() + ": truncated audio data");
  for (std::size_t c = 0; c < nch; ++c) r.labels.push_back("channel" + std::to_string(c + 1));
  return r;
}

void write_audio(const std::filesystem::path& file, const Recording& r) {
  const std::string ext = lower_extension(file);
  SF_INFO info{};
  info.samplerate = static_cast<int>(std::lround(r.fs));
  info.channels = static_cast<int>(r.channels.size());
  info.format = ext == ".flac" ? (SF_FORMAT_FLAC | SF_FORMAT_PCM_24) : (SF_FORMAT_WAV | SF_FORMAT_DOUBLE);
  if (std::abs(r.fs - info.samplerate) > 1e-9) {
    throw std::runtime_error(file.string() + ": audio files need an integer sampling rate");
  }
  AtomicFile out(file);
  SNDFILE* sf = sf_open(out.temporary_path().c_str(), SFM_WRITE, &info);
  if (sf == nullptr) throw std::runtime_error(file.string() + ": " + sf_strerror(nullptr));
  const std::size_t nch = r.channels.size(), n = r.samples();
  std::vector<double> frames(n * nch);
  for (std::size_t i = 0; i < n; ++i) {
    for (std::size_t c = 0; c < nch; ++c) frames[i * nch + c] = r.channels[c][i];
  }
  const sf_count_t wrote = sf_writef_double(sf, frames.data(), static_cast<sf_count_t>(n));
  if (sf_close(sf) != 0 || wrote != static_cast<sf_count_t>(n)) throw std::runtime_error(file.string() + ": write failed");
  out.commit();
}

constexpr double kTimeStepTolerance = 0.01;  // of the first step (Recording::time_column_fs)

}  // namespace

void infer_rate_from_time_column(const std::filesystem::path& file, Recording& r) {
  const auto it = std::find(r.labels.begin(), r.labels.end(), time_column_label);
  if (it == r.labels.end()) return;
  const auto& time = r.channels.at(static_cast<std::size_t>(it - r.labels.begin()));
  if (time.size() < 2) {
    r.time_column_problem = file.string() + ": the time column has fewer than 2 samples";
    return;
  }
  const double first_step = time[1] - time[0];
  if (!(first_step > 0) || !std::isfinite(first_step)) {
    r.time_column_problem = r.where(file, 1) + ": the time column does not increase (" + format_number(time[0]) +
                            " s, then " + format_number(time[1]) + " s), so it gives no sampling rate";
    return;
  }
  for (std::size_t i = 1; i < time.size(); ++i) {
    const double step = time[i] - time[i - 1];
    if (!(std::abs(step - first_step) <= kTimeStepTolerance * first_step)) {
      r.time_column_problem = r.where(file, i) + ": the time column is not uniform (step " + format_number(step) +
                              " s after " + format_number(time[i - 1]) + " s; the first step is " +
                              format_number(first_step) + " s), so it gives no sampling rate";
      return;
    }
  }
  r.time_column_fs = static_cast<double>(time.size() - 1) / (time.back() - time.front());
}

FileKind file_kind(const std::filesystem::path& file) {
  const std::string ext = lower_extension(file);
  if (ext == ".edf") return FileKind::edf;
  if (ext == ".bdf") return FileKind::bdf;
  if (ext == ".vhdr") return FileKind::brainvision;
  if (ext == ".xdf") return FileKind::xdf;
  for (const char* a : {".wav", ".flac", ".ogg", ".aiff", ".aif", ".au", ".caf"}) {
    if (ext == a) return FileKind::audio;
  }
  return FileKind::text;
}

Recording read_recording(const std::filesystem::path& file, const ReadOptions& options) {
  switch (file_kind(file)) {
    case FileKind::xdf: return read_xdf(file, options.stream);
    case FileKind::edf:
    case FileKind::bdf: return read_edf(file);
    case FileKind::brainvision: return read_brainvision(file);
    case FileKind::audio: return read_audio(file);
    case FileKind::text: break;
  }
  Table t = read_table(file);
  Recording r;
  r.labels = t.labels();
  r.channels = std::move(t.columns);
  r.lines = std::move(t.lines);
  infer_rate_from_time_column(file, r);
  return r;
}

std::string Recording::where(const std::filesystem::path& file, std::size_t sample) const {
  if (sample < lines.size()) return file.string() + ":" + std::to_string(lines[sample]);
  return file.string() + ": sample " + std::to_string(sample);
}

void write_recording(const std::filesystem::path& file, const Recording& r) {
  switch (file_kind(file)) {
    case FileKind::edf: return write_edf(file, r, false);
    case FileKind::bdf: return write_edf(file, r, true);
    case FileKind::brainvision: return write_brainvision(file, r);
    case FileKind::xdf: throw std::runtime_error(file.string() + ": dnfkit reads XDF but does not write it (LabRecorder records dnfkitd's [lsl] outlet)");
    case FileKind::audio: return write_audio(file, r);
    case FileKind::text: break;
  }
  AtomicFile out(file);
  std::vector<const std::vector<double>*> columns;
  for (const auto& c : r.channels) columns.push_back(&c);
  // The recorder's own notes (gaps) as comment lines; events of the
  // experiment are a trigger column's.
  std::vector<Event> notes;
  std::copy_if(r.events.begin(), r.events.end(), std::back_inserter(notes),
               [](const Event& e) { return is_recorder_note(e.text); });
  std::stable_sort(notes.begin(), notes.end(), [](const Event& a, const Event& b) { return a.sample < b.sample; });
  write_table_header(out.stream(), r.labels);
  write_table_rows(out.stream(), columns, notes);
  out.commit();
}

std::vector<std::filesystem::path> files_in(const std::filesystem::path& folder, const std::string& extension) {
  std::vector<std::filesystem::path> files;
  for (const auto& e : std::filesystem::directory_iterator(folder)) {
    if (e.path().extension() == extension) files.push_back(e.path());
  }
  std::sort(files.begin(), files.end());
  return files;
}

}  // namespace dnfkit::io
