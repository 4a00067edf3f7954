#include "dnfkit/pipeline/chain.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>

#include "dnfkit/io/atomic_file.hpp"
#include "dnfkit/io/live_recorder.hpp"

namespace dnfkit::pipeline {
namespace {

constexpr std::int64_t chain_format = 1;

CleanedRecording run_chain(dnf::NoiseCanceller& chain, std::span<const double> signal,
                           std::span<const std::span<const double>> references, std::span<const double> trigger,
                           const ProgressCallback& progress, std::span<const LinkGap> gaps, std::size_t before,
                           dsp::TriggerOnsets& trigger_onsets, std::size_t& bridged, bool distances) {
  const std::size_t n = signal.size(), layers = chain.dnf().layers();
  if (references.size() != chain.config().dnf.references) {
    throw std::invalid_argument("clean: " + std::to_string(references.size()) + " references given to a chain of " +
                                std::to_string(chain.config().dnf.references));
  }
  bool lengths = trigger.size() == n;
  for (const auto& r : references) lengths = lengths && r.size() == n;
  if (!lengths) {
    throw std::invalid_argument(references.size() == 1 ? "clean: signal, reference and trigger differ in length"
                                                       : "clean: signal, references and trigger differ in length");
  }
  const double fs = chain.config().fs;
  const auto& columns = chain.columns();
  CleanedRecording r;
  auto& out = r.output;
  out.fs = fs;
  out.labels = {std::string(time_label)};
  out.labels.insert(out.labels.end(), columns.begin(), columns.end());
  // Appended row by row: no zero-filled copy of every column first.
  out.channels.resize(out.labels.size());
  for (auto& column : out.channels) column.reserve(n);
  if (distances) r.distances.resize(layers);
  const auto distance_step = std::max<std::size_t>(1, static_cast<std::size_t>(fs / 10));
  const std::size_t trigger_index = chain.trigger_index();
  std::vector<double> refs(references.size());
  std::size_t next_gap = 0;
  double net_power = 0.0, wiener_power = 0.0, remover_power = 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    while (next_gap < gaps.size() && gaps[next_gap].first + gaps[next_gap].count <= i) ++next_gap;
    const LinkGap* gap = next_gap < gaps.size() && gaps[next_gap].first <= i ? &gaps[next_gap] : nullptr;
    out.channels[0].push_back(static_cast<double>(before + i) / fs);
    if (gap && !gap->bridged) {
      if (i == gap->first) chain.restart();
      for (std::size_t c = 0; c < columns.size(); ++c) out.channels[c + 1].push_back(std::nan(""));
      continue;
    }
    bool finite = std::isfinite(signal[i]);
    for (std::size_t k = 0; k < refs.size(); ++k) {
      refs[k] = references[k][i];
      finite = finite && std::isfinite(refs[k]);
    }
    // A lost instant of the input, bridged as a short gap of the link: the
    // pre-filters would otherwise start again from rest against the
    // electrode's offset.
    if (!gap && !finite) {
      auto& lost = r.nonfinite_gaps;
      if (!lost.empty() && lost.back().first + lost.back().count == i) {
        ++lost.back().count;
      } else {
        lost.push_back({i, 1, true});
      }
      ++bridged;
    }
    const auto row = gap || !finite ? chain.bridge(trigger[i]) : chain.process(signal[i], refs, trigger[i]);
    for (std::size_t c = 0; c < columns.size(); ++c) out.channels[c + 1].push_back(row[c]);
    // A diagnostic, with the weight distances (dnfkit quality), not for every run.
    if (const double y = chain.dnf().remover(); distances && std::isfinite(y)) {
      net_power += chain.dnf().net_remover() * chain.dnf().net_remover();
      wiener_power += chain.dnf().wiener_remover() * chain.dnf().wiener_remover();
      remover_power += y * y;
    }
    // The trigger's code carries over from the last call: a pulse across
    // two chunks is one event.
    if (trigger_onsets.onset(row[trigger_index])) out.events.push_back({i, "trigger"});
    if (distances && (before + i) % distance_step == 0) {
      r.distance_times.push_back(static_cast<double>(before + i) / fs);
      for (std::size_t l = 0; l < layers; ++l) r.distances[l].push_back(chain.dnf().weight_distance(l));
    }
    if (progress && ((i & 1023) == 0 || i + 1 == n)) progress(i + 1, n);
  }
  r.delay = chain.delay();
  r.divergences = chain.dnf().divergence_events();
  r.nonfinite = bridged + chain.dnf().nonfinite_events() + chain.nonfinite_events();
  r.guard = chain.guard();
  r.net_share = remover_power > 0.0 ? std::sqrt(net_power / remover_power) : 0.0;
  r.wiener_share = remover_power > 0.0 ? std::sqrt(wiener_power / remover_power) : 0.0;
  return r;
}

toml::array weights_array(std::span<const double> w) {
  toml::array a;
  for (const double v : w) a.push_back(v);
  return a;
}

// The array `name` of `table`; `key` names it in messages.
std::vector<double> read_weights(const toml::table& table, const TomlReader& reader, const std::string& key,
                                 std::string_view name) {
  const auto* a = table.get_as<toml::array>(name);
  if (!a) reader.fail(table.get(name), key, "missing: an array of numbers");
  std::vector<double> w;
  for (const auto& v : *a) {
    const auto* f = v.as_floating_point();
    if (!f) reader.fail(&v, key, "expected numbers, got " + describe(v));
    w.push_back(f->get());
  }
  return w;
}

}  // namespace

Chain::Chain(const ChainConfig& config) : config_(config), chain_(config.canceller, config.single_precision) {}

CleanedRecording Chain::run(std::span<const double> signal, std::span<const double> reference,
                            std::span<const double> trigger, const ProgressCallback& progress,
                            std::span<const LinkGap> gaps) {
  const std::span<const double> references[] = {reference};
  return run(signal, references, trigger, progress, gaps);
}

CleanedRecording Chain::run(std::span<const double> signal, std::span<const std::span<const double>> references,
                            std::span<const double> trigger, const ProgressCallback& progress,
                            std::span<const LinkGap> gaps) {
  auto r = run_chain(chain_, signal, references, trigger, progress, gaps, samples_, trigger_onsets_, bridged_,
                    weight_distances_);
  samples_ += signal.size();
  return r;
}

std::vector<LinkGap> link_gaps(const io::Recording& recording) {
  std::vector<LinkGap> gaps;
  for (const auto& e : recording.events) {
    if (const auto note = io::parse_gap_annotation(e.text)) {
      gaps.push_back({e.sample, static_cast<std::size_t>(note->count), note->bridged});
    }
  }
  std::sort(gaps.begin(), gaps.end(), [](const LinkGap& a, const LinkGap& b) { return a.first < b.first; });
  return gaps;
}

bool is_link_note(std::string_view annotation) { return io::is_recorder_note(annotation); }

toml::table Chain::tables_of(const dnf::NoiseCanceller& chain) {
  const auto& canceller = chain.config();
  auto root = chain_table(ChainConfig{canceller, chain.single_precision()});
  toml::table head{{"format", chain_format}, {"fs", canceller.fs}};
  if (canceller.dnf.references != 1) {
    head.insert_or_assign("references", static_cast<std::int64_t>(canceller.dnf.references));
  }
  std::ostringstream dnf_text;
  chain.dnf().save(dnf_text);
  toml::table state{{"dnf", dnf_text.str()}};
  for (std::size_t b = 0; b < chain.baselines().size(); ++b) {
    const auto saved = chain.baseline_state(b);
    if (saved.empty()) continue;
    const std::string name(chain.baselines()[b]->name);
    // One array of weights is written as the array itself (the LMS and
    // NLMS entries of every chain file so far); more as a table of arrays.
    if (saved.size() == 1 && saved[0].first == "weights") {
      state.insert_or_assign(name, weights_array(saved[0].second));
    } else {
      toml::table t;
      for (const auto& [key, values] : saved) t.insert_or_assign(key, weights_array(values));
      state.insert_or_assign(name, std::move(t));
    }
  }
  root.insert_or_assign("chain", std::move(head));
  root.insert_or_assign("state", std::move(state));
  return root;
}

void Chain::save(const std::filesystem::path& file) const {
  io::AtomicFile out(file);
  out.stream() << "# dnfkit chain: the settings that ran, the trained DNF and the baselines' weights\n"
               << toml::toml_formatter(tables_of(chain_)) << '\n';
  out.commit();
}

Chain Chain::from_tables(const toml::table& root, const TomlReader& reader, std::string_view where) {
  const std::string prefix(where);
  const auto* head = reader.table(root, where, "chain");
  if (!head) reader.fail(&root, prefix + "chain", "missing: not a dnfkit chain file (saved by `dnfkit clean --save-chain`)");
  reader.only(*head, prefix + "chain.", {"format", "fs", "references"});
  if (reader.count(*head, prefix + "chain.", "format") != static_cast<std::uint64_t>(chain_format)) {
    reader.fail(head->get("format"), prefix + "chain.format", "expected " + std::to_string(chain_format));
  }
  const auto fs = reader.number(*head, prefix + "chain.", "fs");
  if (!fs) reader.fail(head, prefix + "chain.fs", "missing (the sampling rate the chain ran at)");
  const auto references = reader.count(*head, prefix + "chain.", "references", 1).value_or(1);
  ChainSettings settings;
  settings.read(root, reader, where);
  ChainConfig config;
  try {
    config = settings.resolve(*fs, references);
  } catch (const std::exception& e) {
    throw std::runtime_error(reader.file() + ": " + prefix + e.what());
  }
  const auto* state = reader.table(root, where, "state");
  if (!state) reader.fail(&root, prefix + "state", "missing (the trained DNF and the baselines' weights)");
  // "running": a live chain's running state (pipeline/channels.hpp), which a
  // chain loaded to clean another recording does not use.
  std::vector<std::string_view> keys{"dnf", "running"};
  for (const auto* t : dnf::baseline_types()) keys.push_back(t->name);
  reader.only(*state, prefix + "state.", keys);
  const auto dnf_text = reader.string(*state, prefix + "state.", "dnf");
  if (!dnf_text) reader.fail(state, prefix + "state.dnf", "missing (the trained DNF)");
  Chain chain(config);
  std::vector<dnf::CancellerState> baseline_states;
  for (const auto* t : chain.chain_.baselines()) {
    const std::string name(t->name), key = prefix + "state." + name;
    dnf::CancellerState saved;
    if (const auto* node = state->get(name)) {
      if (node->is_array()) {
        saved.emplace_back("weights", read_weights(*state, reader, key, name));
      } else if (const auto* table = node->as_table()) {
        for (const auto& [k, v] : *table) saved.emplace_back(std::string(k.str()), read_weights(*table, reader, key + "." + std::string(k.str()), k.str()));
      } else {
        reader.fail(node, key, "expected an array or a table of arrays, got " + describe(*node));
      }
    }
    baseline_states.push_back(std::move(saved));
  }
  try {
    std::istringstream in(*dnf_text);
    auto dnf = dnf::PrecisionAwareDnf::load(in, config.single_precision);
    if (!(dnf.config() == config.canceller.dnf)) {
      throw std::runtime_error("the saved DNF's settings differ from the file's [dnf] section");
    }
    chain.chain_.restore(std::move(dnf), baseline_states);
  } catch (const std::exception& e) {
    throw std::runtime_error(reader.file() + ": " + prefix + "state: " + e.what());
  }
  return chain;
}

Chain Chain::load(const std::filesystem::path& file) {
  const auto root = TomlReader::parse_file(file);
  const TomlReader reader(file.string());
  reader.only(root, "", with_chain_sections({"chain", "state"}));
  return from_tables(root, reader, "");
}

CleanedRecording clean(const ChainConfig& config, std::span<const double> signal, std::span<const double> reference,
                       std::span<const double> trigger) {
  Chain chain(config);
  return chain.run(signal, reference, trigger);
}

const std::vector<double>& column(const io::Recording& output, std::string_view label) {
  const auto it = std::find(output.labels.begin(), output.labels.end(), label);
  if (it == output.labels.end()) throw std::runtime_error("no column '" + std::string(label) + "'");
  return output.channels[static_cast<std::size_t>(it - output.labels.begin())];
}

std::vector<std::string> labels_of(std::span<const std::string_view> columns) {
  return {columns.begin(), columns.end()};
}

}  // namespace dnfkit::pipeline
