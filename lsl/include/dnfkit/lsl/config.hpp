#pragma once
// liblsl's configuration file (lsl_api.cfg), the parts that decide where
// LSL peers look for each other (../shared/docs/lsl.md section 1): ports,
// ResolveScope, AddressesOverride, TTLOverride, ListenAddress, Interfaces,
// KnownPeers and SessionID. IPv4 only: IPv6 = force is refused, the IPv6
// groups of a scope are left out.
//
// One difference from liblsl, on purpose: a file with an error is an error
// here (naming file and line), not skipped for the defaults, because a
// skipped file silently moves discovery to another scope.

#include <cstdint>
#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

namespace dnfkit::lsl {

enum class LslScope { machine, link, site, organization, global };

struct LslConfig {
  std::uint16_t multicast_port = 16571;  ///< [ports] MulticastPort: the resolvers' queries
  std::uint16_t base_port = 16572;       ///< [ports] BasePort
  std::uint16_t port_range = 32;         ///< [ports] PortRange: outlets' sockets take BasePort.. +range-1
  bool allow_random_ports = true;        ///< [ports] AllowRandomPorts: beyond the range, any free port
  LslScope scope = LslScope::site;       ///< [multicast] ResolveScope
  std::vector<std::string> addresses_override;  ///< [multicast] AddressesOverride: replaces the scope's list
  int ttl_override = -1;                 ///< [multicast] TTLOverride (-1: the scope's)
  std::string listen_address;            ///< [multicast] ListenAddress: where the 16571 responder binds
  std::vector<std::string> interfaces;   ///< [multicast] Interfaces: IPv4 addresses of the interfaces to use
  std::vector<std::string> known_peers;  ///< [lab] KnownPeers: hosts queried by unicast on the port range
  std::string session_id = "default";    ///< [lab] SessionID
  std::string origin;                    ///< the file it came from, "" for the defaults

  /// The IPv4 addresses queries go to on multicast_port: the override, else
  /// the scope's own and those of the narrower scopes (machine: 127.0.0.1;
  /// link: + 255.255.255.255, 224.0.0.1, 224.0.0.183; site and wider:
  /// + 239.255.172.215).
  [[nodiscard]] std::vector<std::string> discovery_addresses() const;
  /// TTLOverride, else the scope's multicast TTL (0, 1, 24, 32, 255).
  [[nodiscard]] int multicast_ttl() const noexcept;
};

std::string_view to_string(LslScope scope) noexcept;

/// Reads lsl_api.cfg text (INI: [section], key = value, ';' comment lines,
/// case-sensitive keys, sets as {a, b}, a key twice in a section is an
/// error; unknown sections and keys are ignored as liblsl does). Throws
/// std::runtime_error "ORIGIN:LINE: ..." for bad lines and values.
LslConfig parse_lsl_config(std::string_view text, std::string_view origin);
/// parse_lsl_config of a file; throws std::runtime_error when unreadable.
LslConfig load_lsl_config(const std::filesystem::path& file);
/// What liblsl reads: $LSLAPICFG, else ./lsl_api.cfg, ~/lsl_api/lsl_api.cfg,
/// /etc/lsl_api/lsl_api.cfg, the first that exists; the defaults when none
/// does. A $LSLAPICFG that does not exist is an error.
LslConfig load_lsl_config();
/// The loopback configuration of the tests and of ../shared/vendor/README.md:
/// scope machine, AddressesOverride and KnownPeers {127.0.0.1}.
LslConfig loopback_lsl_config();

}  // namespace dnfkit::lsl
