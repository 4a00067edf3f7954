#include "dnfkit/lsl/protocol.hpp"

#include <algorithm>
#include <bit>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <limits>
#include <stdexcept>

namespace dnfkit::lsl {

double local_clock() noexcept { return to_local_clock(std::chrono::steady_clock::now()); }

double to_local_clock(std::chrono::steady_clock::time_point t) noexcept {
  return std::chrono::duration<double>(t.time_since_epoch()).count();
}

std::chrono::steady_clock::time_point from_local_clock(double seconds) noexcept {
  return std::chrono::steady_clock::time_point(
      std::chrono::duration_cast<std::chrono::steady_clock::duration>(std::chrono::duration<double>(seconds)));
}

namespace {

bool is_blank(char c) noexcept { return c == ' ' || c == '\t' || c == '\r' || c == '\n'; }

std::string_view trim(std::string_view s) noexcept {
  while (!s.empty() && is_blank(s.front())) s.remove_prefix(1);
  while (!s.empty() && is_blank(s.back())) s.remove_suffix(1);
  return s;
}

// Splits off the first line (without its LF and CR); nullopt without a LF.
std::optional<std::string_view> take_line(std::string_view& s) noexcept {
  const auto lf = s.find('\n');
  if (lf == std::string_view::npos) return std::nullopt;
  auto line = s.substr(0, lf);
  if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
  s.remove_prefix(lf + 1);
  return line;
}

std::string lower(std::string_view s) {
  std::string out(s);
  for (auto& c : out) {
    if (c >= 'A' && c <= 'Z') c = static_cast<char>(c - 'A' + 'a');
  }
  return out;
}

std::string printable(std::string_view s, std::size_t limit = 40) {
  std::string out;
  for (const char c : s.substr(0, limit)) {
    const auto u = static_cast<unsigned char>(c);
    out += (u >= 0x20 && u < 0x7f) ? c : '?';
  }
  if (s.size() > limit) out += "...";
  return out;
}

template <class Int>
std::optional<Int> parse_integer(std::string_view s) noexcept {
  s = trim(s);
  Int value{};
  const auto [p, ec] = std::from_chars(s.data(), s.data() + s.size(), value);
  if (s.empty() || ec != std::errc() || p != s.data() + s.size()) return std::nullopt;
  return value;
}

std::optional<double> parse_finite(std::string_view s) noexcept {
  s = trim(s);
  double value = 0;
  const auto [p, ec] = std::from_chars(s.data(), s.data() + s.size(), value);
  if (s.empty() || ec != std::errc() || p != s.data() + s.size() || !std::isfinite(value)) return std::nullopt;
  return value;
}

// A token of printable ASCII without blanks, as query and wave ids are.
bool is_token(std::string_view s, std::size_t longest) noexcept {
  return !s.empty() && s.size() <= longest &&
         std::all_of(s.begin(), s.end(), [](char c) { return c > 0x20 && c < 0x7f; });
}

std::string format17(double value) {
  char text[40];
  std::snprintf(text, sizeof text, "%.17g", value);
  return text;
}

}  // namespace

// UDP ----------------------------------------------------------------------------

DatagramKind datagram_kind(std::string_view datagram) noexcept {
  const auto lf = datagram.find('\n');
  const auto first = trim(datagram.substr(0, lf));
  if (first == "LSL:shortinfo") return DatagramKind::shortinfo;
  if (first == "LSL:timedata") return DatagramKind::timedata;
  return DatagramKind::unknown;
}

ShortinfoQuery parse_shortinfo_query(std::string_view datagram) {
  if (datagram.size() > kMaxDatagram) throw std::runtime_error("query datagram too long");
  auto rest = datagram;
  const auto first = take_line(rest);
  if (!first || trim(*first) != "LSL:shortinfo") throw std::runtime_error("not an LSL:shortinfo datagram");
  const auto query = take_line(rest);
  if (!query) throw std::runtime_error("shortinfo query: no query line");
  // The last line may lack its line end.
  auto last = rest;
  if (const auto line = take_line(rest)) last = *line;
  last = trim(last);
  const auto space = last.find_first_of(" \t");
  if (space == std::string_view::npos) throw std::runtime_error("shortinfo query: expected '<return-port> <query-id>'");
  const auto port = parse_integer<std::uint32_t>(last.substr(0, space));
  const auto id = trim(last.substr(space + 1));
  if (!port || *port == 0 || *port > 65535) {
    throw std::runtime_error("shortinfo query: bad return port '" + printable(last.substr(0, space)) + "'");
  }
  if (!is_token(id, 64)) throw std::runtime_error("shortinfo query: bad query id '" + printable(id) + "'");
  return {std::string(trim(*query)), static_cast<std::uint16_t>(*port), std::string(id)};
}

std::string shortinfo_query_datagram(std::string_view query, std::uint16_t return_port, std::string_view query_id) {
  std::string out = "LSL:shortinfo\r\n";
  out += query;
  out += "\r\n";
  out += std::to_string(return_port);
  out += ' ';
  out += query_id;
  out += "\r\n";
  return out;
}

std::string shortinfo_reply(std::string_view query_id, std::string_view shortinfo_xml) {
  std::string out(query_id);
  out += "\r\n";
  out += shortinfo_xml;
  return out;
}

std::optional<std::string_view> shortinfo_reply_body(std::string_view datagram, std::string_view query_id) noexcept {
  const auto lf = datagram.find('\n');
  if (lf == std::string_view::npos) return std::nullopt;
  auto first = datagram.substr(0, lf);
  while (!first.empty() && is_blank(first.back())) first.remove_suffix(1);
  if (first != query_id) return std::nullopt;
  return datagram.substr(lf + 1);
}

TimeProbe parse_time_probe(std::string_view datagram) {
  auto rest = datagram;
  const auto first = take_line(rest);
  if (!first || trim(*first) != "LSL:timedata") throw std::runtime_error("not an LSL:timedata datagram");
  auto line = rest;
  if (const auto l = take_line(rest)) line = *l;
  line = trim(line);
  const auto space = line.find_first_of(" \t");
  if (space == std::string_view::npos) throw std::runtime_error("time probe: expected '<wave-id> <t0>'");
  const auto id = line.substr(0, space);
  const auto t0 = trim(line.substr(space + 1));
  if (id.size() > 20 || !parse_integer<std::uint64_t>(id)) throw std::runtime_error("time probe: bad wave id '" + printable(id) + "'");
  if (t0.size() > 64 || !parse_finite(t0)) throw std::runtime_error("time probe: bad t0 '" + printable(t0) + "'");
  return {std::string(id), std::string(t0)};
}

std::string time_probe_reply(const TimeProbe& probe, double t1, double t2) {
  return " " + probe.wave_id + " " + probe.t0 + " " + format17(t1) + " " + format17(t2);
}

std::string time_probe_datagram(std::uint64_t wave_id, double t0) {
  return "LSL:timedata\r\n" + std::to_string(wave_id) + " " + format17(t0) + "\r\n";
}

TimeReply parse_time_reply(std::string_view datagram) {
  if (datagram.size() > 512) throw std::runtime_error("time reply too long");
  std::string_view fields[4];
  auto rest = trim(datagram);
  for (int i = 0; i < 4; ++i) {
    const auto end = rest.find_first_of(" \t\r\n");
    fields[i] = rest.substr(0, end);
    rest = end == std::string_view::npos ? std::string_view() : trim(rest.substr(end));
    if (fields[i].empty()) throw std::runtime_error("time reply: expected four numbers");
  }
  if (!rest.empty()) throw std::runtime_error("time reply: more than four numbers");
  const auto id = parse_integer<std::uint64_t>(fields[0]);
  const auto t0 = parse_finite(fields[1]), t1 = parse_finite(fields[2]), t2 = parse_finite(fields[3]);
  if (!id || !t0 || !t1 || !t2) throw std::runtime_error("time reply: '" + printable(datagram) + "' is malformed");
  return {*id, *t0, *t1, *t2};
}

// TCP ----------------------------------------------------------------------------

namespace {

RequestKind kind_of(std::string_view first_line) noexcept {
  const auto line = trim(first_line);
  if (line == "LSL:fullinfo") return RequestKind::fullinfo;
  if (line == "LSL:shortinfo") return RequestKind::shortinfo;
  if (line == "LSL:streamfeed") return RequestKind::streamfeed_100;
  if (line.starts_with("LSL:streamfeed/")) return RequestKind::streamfeed;
  return RequestKind::unknown;
}

}  // namespace

RequestScan scan_request(std::string_view received) {
  RequestScan scan;
  auto rest = received;
  const auto first = take_line(rest);
  const auto too_long = [&] {
    if (received.size() > kMaxRequestBytes) {
      throw std::runtime_error("request longer than " + std::to_string(kMaxRequestBytes) + " bytes");
    }
  };
  if (!first) {
    too_long();
    return scan;
  }
  scan.kind = kind_of(*first);
  const auto done = [&] {
    scan.complete = true;
    scan.size = received.size() - rest.size();
    if (scan.size > kMaxRequestBytes) {
      throw std::runtime_error("request longer than " + std::to_string(kMaxRequestBytes) + " bytes");
    }
    return scan;
  };
  switch (scan.kind) {
    case RequestKind::fullinfo:
    case RequestKind::unknown: return done();
    case RequestKind::shortinfo:
    case RequestKind::streamfeed_100:
      if (take_line(rest)) return done();
      break;
    case RequestKind::streamfeed:
      while (const auto line = take_line(rest)) {
        if (trim(*line).empty()) return done();
      }
      break;
  }
  too_long();
  return scan;
}

FeedRequest parse_feed_request(std::string_view request) {
  FeedRequest r;
  auto rest = request;
  auto first = take_line(rest);
  if (!first) first = std::exchange(rest, std::string_view());
  const auto line = trim(*first);
  if (!line.starts_with("LSL:streamfeed/")) throw std::runtime_error("feed request: '" + printable(line) + "' is not LSL:streamfeed/<version>");
  auto after = line.substr(15);
  const auto space = after.find_first_of(" \t");
  const auto version = parse_integer<int>(after.substr(0, space));
  if (!version || *version < 0 || *version > 9999) {
    throw std::runtime_error("feed request: bad version '" + printable(after.substr(0, space)) + "'");
  }
  r.version = *version;
  if (space != std::string_view::npos) r.uid = std::string(trim(after.substr(space)));
  if (r.uid.size() > 256) throw std::runtime_error("feed request: uid longer than 256 bytes");

  const auto integer = [](std::string_view key, std::string_view value) {
    const auto v = parse_integer<std::uint64_t>(value);
    if (!v) throw std::runtime_error("feed request: " + std::string(key) + ": '" + printable(value) + "' is not a non-negative integer");
    return *v;
  };
  // liblsl reads its flags as integers: 1 is true, anything else false.
  const auto flag = [](std::string_view value) {
    const auto v = parse_integer<long long>(value);
    return v && *v != 0;
  };
  for (auto header = rest; !header.empty();) {
    auto l = take_line(header);
    if (!l) l = std::exchange(header, std::string_view());
    auto text = *l;
    if (const auto semicolon = text.find(';'); semicolon != std::string_view::npos) text = text.substr(0, semicolon);
    const auto colon = text.find(':');
    if (colon == std::string_view::npos) continue;
    const auto key = lower(trim(text.substr(0, colon)));
    const auto value = trim(text.substr(colon + 1));
    if (key == "native-byte-order") {
      const auto order = integer("Native-Byte-Order", value);
      if (order > 100000) throw std::runtime_error("feed request: Native-Byte-Order " + std::to_string(order) + " is not a byte order");
      r.byte_order = static_cast<int>(order);
    } else if (key == "endian-performance") {
      r.endian_performance = parse_finite(value).value_or(0.0);
    } else if (key == "has-ieee754-floats") {
      r.has_ieee754_floats = flag(value);
    } else if (key == "supports-subnormals") {
      r.supports_subnormals = flag(value);
    } else if (key == "value-size") {
      r.value_size = integer("Value-Size", value);
    } else if (key == "max-buffer-length") {
      r.max_buffer_length = integer("Max-Buffer-Length", value);
    } else if (key == "max-chunk-length") {
      r.max_chunk_length = integer("Max-Chunk-Length", value);
    } else if (key == "protocol-version") {
      const auto v = integer("Protocol-Version", value);
      if (v > 9999) throw std::runtime_error("feed request: Protocol-Version " + std::to_string(v) + " out of range");
      r.version = static_cast<int>(v);
    }
  }
  return r;
}

FeedAnswer answer_feed_request(const FeedRequest& request, const StreamInfo& info) {
  if (request.version >= 200) return {false, "LSL/110 505 Version not supported"};
  if (!request.uid.empty() && request.uid != info.uid) return {false, "LSL/110 404 Not found"};
  const bool numeric = info.channel_format != ChannelFormat::string;
  const bool floating = info.channel_format == ChannelFormat::float32 || info.channel_format == ChannelFormat::double64;
  // liblsl serves these with protocol 1.00 (a Boost archive), which dnfkit does not speak.
  const bool needs_100 = request.version < kProtocolVersion ||
                         (numeric && request.value_size && *request.value_size != value_size(info.channel_format)) ||
                         (floating && !request.has_ieee754_floats);
  if (needs_100) return {false, "LSL/110 505 Version not supported"};
  const bool suppress = floating && !request.supports_subnormals;
  std::string head = "LSL/110 200 OK\r\nUID: " + info.uid +
                     "\r\nByte-Order: 1234\r\nSuppress-Subnormals: " + (suppress ? "1" : "0") +
                     "\r\nData-Protocol-Version: 110\r\n\r\n";
  return {true, std::move(head)};
}

namespace {

// A header value without line ends or other control characters.
std::string header_value(std::string_view s) {
  std::string out;
  for (const char c : s.substr(0, 256)) {
    if (static_cast<unsigned char>(c) >= 0x20) out += c;
  }
  return out;
}

}  // namespace

std::string feed_request_text(const StreamInfo& info, std::uint64_t max_buffer_length, std::uint64_t max_chunk_length) {
  const int order = std::endian::native == std::endian::little ? 1234 : 4321;
  // A high Endian-Performance tells the outlet not to convert for us: the
  // decoder swaps as needed.
  return "LSL:streamfeed/110 " + header_value(info.uid) + "\r\nNative-Byte-Order: " + std::to_string(order) +
         "\r\nEndian-Performance: 1e12\r\nHas-IEEE754-Floats: 1\r\nSupports-Subnormals: 1\r\nValue-Size: " +
         std::to_string(announced_value_size(info.channel_format)) +
         "\r\nData-Protocol-Version: 110\r\nMax-Buffer-Length: " + std::to_string(max_buffer_length) +
         "\r\nMax-Chunk-Length: " + std::to_string(max_chunk_length) + "\r\nHostname: " + header_value(info.hostname) +
         "\r\nSource-Id: " + header_value(info.source_id) + "\r\nSession-Id: " + header_value(info.session_id) + "\r\n\r\n";
}

std::optional<std::size_t> feed_response_end(std::string_view received) {
  auto rest = received;
  while (const auto line = take_line(rest)) {
    if (line->empty()) return received.size() - rest.size();
  }
  if (received.size() > kMaxRequestBytes) {
    throw std::runtime_error("feed response head longer than " + std::to_string(kMaxRequestBytes) + " bytes");
  }
  return std::nullopt;
}

FeedResponse parse_feed_response(std::string_view head) {
  FeedResponse r;
  auto rest = head;
  auto first = take_line(rest);
  if (!first) first = std::exchange(rest, std::string_view());
  const auto status_line = trim(*first);
  // "LSL/110 200 OK": at least three parts.
  const auto s1 = status_line.find(' ');
  const auto s2 = s1 == std::string_view::npos ? s1 : status_line.find(' ', s1 + 1);
  if (!status_line.starts_with("LSL/") || s2 == std::string_view::npos || trim(status_line.substr(s2)).empty()) {
    throw std::runtime_error("feed response: malformed status line '" + printable(status_line) + "'");
  }
  const auto version = parse_integer<int>(status_line.substr(4, s1 - 4));
  const auto status = parse_integer<int>(status_line.substr(s1 + 1, s2 - s1 - 1));
  if (!version || !status || *version < 0 || *version > 9999 || *status < 100 || *status > 999) {
    throw std::runtime_error("feed response: malformed status line '" + printable(status_line) + "'");
  }
  r.version = *version;
  r.status = *status;
  r.reason = std::string(trim(status_line.substr(s2)));
  while (!rest.empty()) {
    auto l = take_line(rest);
    if (!l) l = std::exchange(rest, std::string_view());
    if (l->empty()) break;
    const auto colon = l->find(':');
    if (colon == std::string_view::npos) continue;
    const auto key = lower(trim(l->substr(0, colon)));
    const auto value = trim(l->substr(colon + 1));
    const auto integer = [&](const char* name) {
      const auto v = parse_integer<int>(value);
      if (!v || *v < 0) throw std::runtime_error(std::string("feed response: ") + name + ": '" + printable(value) + "' is malformed");
      return *v;
    };
    if (key == "byte-order") {
      r.byte_order = integer("Byte-Order");
    } else if (key == "suppress-subnormals") {
      r.suppress_subnormals = integer("Suppress-Subnormals") != 0;
    } else if (key == "uid") {
      r.uid = std::string(value.substr(0, 256));
    } else if (key == "data-protocol-version") {
      r.data_protocol_version = integer("Data-Protocol-Version");
    }
  }
  return r;
}

// Samples ------------------------------------------------------------------------

namespace {

void put_le(std::uint8_t* out, std::uint64_t bits, std::size_t bytes) noexcept {
  for (std::size_t i = 0; i < bytes; ++i) out[i] = static_cast<std::uint8_t>(bits >> (8 * i));
}

template <class Int>
Int clamped_integer(double v) noexcept {
  if (std::isnan(v)) return 0;
  constexpr double lo = static_cast<double>(std::numeric_limits<Int>::min());
  constexpr double hi = static_cast<double>(std::numeric_limits<Int>::max());
  if (v <= lo) return std::numeric_limits<Int>::min();
  if (v >= hi) return std::numeric_limits<Int>::max();
  return static_cast<Int>(std::llround(v));
}

void encode_value(ChannelFormat format, double v, std::uint8_t* out) noexcept {
  switch (format) {
    case ChannelFormat::float32: put_le(out, std::bit_cast<std::uint32_t>(static_cast<float>(v)), 4); break;
    case ChannelFormat::double64: put_le(out, std::bit_cast<std::uint64_t>(v), 8); break;
    case ChannelFormat::int32: put_le(out, static_cast<std::uint32_t>(clamped_integer<std::int32_t>(v)), 4); break;
    case ChannelFormat::int16: put_le(out, static_cast<std::uint16_t>(clamped_integer<std::int16_t>(v)), 2); break;
    case ChannelFormat::int8: put_le(out, static_cast<std::uint8_t>(clamped_integer<std::int8_t>(v)), 1); break;
    case ChannelFormat::int64: put_le(out, static_cast<std::uint64_t>(clamped_integer<std::int64_t>(v)), 8); break;
    case ChannelFormat::string: break;
  }
}

}  // namespace

std::size_t numeric_sample_bytes(ChannelFormat format, std::uint32_t channels) noexcept {
  return 1 + 8 + std::size_t{channels} * value_size(format);
}

void encode_numeric_sample(ChannelFormat format, double timestamp, std::span<const double> values, std::uint8_t* out) noexcept {
  out[0] = kTagTimestamp;
  put_le(out + 1, std::bit_cast<std::uint64_t>(timestamp), 8);
  const auto size = value_size(format);
  std::uint8_t* p = out + 9;
  for (const double v : values) {
    encode_value(format, v, p);
    p += size;
  }
}

std::size_t string_sample_bytes(std::span<const std::string_view> values) noexcept {
  std::size_t n = 9;
  for (const auto& v : values) n += 1 + (v.size() <= 0xff ? 1 : v.size() <= 0xffffffffu ? 4 : 8) + v.size();
  return n;
}

void append_string_sample(std::vector<std::uint8_t>& out, double timestamp, std::span<const std::string_view> values) {
  const auto start = out.size();
  out.resize(start + string_sample_bytes(values));
  std::uint8_t* p = out.data() + start;
  *p++ = kTagTimestamp;
  put_le(p, std::bit_cast<std::uint64_t>(timestamp), 8);
  p += 8;
  for (const auto& v : values) {
    const std::size_t width = v.size() <= 0xff ? 1 : v.size() <= 0xffffffffu ? 4 : 8;
    *p++ = static_cast<std::uint8_t>(width);
    put_le(p, v.size(), width);
    p += width;
    if (!v.empty()) std::memcpy(p, v.data(), v.size());
    p += v.size();
  }
}

std::vector<double> test_pattern_values(ChannelFormat format, std::uint32_t channels, int pattern) {
  std::vector<double> values(channels);
  for (std::uint32_t k = 0; k < channels; ++k) {
    const std::int64_t n = static_cast<std::int64_t>(k) + pattern;
    std::int64_t v = 0;
    switch (format) {
      case ChannelFormat::float32: v = n; break;
      case ChannelFormat::double64: v = n + 16777217; break;
      case ChannelFormat::int32: v = (n + 65537) % 2147483647; break;
      case ChannelFormat::int16: v = (n + 257) % 32767; break;
      case ChannelFormat::int8: v = (n + 1) % 127; break;
      case ChannelFormat::int64: v = n + 2147483649LL; break;
      case ChannelFormat::string: v = static_cast<std::int64_t>(k) + 10; break;
    }
    values[k] = static_cast<double>(k % 2 == 1 ? -v : v);
  }
  return values;
}

std::vector<std::string> test_pattern_strings(std::uint32_t channels, int pattern) {
  std::vector<std::string> out;
  for (const double v : test_pattern_values(ChannelFormat::string, channels, pattern)) out.push_back(std::to_string(std::llround(v)));
  return out;
}

std::vector<std::uint8_t> test_pattern_bytes(ChannelFormat format, std::uint32_t channels) {
  std::vector<std::uint8_t> out;
  for (const int pattern : {4, 2}) {
    if (format == ChannelFormat::string) {
      const auto strings = test_pattern_strings(channels, pattern);
      const std::vector<std::string_view> views(strings.begin(), strings.end());
      append_string_sample(out, kTestPatternTimestamp, views);
    } else {
      const auto start = out.size();
      out.resize(start + numeric_sample_bytes(format, channels));
      encode_numeric_sample(format, kTestPatternTimestamp, test_pattern_values(format, channels, pattern), out.data() + start);
    }
  }
  return out;
}

// SampleDecoder ------------------------------------------------------------------

SampleDecoder::SampleDecoder(ChannelFormat format, std::uint32_t channels, double nominal_srate, bool big_endian,
                             std::size_t max_string_bytes)
    : format_(format),
      channels_(channels),
      period_(nominal_srate > 0 && std::isfinite(nominal_srate) ? 1.0 / nominal_srate : 0.0),
      big_endian_(big_endian),
      max_string_bytes_(max_string_bytes),
      pending_(std::max<std::size_t>(8, std::size_t{channels} * value_size(format))) {
  if (channels > kMaxChannels) throw std::invalid_argument("sample decoder: more than " + std::to_string(kMaxChannels) + " channels");
  if (format == ChannelFormat::string) {
    strings_.resize(channels);
  } else {
    values_.resize(channels);
  }
}

bool SampleDecoder::take(std::span<const std::uint8_t>& input, std::size_t need) {
  const auto n = std::min(need - have_, input.size());
  if (n > 0) std::memcpy(pending_.data() + have_, input.data(), n);
  have_ += n;
  input = input.subspan(n);
  if (have_ < need) return false;
  have_ = 0;
  return true;
}

std::uint64_t SampleDecoder::read_unsigned(std::size_t width) const noexcept {
  std::uint64_t v = 0;
  for (std::size_t i = 0; i < width; ++i) {
    const std::size_t byte = big_endian_ ? width - 1 - i : i;  // assembled by shifts: any host
    v |= std::uint64_t{pending_[byte]} << (8 * i);
  }
  return v;
}

void SampleDecoder::finish_numeric() {
  const auto size = value_size(format_);
  for (std::uint32_t k = 0; k < channels_; ++k) {
    std::uint64_t bits = 0;
    const std::uint8_t* p = pending_.data() + std::size_t{k} * size;
    for (std::size_t i = 0; i < size; ++i) {
      const std::size_t byte = big_endian_ ? size - 1 - i : i;
      bits |= std::uint64_t{p[byte]} << (8 * i);
    }
    double v = 0;
    switch (format_) {
      case ChannelFormat::float32: v = static_cast<double>(std::bit_cast<float>(static_cast<std::uint32_t>(bits))); break;
      case ChannelFormat::double64: v = std::bit_cast<double>(bits); break;
      case ChannelFormat::int32: v = static_cast<double>(static_cast<std::int32_t>(static_cast<std::uint32_t>(bits))); break;
      case ChannelFormat::int16: v = static_cast<double>(static_cast<std::int16_t>(static_cast<std::uint16_t>(bits))); break;
      case ChannelFormat::int8: v = static_cast<double>(static_cast<std::int8_t>(static_cast<std::uint8_t>(bits))); break;
      case ChannelFormat::int64: v = static_cast<double>(static_cast<std::int64_t>(bits)); break;
      case ChannelFormat::string: break;
    }
    values_[k] = v;
  }
}

bool SampleDecoder::next(std::span<const std::uint8_t>& input) {
  // After the timestamp: the values, or the sample is complete at once.
  const auto start_values = [this] {
    previous_ = timestamp_;
    string_index_ = 0;
    string_total_ = 0;
    if (channels_ == 0) return true;
    phase_ = format_ == ChannelFormat::string ? Phase::string_width : Phase::values;
    return false;
  };
  const auto complete = [this] {
    phase_ = Phase::tag;
    ++samples_;
    return true;
  };
  for (;;) {
    switch (phase_) {
      case Phase::tag: {
        if (input.empty()) return false;
        const std::uint8_t tag = input[0];
        input = input.subspan(1);
        if (tag == kTagDeduced) {
          deduced_ = true;
          timestamp_ = previous_ + period_;
          if (start_values()) return complete();
        } else if (tag == kTagTimestamp) {
          deduced_ = false;
          phase_ = Phase::timestamp;
        } else {
          throw std::runtime_error("sample " + std::to_string(samples_) + ": tag " + std::to_string(tag) + " is neither 1 nor 2");
        }
        break;
      }
      case Phase::timestamp:
        if (!take(input, 8)) return false;
        timestamp_ = std::bit_cast<double>(read_unsigned(8));
        if (start_values()) return complete();
        break;
      case Phase::values:
        if (!take(input, std::size_t{channels_} * value_size(format_))) return false;
        finish_numeric();
        return complete();
      case Phase::string_width: {
        if (!take(input, 1)) return false;
        string_width_ = pending_[0];
        if (string_width_ != 1 && string_width_ != 2 && string_width_ != 4 && string_width_ != 8) {
          throw std::runtime_error("sample " + std::to_string(samples_) + ": string length width " + std::to_string(string_width_) +
                                   " is not 1, 2, 4 or 8");
        }
        phase_ = Phase::string_length;
        break;
      }
      case Phase::string_length: {
        if (!take(input, string_width_)) return false;
        const std::uint64_t length = read_unsigned(string_width_);
        if (length > max_string_bytes_ - string_total_) {
          throw std::runtime_error("sample " + std::to_string(samples_) + ": strings longer than " +
                                   std::to_string(max_string_bytes_) + " bytes");
        }
        string_length_ = static_cast<std::size_t>(length);
        string_total_ += string_length_;
        strings_[string_index_].resize(string_length_);
        phase_ = Phase::string_bytes;
        break;
      }
      case Phase::string_bytes: {
        auto& s = strings_[string_index_];
        const auto n = std::min(string_length_ - have_, input.size());
        if (n > 0) std::memcpy(s.data() + have_, input.data(), n);
        have_ += n;
        input = input.subspan(n);
        if (have_ < string_length_) return false;
        have_ = 0;
        if (++string_index_ == channels_) return complete();
        phase_ = Phase::string_width;
        break;
      }
    }
  }
}

}  // namespace dnfkit::lsl
