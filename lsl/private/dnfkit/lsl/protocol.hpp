#pragma once
// Lab Streaming Layer on the wire, without I/O (../shared/docs/lsl.md):
// the clock, the UDP datagrams (resolver queries and replies, time probes),
// the TCP requests and responses of protocol 1.10, the test patterns and
// the sample format. Everything a peer sends goes through a parser here
// that bounds what it reads and rejects malformed input with
// std::runtime_error; the outlet, the resolver and the inlet only move
// bytes. Values go out little-endian (Byte-Order 1234) on every host.

#include <chrono>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "dnfkit/lsl/clock.hpp"
#include "dnfkit/lsl/stream_info.hpp"

namespace dnfkit::lsl {

inline constexpr int kProtocolVersion = 110;  ///< 1.10, the only data protocol spoken
inline constexpr std::size_t kMaxDatagram = 65536;
/// A TCP request (request line and header lines) longer than this is refused.
inline constexpr std::size_t kMaxRequestBytes = 16384;

// UDP ------------------------------------------------------------------------

enum class DatagramKind { shortinfo, timedata, unknown };
/// By the first line: "LSL:shortinfo" or "LSL:timedata" (trailing blanks
/// and CR ignored).
DatagramKind datagram_kind(std::string_view datagram) noexcept;

/// A resolver's query: "LSL:shortinfo" CRLF query CRLF "<return-port> <query-id>" CRLF.
struct ShortinfoQuery {
  std::string query;
  std::uint16_t return_port = 0;
  std::string query_id;  ///< opaque, echoed in the reply (liblsl: a decimal hash)
};
/// Throws std::runtime_error when the datagram is not such a query (a
/// missing line, a port outside 1..65535, an id that is not one token of
/// at most 64 printable characters).
ShortinfoQuery parse_shortinfo_query(std::string_view datagram);
std::string shortinfo_query_datagram(std::string_view query, std::uint16_t return_port, std::string_view query_id);
/// The reply: query_id CRLF, then the shortinfo document.
std::string shortinfo_reply(std::string_view query_id, std::string_view shortinfo_xml);
/// The document of a reply whose first line (trailing blanks trimmed) is
/// `query_id`; nullopt for a reply to another query.
std::optional<std::string_view> shortinfo_reply_body(std::string_view datagram, std::string_view query_id) noexcept;

/// An inlet's time probe: "LSL:timedata" CRLF "<wave-id> <t0>" CRLF.
struct TimeProbe {
  std::string wave_id;  ///< decimal, echoed
  std::string t0;       ///< the prober's clock as it wrote it, echoed verbatim
};
/// Throws std::runtime_error for a malformed probe (an id that is not a
/// decimal integer, a t0 that is not a finite number).
TimeProbe parse_time_probe(std::string_view datagram);
/// " <wave-id> <t0> <t1> <t2>": t0 as received, t1 (arrival) and t2 (reply)
/// with 17 significant digits.
std::string time_probe_reply(const TimeProbe& probe, double t1, double t2);
std::string time_probe_datagram(std::uint64_t wave_id, double t0);
struct TimeReply {
  std::uint64_t wave_id = 0;
  double t0 = 0, t1 = 0, t2 = 0;
};
/// Throws std::runtime_error for anything but four numbers, all finite.
TimeReply parse_time_reply(std::string_view datagram);

// TCP ------------------------------------------------------------------------

enum class RequestKind { fullinfo, shortinfo, streamfeed_100, streamfeed, unknown };

/// How much of a TCP request has arrived: `complete` when the whole
/// request is in `received` (the first line for LSL:fullinfo, two lines for
/// LSL:shortinfo, up to the first blank line after the request line for a
/// stream feed; an unknown first line is complete at once), with `size`
/// its length in bytes. Lines end with LF, CRLF accepted. Throws
/// std::runtime_error when `received` already exceeds kMaxRequestBytes
/// without being complete.
struct RequestScan {
  bool complete = false;
  RequestKind kind = RequestKind::unknown;
  std::size_t size = 0;
};
RequestScan scan_request(std::string_view received);

/// A stream feed request, protocol 1.10: "LSL:streamfeed/<version> [<uid>]"
/// then "Key: value" lines (keys case-insensitive, ';' starts a comment,
/// lines without ':' and unknown keys ignored), as liblsl's outlet reads it.
struct FeedRequest {
  int version = kProtocolVersion;  ///< the request line's, or a Protocol-Version header's
  std::string uid;                 ///< empty: whichever stream this is
  int byte_order = 1234;           ///< the client's Native-Byte-Order
  double endian_performance = 0;
  bool has_ieee754_floats = true;
  bool supports_subnormals = true;
  std::optional<std::uint64_t> value_size;
  std::uint64_t max_buffer_length = 0;  ///< samples; 0: test patterns, then no data (as liblsl)
  std::uint64_t max_chunk_length = 0;
};
/// `request` is a complete request as scan_request delimits it. Throws
/// std::runtime_error for another first line or a known header with a
/// malformed value ("Max-Buffer-Length: 'x' is not a non-negative integer").
FeedRequest parse_feed_request(std::string_view request);

/// The outlet's answer to a feed request.
struct FeedAnswer {
  bool accepted = false;  ///< the test patterns and the data follow; else close after the head
  std::string head;       ///< the response head to write
};
/// 200 with UID, Byte-Order 1234, Suppress-Subnormals, Data-Protocol-Version
/// 110; "LSL/110 505 Version not supported" for versions >= 200 and for
/// protocol 1.00 (below 110, a differing Value-Size, no IEEE floats: the
/// cases liblsl serves with 1.00's archive format); "LSL/110 404 Not found"
/// for another uid. The refusals carry no line end, as liblsl's.
FeedAnswer answer_feed_request(const FeedRequest& request, const StreamInfo& info);

/// What a dnfkit inlet sends: the request line with the uid and the headers
/// liblsl's inlet sends, for `info`; then a blank line.
std::string feed_request_text(const StreamInfo& info, std::uint64_t max_buffer_length, std::uint64_t max_chunk_length);

/// An outlet's response head, as an inlet checks it.
struct FeedResponse {
  int version = 0;  ///< ×100, from "LSL/110"
  int status = 0;
  std::string reason;
  std::string uid;
  int byte_order = 0;  ///< 0: the client's own
  bool suppress_subnormals = false;
  int data_protocol_version = 100;  ///< 100 when the header is missing, as liblsl assumes
};
/// The end of a response head in `received` (just past the first empty
/// line), nullopt while incomplete. Throws std::runtime_error past
/// kMaxRequestBytes. A refusal (no line end before the close) is read by
/// parse_feed_response on the whole text.
std::optional<std::size_t> feed_response_end(std::string_view received);
/// Throws std::runtime_error for a malformed status line or header value.
FeedResponse parse_feed_response(std::string_view head);

// Samples ----------------------------------------------------------------------

inline constexpr double kTestPatternTimestamp = 123456.789;
inline constexpr std::uint8_t kTagDeduced = 1, kTagTimestamp = 2;

/// Bytes of one numeric sample with its timestamp: tag, 8 bytes, values.
std::size_t numeric_sample_bytes(ChannelFormat format, std::uint32_t channels) noexcept;
/// Writes one numeric sample (tag 2, the timestamp, the values converted
/// to `format`: integers rounded and clamped, NaN as 0) to `out`, which
/// holds numeric_sample_bytes(). Never allocates.
void encode_numeric_sample(ChannelFormat format, double timestamp, std::span<const double> values, std::uint8_t* out) noexcept;
/// Appends one string sample (tag 2, the timestamp, per value a length
/// width of 1, 4 or 8 bytes, the length, the bytes).
void append_string_sample(std::vector<std::uint8_t>& out, double timestamp, std::span<const std::string_view> values);
/// Bytes append_string_sample writes for `values`.
std::size_t string_sample_bytes(std::span<const std::string_view> values) noexcept;

/// The values of test pattern 4 or 2 (liblsl's assign_test_pattern) for
/// numeric formats, and as text for strings.
std::vector<double> test_pattern_values(ChannelFormat format, std::uint32_t channels, int pattern);
std::vector<std::string> test_pattern_strings(std::uint32_t channels, int pattern);
/// Both test samples as an outlet sends them after a 200: pattern 4, then
/// pattern 2, each with timestamp kTestPatternTimestamp.
std::vector<std::uint8_t> test_pattern_bytes(ChannelFormat format, std::uint32_t channels);

/// Reads samples of protocol 1.10 from a byte stream in pieces of any size.
/// A sample with tag 1 gets the previous timestamp + 1 / nominal rate (the
/// previous one for irregular streams), the previous starting at 0 per
/// connection. Allocates only while a string value is larger than any
/// before it.
class SampleDecoder {
 public:
  /// `big_endian`: the outlet sends Byte-Order 4321 (else 1234).
  /// `max_string_bytes` bounds the sum of a string sample's values.
  SampleDecoder(ChannelFormat format, std::uint32_t channels, double nominal_srate, bool big_endian,
                std::size_t max_string_bytes = std::size_t{1} << 20);
  /// Consumes bytes from the front of `input` until one sample is complete
  /// (true: timestamp(), values() or strings() hold it, valid until the
  /// next call) or `input` is used up (false; a partial sample is kept for
  /// the next call). Throws std::runtime_error for a tag other than 1 or
  /// 2, a string length width other than 1, 2, 4 or 8, or strings past the
  /// limit; the connection cannot be read further then.
  bool next(std::span<const std::uint8_t>& input);
  [[nodiscard]] double timestamp() const noexcept { return timestamp_; }
  [[nodiscard]] bool deduced() const noexcept { return deduced_; }
  [[nodiscard]] std::span<const double> values() const noexcept { return values_; }
  [[nodiscard]] std::span<const std::string> strings() const noexcept { return strings_; }
  [[nodiscard]] std::uint64_t samples() const noexcept { return samples_; }

 private:
  enum class Phase { tag, timestamp, values, string_width, string_length, string_bytes };
  bool take(std::span<const std::uint8_t>& input, std::size_t need);
  [[nodiscard]] std::uint64_t read_unsigned(std::size_t width) const noexcept;
  void finish_numeric();

  ChannelFormat format_;
  std::uint32_t channels_;
  double period_;
  bool big_endian_;
  std::size_t max_string_bytes_;
  Phase phase_ = Phase::tag;
  std::vector<std::uint8_t> pending_;  // bytes of the current field
  std::size_t have_ = 0;               // of pending_
  std::vector<double> values_;
  std::vector<std::string> strings_;
  std::size_t string_index_ = 0, string_width_ = 0, string_length_ = 0, string_total_ = 0;
  double timestamp_ = 0, previous_ = 0;
  bool deduced_ = false;
  std::uint64_t samples_ = 0;
};

}  // namespace dnfkit::lsl
