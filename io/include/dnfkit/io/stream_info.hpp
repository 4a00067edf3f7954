#pragma once
// A stream's description as Lab Streaming Layer defines it (`<info>`, as
// liblsl 1.16 writes and checks it: ../shared/docs/lsl.md section 3): the
// network's stream info (lsl/) and the stream headers of an XDF file
// (xdf.hpp) alike. It lives here, with the files, so that io reads XDF
// without the network library, which builds on io's sources.

#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "dnfkit/io/xml.hpp"

namespace dnfkit::io {
enum class ChannelFormat { float32, double64, string, int32, int16, int8, int64 };

std::string_view to_string(ChannelFormat format) noexcept;
std::optional<ChannelFormat> parse_channel_format(std::string_view text) noexcept;
/// Bytes per value on the wire; 0 for strings (variable length).
std::size_t value_size(ChannelFormat format) noexcept;
/// What a liblsl inlet sends as Value-Size: as value_size, but 32 for strings
/// (liblsl's sizeof(std::string), which outlets ignore).
std::size_t announced_value_size(ChannelFormat format) noexcept;

/// Largest channel count this implementation accepts from a peer: the values
/// of one sample are held in memory per connection.
inline constexpr std::uint32_t kMaxChannels = 65536;

/// The stream description (liblsl's stream_info), the fields in the
/// document's order.
struct StreamInfo {
  std::string name;
  std::string type;
  std::uint32_t channel_count = 0;
  ChannelFormat channel_format = ChannelFormat::double64;
  std::string source_id;
  double nominal_srate = 0;  ///< 0: irregular
  double version = 1.10;     ///< the protocol, 1.10
  double created_at = 0;     ///< the outlet's lsl_local_clock at creation
  std::string uid;
  std::string session_id;
  std::string hostname;
  std::string v4address;
  std::uint16_t v4data_port = 0, v4service_port = 0;
  std::string v6address;
  std::uint16_t v6data_port = 0, v6service_port = 0;
  XmlNode desc{.name = "desc"};  ///< children of <desc>; empty in a shortinfo

  /// desc/channels/channel/label in order, when there are exactly
  /// channel_count channel elements; empty otherwise.
  [[nodiscard]] std::vector<std::string> channel_labels() const;
  /// desc/channels/channel/<field> (unit, type, ...) per channel, as channel_labels.
  [[nodiscard]] std::vector<std::string> channel_field(std::string_view field) const;
};

/// The `<info>` tree: with `desc` the fullinfo, without an empty <desc />
/// (the shortinfo).
XmlNode info_tree(const StreamInfo& info, bool with_desc);
/// write_xml(info_tree(info, with_desc)).
std::string info_xml(const StreamInfo& info, bool with_desc);
/// Reads an `<info>` document and checks it as liblsl does (name and uid
/// not empty, a known channel_format, integers where liblsl needs them,
/// ports up to 65535, version > 0, created_at a number) and also that
/// channel_count is at most kMaxChannels and the rate finite and >= 0.
/// Throws std::runtime_error naming the field.
StreamInfo parse_stream_info(std::string_view document, const XmlLimits& limits = {});
/// Volts per unit of an LSL channel's `unit` (V, mV, uV or their words, any
/// case, "µV" too); 0 for anything else (kept as is).
double lsl_unit_to_volts(std::string_view unit) noexcept;

/// liblsl's number format in the info: 16 significant digits, always a
/// point ("250.0000000000000", "1.100000000000000").
std::string format_info_double(double value);

}  // namespace dnfkit::io
