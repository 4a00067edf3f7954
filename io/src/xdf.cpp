#include "dnfkit/io/xdf.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <iterator>
#include <limits>
#include <map>
#include <optional>
#include <stdexcept>
#include <vector>

#include "dnfkit/io/live_recorder.hpp"
#include "dnfkit/io/stream_info.hpp"
#include "text_number.hpp"

namespace dnfkit::io {
namespace {

// Bounds-checked little-endian reads; a failure names the byte offset.
class Bytes {
 public:
  Bytes(std::span<const std::uint8_t> bytes, const std::string& name, std::size_t base)
      : bytes_(bytes), name_(name), base_(base) {}
  [[nodiscard]] bool done() const noexcept { return at_ >= bytes_.size(); }
  [[nodiscard]] std::size_t left() const noexcept { return bytes_.size() - at_; }
  [[nodiscard]] std::size_t offset() const noexcept { return base_ + at_; }
  [[noreturn]] void fail(const std::string& why) const {
    throw std::runtime_error(name_ + ": byte " + std::to_string(offset()) + ": " + why);
  }
  std::span<const std::uint8_t> take(std::size_t n) {
    if (n > left()) fail("the file ends inside a chunk (" + std::to_string(n) + " bytes wanted, " + std::to_string(left()) + " left)");
    const auto s = bytes_.subspan(at_, n);
    at_ += n;
    return s;
  }
  std::uint64_t uint(std::size_t n) {
    const auto s = take(n);
    std::uint64_t v = 0;
    for (std::size_t i = 0; i < n; ++i) v |= static_cast<std::uint64_t>(s[i]) << (8 * i);
    return v;
  }
  template <typename T>
  T value() {
    const auto s = take(sizeof(T));
    T v;
    std::memcpy(&v, s.data(), sizeof(T));
    return v;
  }
  // XDF's variable-length integer: one byte saying 1, 4 or 8, then that many.
  std::uint64_t varlen() {
    const auto n = uint(1);
    if (n != 1 && n != 4 && n != 8) fail("a length of " + std::to_string(n) + " bytes (1, 4 or 8)");
    return uint(n);
  }

 private:
  std::span<const std::uint8_t> bytes_;
  const std::string& name_;
  std::size_t base_;
  std::size_t at_ = 0;
};

struct Stream {
  std::string name, type;
  std::uint32_t channels = 0;
  double srate = 0;
  ChannelFormat format = ChannelFormat::float32;
  std::vector<std::string> labels, units;
  std::vector<double> stamps;
  std::vector<std::vector<double>> values;  // [channel][sample]; numeric streams
  std::vector<std::string> strings;         // channel 1 of string streams
  std::vector<std::pair<double, double>> offsets;  // (collection time, offset)
  [[nodiscard]] bool numeric() const noexcept { return format != ChannelFormat::string; }
};

Stream stream_of(std::string_view xml, const Bytes& at) {
  XmlNode root;
  try {
    root = parse_xml(xml);
  } catch (const std::runtime_error& e) {
    at.fail(std::string("a stream header that is not XML: ") + e.what());
  }
  const XmlNode* info = root.name == "info" ? &root : root.child("info");
  if (!info) at.fail("a stream header without <info>");
  Stream s;
  s.name = info->child_text("name");
  s.type = info->child_text("type");
  const auto channels = detail::parse_number<std::uint32_t>(info->child_text("channel_count"));
  if (!channels || *channels == 0 || *channels > kMaxChannels) {
    at.fail("stream '" + s.name + "': channel_count '" + info->child_text("channel_count") + "' (1..65536)");
  }
  s.channels = *channels;
  const auto srate = detail::parse_number<double>(info->child_text("nominal_srate"));
  if (!srate || !std::isfinite(*srate) || *srate < 0) at.fail("stream '" + s.name + "': nominal_srate '" + info->child_text("nominal_srate") + "'");
  s.srate = *srate;
  const auto format = parse_channel_format(info->child_text("channel_format"));
  if (!format) at.fail("stream '" + s.name + "': channel_format '" + info->child_text("channel_format") + "'");
  s.format = *format;
  if (const auto* desc = info->child("desc")) {
    if (const auto* chans = desc->child("channels")) {
      for (const auto& c : chans->children) {
        if (c.name != "channel") continue;
        s.labels.push_back(c.child_text("label"));
        s.units.push_back(c.child_text("unit"));
      }
    }
  }
  if (s.labels.size() != s.channels) {
    s.labels.clear();
    s.units.clear();
    for (std::uint32_t c = 0; c < s.channels; ++c) s.labels.push_back("ch" + std::to_string(c + 1));
    s.units.assign(s.channels, "");
  }
  for (std::uint32_t c = 0; c < s.channels; ++c) {
    if (s.labels[c].empty()) s.labels[c] = "ch" + std::to_string(c + 1);
  }
  if (s.numeric()) s.values.resize(s.channels);
  return s;
}

void read_samples(Stream& s, Bytes& b) {
  const auto n = b.varlen();
  double last = 0;
  if (!s.stamps.empty()) last = s.stamps.back();
  const double step = s.srate > 0 ? 1.0 / s.srate : 0.0;
  for (std::uint64_t k = 0; k < n; ++k) {
    const auto stamp_bytes = b.uint(1);
    double stamp = last + step;
    if (stamp_bytes == 8) {
      stamp = b.value<double>();
    } else if (stamp_bytes != 0) {
      b.fail("a sample's timestamp of " + std::to_string(stamp_bytes) + " bytes (0 or 8)");
    }
    last = stamp;
    s.stamps.push_back(stamp);
    for (std::uint32_t c = 0; c < s.channels; ++c) {
      double v = 0;
      switch (s.format) {
        case ChannelFormat::float32: v = static_cast<double>(b.value<float>()); break;
        case ChannelFormat::double64: v = b.value<double>(); break;
        case ChannelFormat::int8: v = static_cast<double>(b.value<std::int8_t>()); break;
        case ChannelFormat::int16: v = static_cast<double>(b.value<std::int16_t>()); break;
        case ChannelFormat::int32: v = static_cast<double>(b.value<std::int32_t>()); break;
        case ChannelFormat::int64: v = static_cast<double>(b.value<std::int64_t>()); break;
        case ChannelFormat::string: {
          const auto length = b.varlen();
          if (length > b.left()) b.fail("a string of " + std::to_string(length) + " bytes where " + std::to_string(b.left()) + " are left");
          const auto text = b.take(static_cast<std::size_t>(length));
          if (c == 0) s.strings.emplace_back(reinterpret_cast<const char*>(text.data()), text.size());
          continue;
        }
      }
      s.values[c].push_back(v);
    }
  }
}

// The recorder's clock: stamp + offset, the offset a least-squares line
// through the clock offsets over their collection times.
void synchronize(Stream& s) {
  if (s.offsets.empty()) return;
  double mt = 0, mo = 0;
  for (const auto& [t, o] : s.offsets) {
    mt += t;
    mo += o;
  }
  const auto count = static_cast<double>(s.offsets.size());
  mt /= count;
  mo /= count;
  double stt = 0, sto = 0;
  for (const auto& [t, o] : s.offsets) {
    stt += (t - mt) * (t - mt);
    sto += (t - mt) * (o - mo);
  }
  const double slope = stt > 0 ? sto / stt : 0.0;
  for (auto& t : s.stamps) t += mo + slope * (t - mt);
}

// A segment of samples whose stamps follow the rate: first index, count.
struct Segment {
  std::size_t first = 0, count = 0;
};

// A new segment where a step is over 0.1 s or 20 samples, forwards or
// back: lost samples, or the outlet restarted. (Chunked stamps step by
// about 1/fs: liblsl dates a chunk's samples back from its last.)
std::vector<Segment> segments_of(const std::vector<double>& t, double fs) {
  const double limit = std::max(0.1, 20.0 / fs);
  std::vector<Segment> out;
  for (std::size_t i = 0; i < t.size(); ++i) {
    const double step = i > 0 ? t[i] - t[i - 1] : 0.0;
    if (out.empty() || !(std::abs(step) <= limit)) {
      out.push_back({i, 1});
    } else {
      ++out.back().count;
    }
  }
  return out;
}

// Each segment's stamps on its least-squares line over the sample index.
void dejitter(std::vector<double>& t, const std::vector<Segment>& segments) {
  for (const auto& seg : segments) {
    if (seg.count < 2) continue;
    const double n = static_cast<double>(seg.count);
    const double mk = (n - 1) / 2;
    double mt = 0;
    for (std::size_t k = 0; k < seg.count; ++k) mt += t[seg.first + k];
    mt /= n;
    double skk = 0, skt = 0;
    for (std::size_t k = 0; k < seg.count; ++k) {
      const double dk = static_cast<double>(k) - mk;
      skk += dk * dk;
      skt += dk * (t[seg.first + k] - mt);
    }
    const double slope = skt / skk;
    for (std::size_t k = 0; k < seg.count; ++k) t[seg.first + k] = mt + slope * (static_cast<double>(k) - mk);
  }
}

// Gaps longer than this are filled only this far (and restart the chain):
// the rows of an hour's break would not fit in memory.
constexpr double kLongestFilledGap = 60.0;
// ... and at most this many rows, whatever the rate (60 s at 4 kHz).
constexpr double kMostFilledRows = 262144;
// dnfkitd's default [source] bridge_seconds: shorter gaps are bridged.
constexpr double kBridgedGap = 0.5;

}  // namespace

Recording parse_xdf(std::span<const std::uint8_t> bytes, const std::string& name, const std::string& wanted) {
  Bytes file(bytes, name, 0);
  const auto magic = file.take(std::min<std::size_t>(4, bytes.size()));
  if (magic.size() < 4 || std::memcmp(magic.data(), "XDF:", 4) != 0) file.fail("not an XDF file (no 'XDF:' at its start)");
  std::map<std::uint32_t, Stream> streams;
  std::vector<std::uint32_t> order;
  while (!file.done()) {
    const auto length_bytes = file.uint(1);
    if (length_bytes != 1 && length_bytes != 4 && length_bytes != 8) {
      file.fail("a chunk length of " + std::to_string(length_bytes) + " bytes (1, 4 or 8)");
    }
    const auto length = file.uint(length_bytes);
    if (length < 2 || length > file.left()) file.fail("a chunk of " + std::to_string(length) + " bytes where " + std::to_string(file.left()) + " are left");
    const std::size_t start = file.offset();
    Bytes chunk(file.take(static_cast<std::size_t>(length)), name, start);
    const auto tag = chunk.uint(2);
    const auto stream_at = [&]() -> Stream& {
      const auto id = static_cast<std::uint32_t>(chunk.uint(4));
      const auto it = streams.find(id);
      if (it == streams.end()) chunk.fail("a chunk of stream " + std::to_string(id) + " before its header");
      return it->second;
    };
    switch (tag) {
      case 2: {  // StreamHeader
        const auto id = static_cast<std::uint32_t>(chunk.uint(4));
        const auto xml = chunk.take(chunk.left());
        if (streams.contains(id)) chunk.fail("a second header of stream " + std::to_string(id));
        streams.emplace(id, stream_of({reinterpret_cast<const char*>(xml.data()), xml.size()}, chunk));
        order.push_back(id);
        break;
      }
      case 3: read_samples(stream_at(), chunk); break;  // Samples
      case 4: {  // ClockOffset
        auto& s = stream_at();
        const double collected = chunk.value<double>();
        const double offset = chunk.value<double>();
        if (std::isfinite(collected) && std::isfinite(offset)) s.offsets.emplace_back(collected, offset);
        break;
      }
      default: break;  // FileHeader, Boundary, StreamFooter and tags to come
    }
  }
  // The stream to clean.
  const Stream* chosen = nullptr;
  std::string listed;
  for (const auto id : order) {
    const auto& s = streams.at(id);
    listed += (listed.empty() ? "" : ", ") + ("'" + s.name + "' (" + (s.type.empty() ? "no type" : s.type) + ")");
  }
  for (int pass = 0; pass < 3 && !chosen; ++pass) {
    for (const auto id : order) {
      const auto& s = streams.at(id);
      const bool fits = pass == 0 ? !wanted.empty() && s.name == wanted
                        : pass == 1 ? wanted.empty() && s.type == "EEG" && s.numeric() && s.srate > 0
                                    : wanted.empty() && s.numeric() && s.srate > 0;
      if (fits) {
        chosen = &s;
        break;
      }
    }
  }
  if (!chosen) {
    throw std::runtime_error(name + ": " + (wanted.empty() ? std::string("no regular numeric stream")
                                                           : "no stream named '" + wanted + "'") +
                             " (the file has " + (listed.empty() ? std::string("none") : listed) + ")");
  }
  if (!chosen->numeric() || chosen->srate <= 0) {
    throw std::runtime_error(name + ": stream '" + chosen->name + "' is " + (chosen->numeric() ? "irregular" : "of strings") +
                             ": only a regular numeric stream is cleaned");
  }
  for (auto& [id, s] : streams) synchronize(s);
  const auto& s = *chosen;
  // A stamp that is not a number takes the one before's plus 1/fs.
  auto stamps = s.stamps;
  for (std::size_t i = 0; i < stamps.size(); ++i) {
    if (!std::isfinite(stamps[i])) stamps[i] = i > 0 ? stamps[i - 1] + 1.0 / s.srate : 0.0;
  }
  const auto segments = segments_of(stamps, s.srate);
  dejitter(stamps, segments);

  Recording r;
  r.fs = s.srate;
  r.labels = s.labels;
  std::vector<double> scale(s.channels, 1.0);
  for (std::uint32_t c = 0; c < s.channels; ++c) {
    // LSL's spelling of the units (microvolts, ...), as the LSL inlet reads them.
    const double per = lsl_unit_to_volts(s.units[c]);
    scale[c] = per > 0 ? per : 1.0;
    r.units.push_back(per > 0 ? std::string(volts) : s.units[c]);
  }
  r.channels.assign(s.channels, {});
  std::vector<double> row_times;
  for (std::size_t g = 0; g < segments.size(); ++g) {
    const auto& seg = segments[g];
    if (g > 0) {
      // The instants missing between the segments (none when the stamps went back).
      const double missing = std::round((stamps[seg.first] - row_times.back()) * s.srate) - 1;
      if (missing > 0) {
        const auto filled = static_cast<std::size_t>(std::min({missing, kLongestFilledGap * s.srate, kMostFilledRows}));
        r.events.push_back({row_times.size(), gap_annotation(filled, "xdf", missing <= kBridgedGap * s.srate)});
        const double last = row_times.back();
        for (std::size_t k = 0; k < filled; ++k) {
          row_times.push_back(last + static_cast<double>(k + 1) / s.srate);
          for (auto& c : r.channels) c.push_back(std::numeric_limits<double>::quiet_NaN());
        }
      }
    }
    for (std::size_t k = 0; k < seg.count; ++k) {
      row_times.push_back(stamps[seg.first + k]);
      for (std::uint32_t c = 0; c < s.channels; ++c) {
        const auto& column = s.values[c];
        const std::size_t i = seg.first + k;
        r.channels[c].push_back(i < column.size() ? column[i] * scale[c] : std::numeric_limits<double>::quiet_NaN());
      }
    }
  }
  // Markers: every other stream of strings, or numeric at rate 0.
  if (!row_times.empty()) {
    const double half = 0.5 / s.srate;
    for (const auto id : order) {
      const auto& m = streams.at(id);
      if (&m == chosen || (m.numeric() && m.srate > 0)) continue;
      for (std::size_t k = 0; k < m.stamps.size(); ++k) {
        const double t = m.stamps[k];
        if (!(t >= row_times.front() - half && t <= row_times.back() + half)) continue;
        const auto it = std::lower_bound(row_times.begin(), row_times.end(), t);
        auto row = static_cast<std::size_t>(it - row_times.begin());
        if (row == row_times.size() || (row > 0 && t - row_times[row - 1] < row_times[row] - t)) --row;
        std::string text;
        if (m.numeric()) {
          char v[40];
          std::snprintf(v, sizeof v, "%.17g", k < m.values[0].size() ? m.values[0][k] : 0.0);
          text = v;
        } else {
          text = k < m.strings.size() ? m.strings[k] : std::string();
        }
        r.events.push_back({row, std::move(text)});
      }
    }
    std::stable_sort(r.events.begin(), r.events.end(), [](const Event& a, const Event& b) { return a.sample < b.sample; });
  }
  return r;
}

Recording read_xdf(const std::filesystem::path& file, const std::string& stream) {
  std::ifstream in(file, std::ios::binary);
  if (!in) throw std::runtime_error(file.string() + ": cannot read the file");
  const std::vector<char> bytes{std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
  return parse_xdf({reinterpret_cast<const std::uint8_t*>(bytes.data()), bytes.size()}, file.string(), stream);
}

}  // namespace dnfkit::io
