// LSL resolver queries (lsl/private/dnfkit/lsl/query.hpp): the query line of every
// LSL:shortinfo datagram and TCP request a peer sends, parsed and evaluated
// on an outlet's full document, as the outlet does. Parsing either succeeds
// or rejects with std::invalid_argument; a parsed query evaluates the same
// twice, and not(query) is its negation.

#include "dnfkit/lsl/query.hpp"
#include "fuzz_support.hpp"

namespace {

using namespace dnfkit::lsl;

const XmlNode& document() {
  static const XmlNode tree = [] {
    StreamInfo info;
    info.name = "dnfkit";
    info.type = "EEG";
    info.channel_count = 2;
    info.source_id = "dnfkitd-lab1";
    info.nominal_srate = 250;
    info.uid = "uid";
    info.session_id = "default";
    XmlNode& channels = info.desc.add("channels");
    for (const char* label : {"Cz", "Pz"}) {
      XmlNode& c = channels.add("channel");
      c.add("label", label);
      c.add("unit", "microvolts");
      c.add("dnf").add("taps", "50");
    }
    info.desc.add("manufacturer", "dnfkit");
    return info_tree(info, true);
  }();
  return tree;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace dnfkit;
  const auto text = fuzz::text(fuzz::bytes(data, size));
  std::optional<Query> query;
  try {
    query.emplace(Query::parse(text));
  } catch (const std::invalid_argument&) {
    return 0;  // unparsable: an outlet stays silent
  }
  const bool matches = query->matches(document());
  fuzz::check(query->matches(document()) == matches, "a query evaluates the same twice");
  try {
    const auto negated = Query::parse("not(" + std::string(text) + ")");
    fuzz::check(negated.matches(document()) == !matches, "not(query) is the negation");
  } catch (const std::invalid_argument&) {
    // One level deeper than the limit, or text that closes the parenthesis
    // itself ("a) or (b"): not a negation then.
  }
  return 0;
}
