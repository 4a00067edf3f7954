#include "dnfkit/pipeline/channels.hpp"

#include <algorithm>
#include <bit>
#include <cstdint>
#include <exception>
#include <optional>
#include <set>
#include <stdexcept>
#include <thread>

#include "dnfkit/dnf/worker_pool.hpp"
#include "dnfkit/dsp/format.hpp"
#include "dnfkit/io/atomic_file.hpp"

namespace dnfkit::pipeline {
namespace {

constexpr std::int64_t chains_format = 1;

std::vector<std::string> references_of(const toml::table& channel, const TomlReader& r, const std::string& where) {
  std::vector<std::string> names;
  if (const auto* list = channel.get("reference"); list && list->is_array()) {
    for (const auto& item : *list->as_array()) {
      const auto* name = item.as_string();
      if (!name || name->get().empty()) {
        r.fail(&item, where + "reference", "expected source channel names, got " + describe(item));
      }
      names.push_back(name->get());
    }
    if (names.empty()) r.fail(list, where + "reference", "an empty list (give at least one source channel)");
  } else if (auto one = r.string(channel, where, "reference"); one && !one->empty()) {
    names.push_back(*one);
  }
  return names;
}

}  // namespace

std::vector<ChannelSpec> read_channel_specs(const toml::table& root, const TomlReader& r, const ChainSettings& given) {
  const auto* channels = root["channel"].as_array();
  if (!channels || channels->empty()) {
    r.fail(root.get("channel"), "channel", "missing: at least one [[channel]] with signal and reference");
  }
  std::vector<ChannelSpec> specs;
  std::set<std::string> labels;
  for (std::size_t i = 0; i < channels->size(); ++i) {
    const auto* ch = (*channels)[i].as_table();
    const std::string where = "channel[" + std::to_string(i) + "].";
    if (!ch) r.fail(&(*channels)[i], where.substr(0, where.size() - 1), "must be a table");
    r.only(*ch, where, with_chain_sections(channel_keys));
    ChannelSpec spec;
    spec.signal = r.string(*ch, where, "signal").value_or("");
    spec.references = references_of(*ch, r, where);
    if (spec.signal.empty()) r.fail(ch, where + "signal", "missing (a source channel, e.g. \"ch1\")");
    if (spec.references.empty()) r.fail(ch, where + "reference", "missing (a source channel, e.g. \"ch2\")");
    spec.label = channel_label(*ch, r, where);
    if (!labels.insert(spec.label).second) r.fail(ch->get("label"), where + "label", "'" + spec.label + "' is used twice");
    spec.unit = r.string(*ch, where, "unit").value_or("V");
    spec.settings = given;
    spec.settings.read(*ch, r, where);
    spec.settings.read(root, r);
    specs.push_back(std::move(spec));
  }
  return specs;
}

std::size_t find_channel(std::span<const std::string> labels, std::string_view name, std::string_view where) {
  if (const auto it = std::find(labels.begin(), labels.end(), name); it != labels.end()) {
    return static_cast<std::size_t>(it - labels.begin());
  }
  // A number only when it is all digits: "3x" is a name that is missing.
  if (!name.empty() && name.size() < 10 && std::all_of(name.begin(), name.end(), [](char c) { return c >= '0' && c <= '9'; })) {
    const auto n = std::stoul(std::string(name));
    if (n >= 1 && n <= labels.size()) return n - 1;
  }
  std::string known;
  for (const auto& l : labels) known += (known.empty() ? "" : ", ") + l;
  throw std::runtime_error(std::string(where) + ": no source channel '" + std::string(name) + "' (the source has " +
                           known + ", or 1.." + std::to_string(labels.size()) + ")");
}

std::vector<std::string> output_labels(std::span<const std::string> chain_columns, std::string_view prefix,
                                       std::string_view reference) {
  const std::string p(prefix);
  std::vector<std::string> labels;
  for (const auto& c : chain_columns) {
    if (c == time_label || c == dnf::trigger_column) {
      labels.push_back(c);
    } else if (c == dnf::signal_column) {
      labels.push_back(p);
    } else if (c == dnf::reference_column) {
      labels.push_back(reference.empty() ? p + "_" + c : std::string(reference));
    } else {
      labels.push_back(p + "_" + c);
    }
  }
  return labels;
}

std::vector<ChainColumn> chain_columns_in(std::span<const std::string> labels, std::string_view prefix) {
  const auto index_of = [&](std::string_view label) -> std::optional<std::size_t> {
    const auto it = std::find(labels.begin(), labels.end(), label);
    if (it == labels.end()) return std::nullopt;
    return static_cast<std::size_t>(it - labels.begin());
  };
  // The channels there: every P whose P_dnf is a label.
  const std::string dnf_suffix = "_" + std::string(dnf::dnf_column);
  std::vector<std::string> channels;
  for (const auto& l : labels) {
    if (l.size() > dnf_suffix.size() && l.ends_with(dnf_suffix)) channels.push_back(l.substr(0, l.size() - dnf_suffix.size()));
  }
  std::vector<ChainColumn> found;
  const auto add = [&](std::string_view column, std::string_view label) {
    if (const auto i = index_of(label)) found.push_back({std::string(column), *i});
  };
  const auto named = [&] {
    std::string s;
    for (const auto& c : channels) s += (s.empty() ? "" : ", ") + c;
    return s;
  };
  if (prefix.empty() && index_of(dnf::dnf_column)) {
    // The chain's own labels.
    for (std::size_t i = 0; i < labels.size(); ++i) found.push_back({labels[i], i});
    return found;
  }
  std::string p(prefix);
  if (p.empty()) {
    if (channels.size() != 1) {
      throw std::runtime_error(channels.empty() ? std::string("no cleaned channel (no column named dnf or CHANNEL_dnf)")
                                                : "cleaned channels " + named() + ": name one (--channel)");
    }
    p = channels.front();
  } else if (std::find(channels.begin(), channels.end(), p) == channels.end()) {
    throw std::runtime_error("no cleaned channel '" + p + "' (no column " + p + dnf_suffix + "; the file has " +
                             (channels.empty() ? std::string("none") : named()) + ")");
  }
  add(time_label, time_label);
  add(dnf::trigger_column, dnf::trigger_column);
  add(dnf::signal_column, p);
  std::vector<bool> claimed(labels.size(), false);
  for (const auto& c : channels) {
    if (const auto i = index_of(c)) claimed[*i] = true;
  }
  for (std::size_t i = 0; i < labels.size(); ++i) {
    const auto& l = labels[i];
    if (l == time_label || l == dnf::trigger_column) claimed[i] = true;
    for (const auto& c : channels) {
      if (l.size() > c.size() + 1 && l.starts_with(c) && l[c.size()] == '_') claimed[i] = true;
    }
    if (l.size() > p.size() + 1 && l.starts_with(p) && l[p.size()] == '_') found.push_back({l.substr(p.size() + 1), i});
  }
  const bool has_reference = std::any_of(found.begin(), found.end(), [](const ChainColumn& c) {
    return c.column == dnf::reference_column;
  });
  if (!has_reference && channels.size() == 1 && std::count(claimed.begin(), claimed.end(), false) == 1) {
    found.push_back({std::string(dnf::reference_column),
                     static_cast<std::size_t>(std::find(claimed.begin(), claimed.end(), false) - claimed.begin())});
  }
  return found;
}

std::vector<CleanedRecording> run_channels(std::span<Chain> chains, std::span<const ChannelInputs> inputs,
                                           std::span<const double> trigger, std::span<const LinkGap> gaps,
                                           std::size_t threads) {
  if (chains.size() != inputs.size()) throw std::invalid_argument("run_channels: one input per chain");
  std::vector<CleanedRecording> results(chains.size());
  if (chains.empty()) return results;
  std::vector<double> costs;
  for (const auto& c : chains) costs.push_back(c.canceller().cost());
  if (threads == 0) threads = std::max(1u, std::thread::hardware_concurrency());
  const auto starts = dnf::cost_groups(costs, threads);
  auto group = [&](std::size_t g) {
    for (std::size_t c = starts[g]; c < starts[g + 1]; ++c) {
      results[c] = chains[c].run(inputs[c].signal, inputs[c].references, trigger, {}, gaps);
    }
  };
  if (starts.size() == 2) {
    group(0);
  } else {
    dnf::WorkerPool pool(starts.size() - 1);
    pool.run(group);
  }
  return results;
}

namespace {

// Each double as the 16 hex digits of its bits: exact, and one string
// rather than thousands of TOML numbers.
std::string hex_of(std::span<const double> values) {
  static constexpr char digits[] = "0123456789abcdef";
  std::string text;
  text.reserve(values.size() * 16);
  for (const double v : values) {
    const auto bits = std::bit_cast<std::uint64_t>(v);
    for (int shift = 60; shift >= 0; shift -= 4) text.push_back(digits[(bits >> shift) & 15]);
  }
  return text;
}

std::vector<double> values_of(std::string_view hex, const TomlReader& reader, const toml::node* at, const std::string& key) {
  if (hex.size() % 16 != 0) reader.fail(at, key, "expected 16 hex digits per value");
  std::vector<double> values(hex.size() / 16);
  for (std::size_t i = 0; i < values.size(); ++i) {
    std::uint64_t bits = 0;
    for (std::size_t d = 0; d < 16; ++d) {
      const char c = hex[i * 16 + d];
      const int nibble = c >= '0' && c <= '9' ? c - '0' : c >= 'a' && c <= 'f' ? c - 'a' + 10 : -1;
      if (nibble < 0) reader.fail(at, key, "'" + std::string(1, c) + "' is not a hex digit");
      bits = (bits << 4) | static_cast<std::uint64_t>(nibble);
    }
    values[i] = std::bit_cast<double>(bits);
  }
  return values;
}

}  // namespace

void save_chains(const std::filesystem::path& file, std::span<const std::string> labels,
                 std::span<const dnf::NoiseCanceller* const> chains, bool running) {
  if (labels.size() != chains.size()) throw std::invalid_argument("save_chains: one label per chain");
  toml::array channels;
  for (std::size_t i = 0; i < chains.size(); ++i) {
    auto t = Chain::tables_of(*chains[i]);
    t.insert_or_assign("label", labels[i]);
    if (running) t["state"].as_table()->insert_or_assign("running", hex_of(chains[i]->running_state()));
    channels.push_back(std::move(t));
  }
  toml::table root{{"chains", toml::table{{"format", chains_format}}}, {"channel", std::move(channels)}};
  io::AtomicFile out(file);
  out.stream() << "# dnfkit chains: per channel the settings that ran, the trained DNF and the baselines' weights\n"
               << toml::toml_formatter(root) << '\n';
  out.commit();
}

std::vector<LabelledChain> load_chains(const std::filesystem::path& file) {
  const auto root = TomlReader::parse_file(file);
  const TomlReader reader(file.string());
  reader.only(root, "", {"chains", "channel"});
  const auto* head = reader.table(root, "", "chains");
  if (!head) reader.fail(&root, "chains", "missing: not a dnfkit chains file (saved by `dnfkit clean --save-chain` of several channels or dnfkitd)");
  reader.only(*head, "chains.", {"format"});
  if (reader.count(*head, "chains.", "format") != static_cast<std::uint64_t>(chains_format)) {
    reader.fail(head->get("format"), "chains.format", "expected " + std::to_string(chains_format));
  }
  const auto* channels = root["channel"].as_array();
  if (!channels || channels->empty()) reader.fail(root.get("channel"), "channel", "missing: no [[channel]] chain");
  std::vector<LabelledChain> out;
  std::set<std::string> labels;
  for (std::size_t i = 0; i < channels->size(); ++i) {
    const auto* ch = (*channels)[i].as_table();
    const std::string where = "channel[" + std::to_string(i) + "].";
    if (!ch) reader.fail(&(*channels)[i], where.substr(0, where.size() - 1), "must be a table");
    reader.only(*ch, where, with_chain_sections({"label", "chain", "state"}));
    auto label = reader.string(*ch, where, "label");
    if (!label || label->empty()) reader.fail(ch, where + "label", "missing (the channel's name)");
    if (!labels.insert(*label).second) reader.fail(ch->get("label"), where + "label", "'" + *label + "' is used twice");
    LabelledChain loaded{*label, Chain::from_tables(*ch, reader, where), {}};
    const auto* state = (*ch)["state"].as_table();
    if (const auto* running = state->get("running")) {
      const auto* hex = running->as_string();
      if (!hex) reader.fail(running, where + "state.running", "expected a string of hex digits, got " + describe(*running));
      loaded.running = values_of(hex->get(), reader, running, where + "state.running");
    }
    out.push_back(std::move(loaded));
  }
  return out;
}

void check_chain_fits(const Chain& chain, std::string_view where, double fs, std::size_t references,
                      std::string_view input) {
  const auto& c = chain.config().canceller;
  if (c.fs != fs) {
    throw std::runtime_error(std::string(where) + ": the chain ran at " + dsp::format_number(c.fs) + " Hz, " + std::string(input) +
                             " is at " + dsp::format_number(fs) + " Hz");
  }
  if (c.dnf.references != references) {
    throw std::runtime_error(std::string(where) + ": the chain takes " + std::to_string(c.dnf.references) +
                             " reference(s), " + std::to_string(references) + " given");
  }
}

std::vector<LabelledChain> load_chains_for(const std::filesystem::path& file, std::span<const ChannelSpec> specs,
                                           double fs, std::string_view input) {
  auto loaded = load_chains(file);
  std::vector<LabelledChain> out;
  for (const auto& spec : specs) {
    const auto it = std::find_if(loaded.begin(), loaded.end(), [&](const auto& l) { return l.label == spec.label; });
    if (it == loaded.end()) throw std::runtime_error(file.string() + ": no chain for the channel '" + spec.label + "'");
    const std::string where = file.string() + " [" + spec.label + "]";
    spec.settings.check_matches(it->chain.config(), where);
    check_chain_fits(it->chain, where, fs, spec.references.size(), input);
    out.push_back(std::move(*it));
  }
  return out;
}

}  // namespace dnfkit::pipeline
