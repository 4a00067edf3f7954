// What LSL peers send on a line basis, as dnfkit's outlet and inlet read it
// (lsl/private/dnfkit/lsl/protocol.hpp): a TCP request arriving in pieces (scan_request at
// every piece, the first byte choosing the piece size), a complete feed
// request's headers and the outlet's answer; the UDP datagrams (resolver
// queries, time probes); and, inlet side, a response head and a time reply.
// Every parser rejects with std::runtime_error or succeeds; an accepted
// feed is answered with a head the inlet side reads back as 200 OK.

#include "dnfkit/lsl/protocol.hpp"
#include "fuzz_support.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace dnfkit;
  using namespace dnfkit::lsl;
  if (size == 0) return 0;
  const std::size_t piece = 1 + data[0] % 64;
  const auto input = fuzz::text(fuzz::bytes(data + 1, size - 1));

  // The outlet's TCP side: the request as it arrives, piece by piece.
  std::optional<RequestScan> scan;
  for (std::size_t have = std::min(piece, input.size());; have = std::min(have + piece, input.size())) {
    scan = fuzz::parsed([&] { return scan_request(input.substr(0, have)); });
    if (!scan || scan->complete || have == input.size()) break;
  }
  if (scan && scan->complete) {
    fuzz::check(scan->size > 0 && scan->size <= input.size() && scan->size <= kMaxRequestBytes, "a complete request lies in the input");
    if (scan->kind == RequestKind::streamfeed) {
      StreamInfo info;
      info.name = "dnfkit";
      info.uid = "0b0e0c1a-0000-4000-8000-000000000001";
      info.channel_count = 4;
      if (const auto request = fuzz::parsed([&] { return parse_feed_request(input.substr(0, scan->size)); })) {
        const auto answer = answer_feed_request(*request, info);
        fuzz::check(answer.head.starts_with("LSL/110 "), "every answer has a status line");
        if (answer.accepted) {
          const auto response = parse_feed_response(answer.head);
          fuzz::check(response.status == 200 && response.uid == info.uid && response.data_protocol_version == 110,
                      "an accepted feed's head reads back as 200 OK for this uid, protocol 1.10");
          fuzz::check(request->version >= 110 && request->version < 200, "only protocol 1.10 is served");
        }
      }
    }
  }

  // The outlet's UDP side, both kinds on every input.
  if (const auto query = fuzz::parsed([&] { return parse_shortinfo_query(input); })) {
    fuzz::check(query->return_port != 0, "a reply goes to a real port");
    fuzz::check(!query->query_id.empty() && query->query_id.size() <= 64, "the query id is one bounded token");
  }
  if (const auto probe = fuzz::parsed([&] { return parse_time_probe(input); })) {
    const auto reply = parse_time_reply(time_probe_reply(*probe, 1.5, 2.5));
    fuzz::check(reply.t1 == 1.5 && reply.t2 == 2.5, "a time reply carries t1 and t2 exactly");
  }

  // The inlet's side: a response head (or a refusal without line end), a time reply.
  if (const auto end = fuzz::parsed([&] { return feed_response_end(input); })) {
    if (*end) fuzz::check(**end <= input.size(), "the head ends inside the input");
    (void)fuzz::parsed([&] { return parse_feed_response(*end ? input.substr(0, **end) : input); });
  }
  (void)fuzz::parsed([&] { return parse_time_reply(input); });
  (void)shortinfo_reply_body(input, "42");
  return 0;
}
