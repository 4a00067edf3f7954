#pragma once
// Finding LSL streams: the resolver's query waves (to every discovery
// address on MulticastPort and to every port of BasePort.. of each
// KnownPeer, every 0.5 s, as liblsl's resolver) and the replies, kept by
// uid with the address they came from; and the fullinfo of one stream.

#include <cstdint>
#include <stop_token>
#include <string>
#include <string_view>
#include <vector>

#include "dnfkit/lsl/config.hpp"
#include "dnfkit/lsl/stream_info.hpp"

namespace dnfkit::lsl {

struct LslResolvedStream {
  /// The shortinfo (empty desc); v4address is the reply's source address
  /// when the outlet left it empty (liblsl's outlets do).
  lsl::StreamInfo info;
};

class LslResolver {
 public:
  explicit LslResolver(LslConfig config) : config_(std::move(config)) {}

  /// Streams that answer `query` (query.hpp's subset; "" is every
  /// stream) within `timeout_seconds`. With `minimum` > 0 it returns once
  /// that many are found and `linger_seconds` more have passed (replies to
  /// the same wave from other outlets). Sorted by name, then uid. Throws
  /// std::invalid_argument for a query the subset cannot parse (an outlet
  /// would never answer it), std::runtime_error when no socket can be opened.
  [[nodiscard]] std::vector<LslResolvedStream> resolve(std::string_view query, double timeout_seconds, std::size_t minimum = 0,
                                                       double linger_seconds = 0.2, std::stop_token stop = {}) const;
  /// The query liblsl's lsl_resolve_all sends: every stream of this session.
  [[nodiscard]] std::string session_query() const;
  [[nodiscard]] const LslConfig& config() const noexcept { return config_; }

 private:
  LslConfig config_;
};

/// The stream's fullinfo (LSL:fullinfo over TCP, read to the close),
/// checked by lsl::parse_stream_info; v4address set to `address`. Throws
/// std::runtime_error naming the address for no connection, a timeout, more
/// than 1 MiB or a bad document.
lsl::StreamInfo fetch_fullinfo(const std::string& address, std::uint16_t port, double timeout_seconds);

}  // namespace dnfkit::lsl
