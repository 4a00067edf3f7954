#pragma once
// The stream description as the network library names it. It is io's
// (dnfkit/io/stream_info.hpp and xml.hpp), where the XDF reader finds it
// too without depending on the network.

#include "dnfkit/io/stream_info.hpp"

namespace dnfkit::lsl {

using io::announced_value_size;
using io::ChannelFormat;
using io::format_info_double;
using io::info_tree;
using io::info_xml;
using io::kMaxChannels;
using io::lsl_unit_to_volts;
using io::parse_channel_format;
using io::parse_stream_info;
using io::parse_xml;
using io::StreamInfo;
using io::to_string;
using io::value_size;
using io::write_xml;
using io::xml_escape;
using io::XmlLimits;
using io::XmlNode;

}  // namespace dnfkit::lsl
