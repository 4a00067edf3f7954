#include "dnfkit/io/stream_info.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <stdexcept>

namespace dnfkit::io {
namespace {

bool is_space(char c) noexcept { return c == ' ' || c == '\t' || c == '\r' || c == '\n'; }

std::string lower(std::string_view s) {
  std::string out(s);
  for (auto& c : out) {
    if (c >= 'A' && c <= 'Z') c = static_cast<char>(c - 'A' + 'a');
  }
  return out;
}

}  // namespace

double lsl_unit_to_volts(std::string_view unit) noexcept {
  const auto u = lower(unit);
  if (u == "v" || u == "volt" || u == "volts") return 1.0;
  if (u == "mv" || u == "millivolt" || u == "millivolts") return 1e-3;
  if (u == "uv" || u == "microvolt" || u == "microvolts" || u == "\xc2\xb5v" || u == "\xce\xbcv") return 1e-6;
  if (u == "nv" || u == "nanovolt" || u == "nanovolts") return 1e-9;
  return 0.0;
}

std::string_view to_string(ChannelFormat format) noexcept {
  switch (format) {
    case ChannelFormat::float32: return "float32";
    case ChannelFormat::double64: return "double64";
    case ChannelFormat::string: return "string";
    case ChannelFormat::int32: return "int32";
    case ChannelFormat::int16: return "int16";
    case ChannelFormat::int8: return "int8";
    case ChannelFormat::int64: return "int64";
  }
  return "?";
}

std::optional<ChannelFormat> parse_channel_format(std::string_view text) noexcept {
  for (const auto f : {ChannelFormat::float32, ChannelFormat::double64, ChannelFormat::string, ChannelFormat::int32,
                       ChannelFormat::int16, ChannelFormat::int8, ChannelFormat::int64}) {
    if (to_string(f) == text) return f;
  }
  return std::nullopt;
}

std::size_t value_size(ChannelFormat format) noexcept {
  switch (format) {
    case ChannelFormat::float32: return 4;
    case ChannelFormat::double64: return 8;
    case ChannelFormat::string: return 0;
    case ChannelFormat::int32: return 4;
    case ChannelFormat::int16: return 2;
    case ChannelFormat::int8: return 1;
    case ChannelFormat::int64: return 8;
  }
  return 0;
}

std::size_t announced_value_size(ChannelFormat format) noexcept {
  return format == ChannelFormat::string ? 32 : value_size(format);
}

std::vector<std::string> StreamInfo::channel_field(std::string_view field) const {
  std::vector<std::string> out;
  const XmlNode* channels = desc.child("channels");
  if (channels == nullptr) return out;
  for (const auto& c : channels->children) {
    if (!c.is_text() && c.name == "channel") out.push_back(c.child_text(field));
  }
  if (out.size() != channel_count) out.clear();
  return out;
}

std::vector<std::string> StreamInfo::channel_labels() const { return channel_field("label"); }

std::string format_info_double(double value) {
  char text[64];
  std::snprintf(text, sizeof text, "%#.16g", value);
  return text;
}

XmlNode info_tree(const StreamInfo& info, bool with_desc) {
  XmlNode root{.name = "info"};
  root.add("name", info.name);
  root.add("type", info.type);
  root.add("channel_count", std::to_string(info.channel_count));
  root.add("channel_format", std::string(to_string(info.channel_format)));
  root.add("source_id", info.source_id);
  root.add("nominal_srate", format_info_double(info.nominal_srate));
  root.add("version", format_info_double(info.version));
  root.add("created_at", format_info_double(info.created_at));
  root.add("uid", info.uid);
  root.add("session_id", info.session_id);
  root.add("hostname", info.hostname);
  root.add("v4address", info.v4address);
  root.add("v4data_port", std::to_string(info.v4data_port));
  root.add("v4service_port", std::to_string(info.v4service_port));
  root.add("v6address", info.v6address);
  root.add("v6data_port", std::to_string(info.v6data_port));
  root.add("v6service_port", std::to_string(info.v6service_port));
  if (with_desc) {
    root.children.push_back(info.desc);
    root.children.back().name = "desc";
  } else {
    root.add("desc");
  }
  return root;
}

std::string info_xml(const StreamInfo& info, bool with_desc) { return write_xml(info_tree(info, with_desc)); }

namespace {

std::string_view trimmed(std::string_view s) noexcept {
  while (!s.empty() && is_space(s.front())) s.remove_prefix(1);
  while (!s.empty() && is_space(s.back())) s.remove_suffix(1);
  return s;
}

// The integer a field starts with (liblsl reads fields with a leading
// integer and ignores what follows).
std::uint64_t leading_integer(const XmlNode& info, const char* field, std::uint64_t largest) {
  const XmlNode* node = info.child(field);
  if (node == nullptr) throw std::runtime_error(std::string("stream info: no <") + field + ">");
  const std::string own = node->own_text();
  const auto text = trimmed(own);
  std::uint64_t value = 0;
  const auto [p, ec] = std::from_chars(text.data(), text.data() + text.size(), value);
  if (ec == std::errc::result_out_of_range || (ec == std::errc() && value > largest)) {
    throw std::runtime_error(std::string("stream info: <") + field + "> " + std::string(text) + " exceeds " +
                             std::to_string(largest));
  }
  if (ec != std::errc()) {
    throw std::runtime_error(std::string("stream info: <") + field + "> '" + std::string(text) +
                             "' is not a non-negative integer");
  }
  (void)p;
  return value;
}

double number_field(const XmlNode& info, const char* field) {
  const XmlNode* node = info.child(field);
  if (node == nullptr) throw std::runtime_error(std::string("stream info: no <") + field + ">");
  const std::string own = node->own_text();
  const auto text = trimmed(own);
  double value = 0;
  const auto [p, ec] = std::from_chars(text.data(), text.data() + text.size(), value);
  if (ec != std::errc() || p != text.data() + text.size() || !std::isfinite(value)) {
    throw std::runtime_error(std::string("stream info: <") + field + "> '" + std::string(text) + "' is not a number");
  }
  return value;
}

}  // namespace

StreamInfo parse_stream_info(std::string_view document, const XmlLimits& limits) {
  const XmlNode root = parse_xml(document, limits);
  if (root.name != "info") throw std::runtime_error("stream info: the root element is <" + root.name + ">, not <info>");
  StreamInfo info;
  info.name = root.child_text("name");
  if (info.name.empty()) throw std::runtime_error("stream info: no name");
  info.type = root.child_text("type");
  const auto format_text = root.child_text("channel_format");
  const auto format = parse_channel_format(format_text);
  if (!format) throw std::runtime_error("stream info: unknown channel_format '" + format_text + "'");
  info.channel_format = *format;
  info.channel_count = static_cast<std::uint32_t>(leading_integer(root, "channel_count", kMaxChannels));
  info.source_id = root.child_text("source_id");
  (void)leading_integer(root, "nominal_srate", UINT64_MAX);  // liblsl's check: a leading integer
  info.nominal_srate = number_field(root, "nominal_srate");
  if (info.nominal_srate < 0) throw std::runtime_error("stream info: negative nominal_srate");
  info.version = number_field(root, "version");
  if (static_cast<long long>(info.version * 100) <= 0) throw std::runtime_error("stream info: version must be > 0");
  info.created_at = number_field(root, "created_at");
  info.uid = root.child_text("uid");
  if (info.uid.empty()) throw std::runtime_error("stream info: no uid");
  info.session_id = root.child_text("session_id");
  info.hostname = root.child_text("hostname");
  info.v4address = root.child_text("v4address");
  info.v4data_port = static_cast<std::uint16_t>(leading_integer(root, "v4data_port", 65535));
  info.v4service_port = static_cast<std::uint16_t>(leading_integer(root, "v4service_port", 65535));
  info.v6address = root.child_text("v6address");
  info.v6data_port = static_cast<std::uint16_t>(leading_integer(root, "v6data_port", 65535));
  info.v6service_port = static_cast<std::uint16_t>(leading_integer(root, "v6service_port", 65535));
  if (const XmlNode* desc = root.child("desc")) info.desc = *desc;
  return info;
}

}  // namespace dnfkit::io
