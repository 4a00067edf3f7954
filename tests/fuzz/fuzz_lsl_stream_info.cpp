// Stream info documents as peers send them (io/stream_info.hpp): shortinfo
// replies to a resolver and fullinfo answers over TCP. parse_stream_info
// rejects with std::runtime_error or returns an info that writes and reads
// back to the same fields and the same desc.

#include "dnfkit/lsl/stream_info.hpp"
#include "fuzz_support.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace dnfkit;
  using namespace dnfkit::lsl;
  const auto text = fuzz::text(fuzz::bytes(data, size));
  const XmlLimits limits{.max_bytes = 65536, .max_depth = 32, .max_nodes = 4096};
  (void)fuzz::parsed([&] { return parse_xml(text, limits); });
  const auto info = fuzz::parsed([&] { return parse_stream_info(text, limits); });
  if (!info) return 0;
  fuzz::check(!info->name.empty() && !info->uid.empty() && info->channel_count <= kMaxChannels, "what liblsl requires");
  const auto again = parse_stream_info(info_xml(*info, true));
  fuzz::check(again.name == info->name && again.type == info->type && again.uid == info->uid &&
                  again.channel_count == info->channel_count && again.channel_format == info->channel_format &&
                  again.source_id == info->source_id && again.v4data_port == info->v4data_port &&
                  again.v4service_port == info->v4service_port && again.hostname == info->hostname,
              "an info writes and reads back to the same fields");
  fuzz::check(again.desc.string_value() == info->desc.string_value(), "and the same desc text");
  fuzz::check(again.channel_labels() == info->channel_labels(), "and the same channel labels");
  return 0;
}
