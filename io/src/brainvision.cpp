#include "dnfkit/io/brainvision.hpp"

#include <algorithm>
#include <bit>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <iterator>
#include <map>
#include <optional>
#include <stdexcept>
#include <vector>

#include "dnfkit/io/atomic_file.hpp"
#include "text_number.hpp"

namespace dnfkit::io {
namespace {

// One "key=value" of a section, with its line for messages.
struct Entry {
  std::string value;
  std::size_t line = 0;
};
using Section = std::map<std::string, Entry, std::less<>>;

// Printable ASCII of a value for a message (the files may be Latin-1).
std::string shown(std::string_view s) {
  std::string out;
  for (const char c : s.substr(0, 80)) out += c >= 32 && c < 127 ? c : '?';
  return out;
}

// An INI file's sections; the free text after [Comment] is not parsed.
// `first_line` must start the file (the format's identification).
std::map<std::string, Section, std::less<>> parse_ini(std::string_view text, const std::string& name,
                                                      std::initializer_list<std::string_view> first_lines) {
  std::map<std::string, Section, std::less<>> sections;
  Section* current = nullptr;
  std::size_t line_number = 0;
  bool identified = false;
  while (!text.empty()) {
    const auto end = text.find('\n');
    auto line = detail::trim_blanks(text.substr(0, end));
    text = end == std::string_view::npos ? std::string_view() : text.substr(end + 1);
    ++line_number;
    if (line_number == 1) {
      if (line.starts_with("\xef\xbb\xbf")) line.remove_prefix(3);  // a UTF-8 byte order mark
      identified = std::any_of(first_lines.begin(), first_lines.end(), [&](std::string_view f) { return line.starts_with(f); });
      if (!identified) {
        throw std::runtime_error(name + ":1: not a BrainVision file (it starts '" + shown(line) + "', expected '" +
                                 std::string(*first_lines.begin()) + " ...')");
      }
      continue;
    }
    if (line.empty() || line.front() == ';') continue;
    if (line.front() == '[') {
      const auto close = line.find(']');
      if (close == std::string_view::npos) {
        throw std::runtime_error(name + ":" + std::to_string(line_number) + ": '" + shown(line) + "': a section without ']'");
      }
      const auto section = std::string(line.substr(1, close - 1));
      if (section == "Comment") break;
      current = &sections[section];
      continue;
    }
    const auto equals = line.find('=');
    if (!current || equals == std::string_view::npos) continue;  // free text outside the keys: ignored as MNE does
    (*current)[std::string(detail::trim_blanks(line.substr(0, equals)))] = {std::string(detail::trim_blanks(line.substr(equals + 1))), line_number};
  }
  return sections;
}

[[noreturn]] void fail(const std::string& name, const Entry& e, std::string_view key, const std::string& problem) {
  throw std::runtime_error(name + ":" + std::to_string(e.line) + ": " + std::string(key) + " = '" + shown(e.value) +
                           "': " + problem);
}

const Entry& required(const Section& s, std::string_view section, std::string_view key, const std::string& name) {
  const auto it = s.find(key);
  if (it == s.end()) throw std::runtime_error(name + ": [" + std::string(section) + "] " + std::string(key) + ": missing");
  return it->second;
}

// "a,b,,c" with "\1" standing for a comma inside a field.
std::vector<std::string> fields(std::string_view text) {
  std::vector<std::string> out(1);
  for (std::size_t i = 0; i < text.size(); ++i) {
    if (text[i] == ',') {
      out.emplace_back();
    } else if (text[i] == '\\' && i + 1 < text.size() && text[i + 1] == '1') {
      out.back() += ',';
      ++i;
    } else {
      out.back() += text[i];
    }
  }
  for (auto& f : out) f = std::string(detail::trim_blanks(f));
  return out;
}

// The unit BrainVision files give a count (a trigger, a digital input):
// an empty one would be read as the default, uV.
constexpr std::string_view dimensionless = "counts";

// Volts per unit for the voltages; none for any other unit.
std::optional<double> volts_of(std::string_view unit) {
  if (unit == "\xb5V" || unit == "\xc2\xb5V" || unit == "uV" || unit.empty()) return 1e-6;  // the default unit is uV
  if (unit == "mV") return 1e-3;
  if (unit == "nV") return 1e-9;
  if (unit == "V") return 1.0;
  return std::nullopt;
}

enum class Format { int16, int32, float32 };

std::size_t bytes_of(Format f) { return f == Format::int16 ? 2 : 4; }

double sample_at(const std::uint8_t* p, Format f) {
  switch (f) {
    case Format::int16: {
      std::uint16_t u = 0;
      std::memcpy(&u, p, 2);
      return static_cast<double>(std::bit_cast<std::int16_t>(u));
    }
    case Format::int32: {
      std::uint32_t u = 0;
      std::memcpy(&u, p, 4);
      return static_cast<double>(std::bit_cast<std::int32_t>(u));
    }
    case Format::float32: {
      float v = 0;
      std::memcpy(&v, p, 4);
      return static_cast<double>(v);
    }
  }
  return 0;
}

// "20240305102030123456": year, month, day, hours, minutes, seconds, microseconds.
std::optional<StartTime> start_of(std::string_view date) {
  if (date.size() < 14 || !std::all_of(date.begin(), date.end(), [](char c) { return c >= '0' && c <= '9'; })) {
    return std::nullopt;
  }
  const auto part = [&](std::size_t at, std::size_t n) { return *detail::parse_number<int>(date.substr(at, n)); };
  StartTime t{part(0, 4), part(4, 2), part(6, 2), part(8, 2), part(10, 2), part(12, 2), 0};
  if (date.size() >= 20) t.subsecond = static_cast<long long>(part(14, 6)) * 10;  // us in 100 ns
  if (t.year < 1985 || t.year > 2084 || t.month < 1 || t.month > 12 || t.day < 1 || t.day > 31 || t.hour > 23 ||
      t.minute > 59 || t.second > 59) {
    return std::nullopt;  // outside what EDF can keep: no start
  }
  return t;
}

std::string read_file(const std::filesystem::path& file, const std::string& what) {
  std::ifstream in(file, std::ios::binary);
  if (!in) throw std::runtime_error(what + ": cannot read " + file.string());
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

}  // namespace

Recording parse_brainvision(std::string_view header, std::string_view markers, std::span<const std::uint8_t> data,
                            const std::string& name) {
  const auto ini = parse_ini(header, name, {"Brain Vision Data Exchange Header File", "BrainVision Data Exchange Header File"});
  const auto section = [&](std::string_view s) -> const Section& {
    const auto it = ini.find(s);
    if (it == ini.end()) throw std::runtime_error(name + ": no [" + std::string(s) + "] section");
    return it->second;
  };
  const auto& common = section("Common Infos");
  if (const auto it = common.find("DataFormat"); it != common.end() && it->second.value != "BINARY") {
    fail(name, it->second, "DataFormat", "only BINARY data is read (export the recording as binary)");
  }
  bool vectorized = false;
  if (const auto it = common.find("DataOrientation"); it != common.end()) {
    if (it->second.value == "VECTORIZED") {
      vectorized = true;
    } else if (it->second.value != "MULTIPLEXED") {
      fail(name, it->second, "DataOrientation", "expected MULTIPLEXED or VECTORIZED");
    }
  }
  const auto& channels_entry = required(common, "Common Infos", "NumberOfChannels", name);
  const auto channel_count = detail::parse_number<std::size_t>(channels_entry.value);
  if (!channel_count || *channel_count == 0 || *channel_count > 65536) {
    fail(name, channels_entry, "NumberOfChannels", "expected a whole number 1..65536");
  }
  const auto& interval_entry = required(common, "Common Infos", "SamplingInterval", name);
  const auto interval = detail::parse_number<double>(interval_entry.value);
  if (!interval || !(*interval > 0) || !std::isfinite(*interval)) {
    fail(name, interval_entry, "SamplingInterval", "expected the sampling interval in microseconds, above 0");
  }
  Format format = Format::int16;
  if (const auto it = ini.find("Binary Infos"); it != ini.end()) {
    if (const auto f = it->second.find("BinaryFormat"); f != it->second.end()) {
      if (f->second.value == "INT_16") {
        format = Format::int16;
      } else if (f->second.value == "INT_32") {
        format = Format::int32;
      } else if (f->second.value == "IEEE_FLOAT_32") {
        format = Format::float32;
      } else {
        fail(name, f->second, "BinaryFormat", "expected INT_16, INT_32 or IEEE_FLOAT_32");
      }
    }
    if (const auto b = it->second.find("UseBigEndianOrder"); b != it->second.end() && b->second.value == "YES") {
      fail(name, b->second, "UseBigEndianOrder", "big-endian data is not read");
    }
  }
  Recording r;
  r.fs = 1e6 / *interval;
  const auto& infos = section("Channel Infos");
  std::vector<double> scale(*channel_count);
  for (std::size_t c = 0; c < *channel_count; ++c) {
    const std::string key = "Ch" + std::to_string(c + 1);
    const auto& entry = required(infos, "Channel Infos", key, name);
    const auto f = fields(entry.value);
    if (f[0].empty()) fail(name, entry, key, "the channel has no name");
    double resolution = 1.0;
    if (f.size() > 2 && !f[2].empty()) {
      const auto res = detail::parse_number<double>(f[2]);
      if (!res || !std::isfinite(*res) || *res == 0) fail(name, entry, key, "its resolution '" + shown(f[2]) + "' is not a number");
      resolution = *res;
    }
    const std::string unit = f.size() > 3 ? f[3] : "";
    const auto per_unit = volts_of(unit);
    scale[c] = resolution * per_unit.value_or(1.0);
    r.labels.push_back(f[0]);
    r.units.push_back(per_unit ? std::string(volts) : unit == dimensionless ? std::string() : unit);
  }
  const std::size_t frame = bytes_of(format) * *channel_count;
  if (data.size() % frame != 0) {
    throw std::runtime_error(name + ": the data file holds " + std::to_string(data.size()) + " bytes, not a whole number of " +
                             std::to_string(frame) + "-byte samples (" + std::to_string(*channel_count) + " channels of " +
                             std::to_string(bytes_of(format)) + " bytes): cut short?");
  }
  const std::size_t n = data.size() / frame;
  r.channels.assign(*channel_count, std::vector<double>(n));
  for (std::size_t c = 0; c < *channel_count; ++c) {
    auto& x = r.channels[c];
    for (std::size_t i = 0; i < n; ++i) {
      const std::size_t at = vectorized ? (c * n + i) * bytes_of(format) : i * frame + c * bytes_of(format);
      x[i] = sample_at(data.data() + at, format) * scale[c];
    }
  }
  if (markers.empty()) return r;
  const std::string marker_name = name + " (markers)";
  const auto marks = parse_ini(markers, marker_name, {"Brain Vision Data Exchange Marker File", "BrainVision Data Exchange Marker File"});
  const auto it = marks.find("Marker Infos");
  if (it == marks.end()) return r;
  // Mk1, Mk2, ... in their order.
  std::vector<std::pair<std::size_t, const Entry*>> ordered;
  for (const auto& [key, entry] : it->second) {
    const auto k = key.starts_with("Mk") ? detail::parse_number<std::size_t>(std::string_view(key).substr(2)) : std::nullopt;
    if (k) ordered.emplace_back(*k, &entry);
  }
  std::sort(ordered.begin(), ordered.end(), [](const auto& a, const auto& b) { return a.first < b.first; });
  for (const auto& [k, entry] : ordered) {
    const auto f = fields(entry->value);
    const auto position = f.size() > 2 ? detail::parse_number<std::size_t>(f[2]) : std::nullopt;
    if (!position || *position == 0) fail(marker_name, *entry, "Mk" + std::to_string(k), "expected TYPE,DESCRIPTION,POSITION,...");
    if (f[0] == "New Segment") {
      if (f.size() > 5 && !r.start) r.start = start_of(f[5]);
      continue;  // where the recording (re)starts, not an event
    }
    r.events.push_back({*position - 1, f[0] + "/" + f[1]});
  }
  return r;
}

namespace {

BrainVisionFiles files_named_in(std::string_view header, const std::filesystem::path& header_file) {
  const auto name = header_file.string();
  const auto ini = parse_ini(header, name, {"Brain Vision Data Exchange Header File", "BrainVision Data Exchange Header File"});
  const auto common = ini.find("Common Infos");
  if (common == ini.end()) throw std::runtime_error(name + ": no [Common Infos] section");
  const auto& data_entry = required(common->second, "Common Infos", "DataFile", name);
  const auto folder = header_file.parent_path();
  BrainVisionFiles files{folder / data_entry.value, {}};
  if (!std::filesystem::exists(files.data)) fail(name, data_entry, "DataFile", "no such file beside the header: " + files.data.string());
  if (const auto m = common->second.find("MarkerFile"); m != common->second.end() && !m->second.value.empty()) {
    files.markers = folder / m->second.value;
    if (!std::filesystem::exists(files.markers)) {
      fail(name, m->second, "MarkerFile", "no such file beside the header: " + files.markers.string());
    }
  }
  return files;
}

}  // namespace

BrainVisionFiles brainvision_files(const std::filesystem::path& header_file) {
  return files_named_in(read_file(header_file, header_file.string()), header_file);
}

Recording read_brainvision(const std::filesystem::path& header_file) {
  const auto name = header_file.string();
  const auto header = read_file(header_file, name);
  const auto files = files_named_in(header, header_file);
  const auto data = read_file(files.data, name);
  const auto markers = files.markers.empty() ? std::string() : read_file(files.markers, name);
  return parse_brainvision(header, markers, {reinterpret_cast<const std::uint8_t*>(data.data()), data.size()}, name);
}

namespace {

// A field of a marker or channel line: commas as "\1".
std::string escaped(std::string_view text) {
  std::string out;
  for (const char c : text) {
    if (c == ',') {
      out += "\\1";
    } else if (c != '\n' && c != '\r') {
      out += c;
    }
  }
  return out;
}

}  // namespace

void write_brainvision(const std::filesystem::path& header_file, const Recording& r) {
  if (!(r.fs > 0)) throw std::runtime_error(header_file.string() + ": BrainVision needs the sampling rate");
  auto data_file = header_file, marker_file = header_file;
  data_file.replace_extension(".eeg");
  marker_file.replace_extension(".vmrk");
  const std::size_t n = r.samples();
  {
    AtomicFile out(data_file);
    std::vector<char> row(4 * r.channels.size());
    std::vector<double> scale;  // volts in uV, any other unit as it is
    for (std::size_t c = 0; c < r.channels.size(); ++c) scale.push_back(r.unit(c) == volts ? 1e6 : 1.0);
    for (std::size_t i = 0; i < n; ++i) {
      for (std::size_t c = 0; c < r.channels.size(); ++c) {
        const auto v = static_cast<float>(r.channels[c][i] * scale[c]);
        std::memcpy(row.data() + 4 * c, &v, 4);
      }
      out.stream().write(row.data(), static_cast<std::streamsize>(row.size()));
    }
    out.commit();
  }
  {
    AtomicFile out(marker_file);
    auto& m = out.stream();
    m << "Brain Vision Data Exchange Marker File, Version 1.0\n; written by dnfkit\n\n[Common Infos]\nCodepage=UTF-8\nDataFile="
      << data_file.filename().string() << "\n\n[Marker Infos]\n; Mk<n>=<type>,<description>,<position>,<size>,<channel>[,<date>]\n";
    std::size_t k = 1;
    m << "Mk" << k++ << "=New Segment,,1,1,0";
    if (r.start) {
      char date[64];
      std::snprintf(date, sizeof date, "%04d%02d%02d%02d%02d%02d%06lld", r.start->year, r.start->month, r.start->day,
                    r.start->hour, r.start->minute, r.start->second, r.start->subsecond / 10);
      m << "," << date;
    }
    m << "\n";
    for (const auto& e : r.events) {
      // "Stimulus/S  1" read from BrainVision goes back as that Stimulus; any other text as a Comment.
      std::string type = "Comment", description = e.text;
      for (const std::string_view t : {"Stimulus", "Response", "Comment", "Bad Interval", "Voltage", "Impedance", "Time 0"}) {
        if (e.text.size() > t.size() && e.text.starts_with(t) && e.text[t.size()] == '/') {
          type = std::string(t);
          description = e.text.substr(t.size() + 1);
        }
      }
      m << "Mk" << k++ << "=" << type << "," << escaped(description) << "," << e.sample + 1 << ",1,0\n";
    }
    out.commit();
  }
  AtomicFile out(header_file);
  auto& h = out.stream();
  char interval[40];
  std::snprintf(interval, sizeof interval, "%.17g", 1e6 / r.fs);
  h << "Brain Vision Data Exchange Header File Version 1.0\n; written by dnfkit\n\n[Common Infos]\nCodepage=UTF-8\nDataFile="
    << data_file.filename().string() << "\nMarkerFile=" << marker_file.filename().string()
    << "\nDataFormat=BINARY\nDataOrientation=MULTIPLEXED\nNumberOfChannels=" << r.channels.size()
    << "\n; in microseconds\nSamplingInterval=" << interval << "\n\n[Binary Infos]\nBinaryFormat=IEEE_FLOAT_32\n\n[Channel Infos]\n"
    << "; Ch<n>=<name>,<reference>,<resolution>,<unit>\n";
  for (std::size_t c = 0; c < r.channels.size(); ++c) {
    // A count (a trigger) has no unit, which BrainVision reads as uV: "counts".
    const auto unit = r.unit(c) == volts ? std::string("\xc2\xb5V") : r.unit(c).empty() ? std::string(dimensionless) : std::string(r.unit(c));
    h << "Ch" << c + 1 << "=" << escaped(c < r.labels.size() ? r.labels[c] : "ch" + std::to_string(c + 1)) << ",,1,"
      << escaped(unit) << "\n";
  }
  out.commit();
}

}  // namespace dnfkit::io
