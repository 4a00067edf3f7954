#include "dnfkit/lsl/config.hpp"

#include <arpa/inet.h>

#include <charconv>
#include <cstdlib>
#include <fstream>
#include <iterator>
#include <map>
#include <set>
#include <stdexcept>

namespace dnfkit::lsl {

std::string_view to_string(LslScope scope) noexcept {
  switch (scope) {
    case LslScope::machine: return "machine";
    case LslScope::link: return "link";
    case LslScope::site: return "site";
    case LslScope::organization: return "organization";
    case LslScope::global: return "global";
  }
  return "?";
}

std::vector<std::string> LslConfig::discovery_addresses() const {
  if (!addresses_override.empty()) return addresses_override;
  std::vector<std::string> out{"127.0.0.1"};
  if (scope >= LslScope::link) out.insert(out.end(), {"255.255.255.255", "224.0.0.1", "224.0.0.183"});
  if (scope >= LslScope::site) out.emplace_back("239.255.172.215");
  return out;
}

int LslConfig::multicast_ttl() const noexcept {
  if (ttl_override >= 0) return ttl_override;
  switch (scope) {
    case LslScope::machine: return 0;
    case LslScope::link: return 1;
    case LslScope::site: return 24;
    case LslScope::organization: return 32;
    case LslScope::global: return 255;
  }
  return 0;
}

namespace {

std::string_view trim(std::string_view s) noexcept {
  const auto blank = [](char c) { return c == ' ' || c == '\t' || c == '\r' || c == '\n'; };
  while (!s.empty() && blank(s.front())) s.remove_prefix(1);
  while (!s.empty() && blank(s.back())) s.remove_suffix(1);
  return s;
}

struct Line {
  std::string_view origin;
  std::size_t number;
  [[noreturn]] void fail(const std::string& what) const {
    throw std::runtime_error(std::string(origin) + ":" + std::to_string(number) + ": " + what);
  }
};

long long integer(const Line& line, const std::string& key, std::string_view value, long long lo, long long hi) {
  long long v = 0;
  const auto [p, ec] = std::from_chars(value.data(), value.data() + value.size(), v);
  if (value.empty() || ec != std::errc() || p != value.data() + value.size() || v < lo || v > hi) {
    line.fail(key + ": expected a whole number in " + std::to_string(lo) + ".." + std::to_string(hi) + ", got '" +
              std::string(value) + "'");
  }
  return v;
}

bool boolean(const Line& line, const std::string& key, std::string_view value) {
  if (value == "true" || value == "1") return true;
  if (value == "false" || value == "0") return false;
  line.fail(key + ": expected true or false, got '" + std::string(value) + "'");
}

// "{a, b}" or a single value.
std::vector<std::string> set_of(std::string_view value) {
  if (value.starts_with('{') && value.ends_with('}')) value = value.substr(1, value.size() - 2);
  std::vector<std::string> out;
  while (!value.empty()) {
    const auto comma = value.find(',');
    const auto item = trim(value.substr(0, comma));
    if (!item.empty()) out.emplace_back(item);
    if (comma == std::string_view::npos) break;
    value.remove_prefix(comma + 1);
  }
  return out;
}

bool is_ipv6(std::string_view address) { return address.find(':') != std::string_view::npos; }

void check_ipv4(const Line& line, const std::string& key, const std::string& address) {
  in_addr parsed{};
  if (::inet_pton(AF_INET, address.c_str(), &parsed) != 1) line.fail(key + ": '" + address + "' is not an IPv4 address");
}

// IPv4 addresses only; IPv6 ones are dropped (the family is not spoken).
std::vector<std::string> ipv4_set(const Line& line, const std::string& key, std::string_view value) {
  std::vector<std::string> out;
  for (auto& a : set_of(value)) {
    if (is_ipv6(a)) continue;
    check_ipv4(line, key, a);
    out.push_back(std::move(a));
  }
  return out;
}

}  // namespace

LslConfig parse_lsl_config(std::string_view text, std::string_view origin) {
  LslConfig config;
  config.origin = std::string(origin);
  std::string section;
  std::set<std::string> seen;
  std::size_t number = 0;
  while (!text.empty()) {
    const auto lf = text.find('\n');
    const auto raw = text.substr(0, lf);
    text = lf == std::string_view::npos ? std::string_view() : text.substr(lf + 1);
    const Line line{origin, ++number};
    const auto l = trim(raw);
    if (l.empty() || l.front() == ';') continue;
    if (l.front() == '[') {
      if (l.back() != ']') line.fail("expected [section]");
      section = std::string(trim(l.substr(1, l.size() - 2)));
      continue;
    }
    const auto equals = l.find('=');
    if (equals == std::string_view::npos) line.fail("expected key = value");
    const std::string key(trim(l.substr(0, equals)));
    const auto value = trim(l.substr(equals + 1));
    const std::string full = section + "." + key;
    if (!seen.insert(full).second) line.fail(full + " is set twice");
    if (full == "ports.MulticastPort") {
      config.multicast_port = static_cast<std::uint16_t>(integer(line, full, value, 1, 65535));
    } else if (full == "ports.BasePort") {
      config.base_port = static_cast<std::uint16_t>(integer(line, full, value, 1, 65535));
    } else if (full == "ports.PortRange") {
      config.port_range = static_cast<std::uint16_t>(integer(line, full, value, 1, 1024));
    } else if (full == "ports.AllowRandomPorts") {
      config.allow_random_ports = boolean(line, full, value);
    } else if (full == "ports.IPv6") {
      if (value == "force") line.fail("ports.IPv6 = force: dnfkit speaks LSL over IPv4 only (allow or disable)");
      if (value != "allow" && value != "disable") line.fail("ports.IPv6: expected allow, disable or force, got '" + std::string(value) + "'");
    } else if (full == "multicast.ResolveScope") {
      bool known = false;
      for (const auto s : {LslScope::machine, LslScope::link, LslScope::site, LslScope::organization, LslScope::global}) {
        if (to_string(s) == value) {
          config.scope = s;
          known = true;
        }
      }
      if (!known) line.fail("multicast.ResolveScope: expected machine, link, site, organization or global, got '" + std::string(value) + "'");
    } else if (full == "multicast.AddressesOverride") {
      config.addresses_override = ipv4_set(line, full, value);
    } else if (full == "multicast.TTLOverride") {
      config.ttl_override = static_cast<int>(integer(line, full, value, -1, 255));
    } else if (full == "multicast.ListenAddress") {
      config.listen_address = std::string(value);
      if (is_ipv6(config.listen_address)) {
        config.listen_address.clear();
      } else if (!config.listen_address.empty()) {
        check_ipv4(line, full, config.listen_address);
      }
    } else if (full == "multicast.Interfaces") {
      config.interfaces = ipv4_set(line, full, value);
    } else if (full == "lab.KnownPeers") {
      config.known_peers = set_of(value);
    } else if (full == "lab.SessionID") {
      config.session_id = std::string(value);
    }
  }
  if (std::uint32_t{config.base_port} + config.port_range - 1 > 65535) {
    throw std::runtime_error(std::string(origin) + ": ports.BasePort + PortRange exceeds 65535");
  }
  return config;
}

LslConfig load_lsl_config(const std::filesystem::path& file) {
  std::ifstream in(file, std::ios::binary);
  if (!in) throw std::runtime_error(file.string() + ": cannot read the LSL configuration");
  const std::string text{std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
  return parse_lsl_config(text, file.string());
}

LslConfig load_lsl_config() {
  if (const char* env = std::getenv("LSLAPICFG"); env != nullptr && *env != '\0') {
    if (!std::filesystem::exists(env)) throw std::runtime_error(std::string("LSLAPICFG=") + env + ": no such file");
    return load_lsl_config(env);
  }
  std::vector<std::filesystem::path> candidates{"lsl_api.cfg"};
  if (const char* home = std::getenv("HOME"); home != nullptr && *home != '\0') {
    candidates.push_back(std::filesystem::path(home) / "lsl_api" / "lsl_api.cfg");
  }
  candidates.emplace_back("/etc/lsl_api/lsl_api.cfg");
  for (const auto& c : candidates) {
    std::error_code ignored;
    if (std::filesystem::is_regular_file(c, ignored)) return load_lsl_config(c);
  }
  return {};
}

LslConfig loopback_lsl_config() {
  LslConfig c;
  c.scope = LslScope::machine;
  c.addresses_override = {"127.0.0.1"};
  c.known_peers = {"127.0.0.1"};
  c.interfaces = {"127.0.0.1"};
  c.origin = "(loopback)";
  return c;
}

}  // namespace dnfkit::lsl
