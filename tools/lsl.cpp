// `dnfkit lsl list`: the Lab Streaming Layer streams this machine can see,
// as LabRecorder lists them (name, type, channels, rate, host, source_id),
// found with dnfkit's own resolver on the scope of liblsl's configuration
// file ($LSLAPICFG, ./lsl_api.cfg, ~/lsl_api/lsl_api.cfg, /etc/lsl_api/).

#include <algorithm>
#include <cstdio>
#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "commands.hpp"
#include "dnfkit/lsl/config.hpp"
#include "dnfkit/lsl/resolver.hpp"

namespace dnfkit::tools {
namespace {

struct LslListOptions {
  double timeout = 2.0;
  std::string query;  // empty: this session's streams
  std::string config;
  bool json = false;
};

std::string rate_text(double rate) {
  if (rate == 0) return "irregular";
  char text[32];
  std::snprintf(text, sizeof text, "%g", rate);
  return text;
}

int run_lsl_list(const LslListOptions& o) {
  const auto config = o.config.empty() ? lsl::load_lsl_config() : lsl::load_lsl_config(o.config);
  const lsl::LslResolver resolver(config);
  const auto query = o.query.empty() ? resolver.session_query() : o.query;
  const auto streams = resolver.resolve(query, o.timeout);
  const std::string where = "scope " + std::string(lsl::to_string(config.scope)) +
                            (config.origin.empty() ? ", liblsl's defaults" : ", " + config.origin);
  if (o.json) {
    auto out = nlohmann::json::array();
    for (const auto& s : streams) {
      const auto& i = s.info;
      out.push_back({{"name", i.name}, {"type", i.type}, {"channel_count", i.channel_count},
                     {"nominal_srate", i.nominal_srate}, {"channel_format", lsl::to_string(i.channel_format)},
                     {"hostname", i.hostname}, {"source_id", i.source_id}, {"session_id", i.session_id}, {"uid", i.uid},
                     {"address", i.v4address}, {"data_port", i.v4data_port}, {"service_port", i.v4service_port}});
    }
    std::cout << out.dump(2) << '\n';
    return 0;
  }
  if (streams.empty()) {
    std::cout << "no LSL stream answered " << (query.empty() ? "(every stream)" : query) << " within " << o.timeout << " s ("
              << where << ")\n";
    return 0;
  }
  // A table with columns as wide as their widest entry.
  std::vector<std::vector<std::string>> rows{{"name", "type", "channels", "rate (Hz)", "format", "host", "source_id", "address"}};
  for (const auto& s : streams) {
    const auto& i = s.info;
    rows.push_back({i.name, i.type, std::to_string(i.channel_count), rate_text(i.nominal_srate),
                    std::string(lsl::to_string(i.channel_format)), i.hostname, i.source_id,
                    i.v4address + ":" + std::to_string(i.v4data_port)});
  }
  std::vector<std::size_t> width(rows[0].size(), 0);
  for (const auto& r : rows) {
    for (std::size_t c = 0; c < r.size(); ++c) width[c] = std::max(width[c], r[c].size());
  }
  for (const auto& r : rows) {
    std::string line;
    for (std::size_t c = 0; c < r.size(); ++c) {
      line += r[c];
      if (c + 1 < r.size()) line += std::string(width[c] - r[c].size() + 2, ' ');
    }
    std::cout << line << '\n';
  }
  std::cout << streams.size() << (streams.size() == 1 ? " stream" : " streams") << " (" << where << ")\n";
  return 0;
}

}  // namespace

Action add_lsl_command(CLI::App& app) {
  auto o = std::make_shared<LslListOptions>();
  auto* cmd = app.add_subcommand("lsl", "Lab Streaming Layer: the streams on the network");
  cmd->require_subcommand(1);
  auto* list = cmd->add_subcommand("list", "List the LSL streams this machine can see (as LabRecorder does)");
  list->add_option("--timeout", o->timeout, "Seconds to wait for answers (default 2)")->check(CLI::PositiveNumber);
  list->add_option("--query", o->query,
                   "Only streams matching this query, e.g. \"type='EEG'\" (default: this session's streams, "
                   "session_id='<SessionID>')");
  list->add_option("--lsl-config", o->config, "An lsl_api.cfg (default: $LSLAPICFG, then liblsl's places)")
      ->check(CLI::ExistingFile);
  list->add_flag("--json", o->json, "JSON instead of a table (with uid, session and ports)");
  return [o, list] { return list->parsed() ? run_lsl_list(*o) : 1; };
}

}  // namespace dnfkit::tools
