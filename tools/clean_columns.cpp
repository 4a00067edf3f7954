// `dnfkit clean`'s columns: those of an input a run cleans (by the column
// flags or a [[channel]]'s names), and how the files it writes name theirs
// and note their events and bridged gaps.

#include <algorithm>
#include <filesystem>
#include <span>
#include <string>
#include <vector>

#include "clean_parts.hpp"
#include "dnfkit/io/live_recorder.hpp"

namespace dnfkit::tools {
namespace {

namespace fs = std::filesystem;

// A column flag's value: a 1-based number as given (channel() names one
// that does not exist), else a label of the input (--signal-column Cz).
std::size_t column_given(const std::string& spec, const io::Recording& in, const std::string& where) {
  if (!spec.empty() && spec.size() < 10 && std::all_of(spec.begin(), spec.end(), [](char c) { return c >= '0' && c <= '9'; })) {
    return static_cast<std::size_t>(std::stoul(spec));
  }
  return pipeline::find_channel(in.labels, spec, where) + 1;
}

}  // namespace

std::size_t named_trigger_column(const CleanOptions& o, const io::Recording& in) {
  if (o.trigger_column) return column_given(*o.trigger_column, in, "--trigger-column");
  if (!o.trigger_name) return 0;
  return pipeline::find_channel(in.labels, *o.trigger_name, o.config_file + ": stream.trigger") + 1;
}

Columns columns_for(const CleanOptions& o, const fs::path& input, const io::Recording& in) {
  if (o.selected && !o.signal_column && o.reference_columns.empty()) {
    const std::string where = o.config_file + ": channel '" + o.selected->label + "' of " + input.string();
    Columns c{pipeline::find_channel(in.labels, o.selected->signal, where + ": signal") + 1, named_trigger_column(o, in), {}};
    for (const auto& r : o.selected->references) {
      c.references.push_back(pipeline::find_channel(in.labels, r, where + ": reference") + 1);
    }
    return c;
  }
  // The data sets: 1 sample index, 2 signal, 3 reference, 4 trigger. Audio
  // and EDF carry no index column: 1 signal, 2 reference, triggers from
  // annotations.
  const bool text = io::file_kind(input) == io::FileKind::text;
  const std::string where = input.string() + ": ";
  Columns c{o.signal_column ? column_given(*o.signal_column, in, where + "--signal-column") : (text ? 2u : 1u),
            o.trigger_column ? column_given(*o.trigger_column, in, where + "--trigger-column") : (text ? 4u : 0u), {}};
  for (const auto& r : o.reference_columns) c.references.push_back(column_given(r, in, where + "--reference-column"));
  if (c.references.empty()) c.references = {text ? 3u : 2u};
  return c;
}

const std::vector<double>& channel(const io::Recording& r, std::size_t one_based, const char* role,
                                   const fs::path& file) {
  if (one_based == 0 || one_based > r.channels.size()) {
    throw std::runtime_error(file.string() + ": " + role + " column " + std::to_string(one_based) +
                             " does not exist (the file has " + std::to_string(r.channels.size()) + ")");
  }
  return r.channels[one_based - 1];
}

std::vector<double> trigger_of(const io::Recording& in, std::size_t column, const fs::path& input) {
  if (column > 0) return channel(in, column, "trigger", input);
  std::vector<double> trigger(in.samples(), 0.0);
  for (const auto& e : in.events) {
    if (e.sample < trigger.size() && !pipeline::is_link_note(e.text)) trigger[e.sample] = 1.0;
  }
  return trigger;
}

ChannelNaming naming_for(const io::Recording& in, const Columns& cols) {
  // A column that is not there is named by channel() before anything is written.
  const auto label = [&](std::size_t one_based) {
    return one_based >= 1 && one_based <= in.labels.size() ? in.labels[one_based - 1] : "channel" + std::to_string(one_based);
  };
  ChannelNaming n;
  n.prefix = label(cols.signal);
  n.signal_unit = in.unit(cols.signal - 1);
  const auto& ref = label(cols.references.front());
  n.reference_unit = in.unit(cols.references.front() - 1);
  const bool clashes = ref == n.prefix || ref == pipeline::time_label || ref == dnf::trigger_column ||
                       (ref.size() > n.prefix.size() && ref.starts_with(n.prefix + "_"));
  if (!clashes) n.reference = ref;
  if (cols.trigger > 0) {
    n.trigger_label = label(cols.trigger);
    // Text tables carry no units: a trigger column there is a count.
    if (!in.units.empty()) n.trigger_unit = in.unit(cols.trigger - 1);
  }
  return n;
}

std::vector<io::Event> output_events(const io::Recording& in, const ChannelNaming& naming,
                                     std::vector<io::Event> chain_events, std::size_t delay, std::size_t rows) {
  if (!naming.trigger_label.empty()) {
    for (auto& e : chain_events) e.text = naming.trigger_label;
    return chain_events;
  }
  std::vector<io::Event> events;
  for (const auto& e : in.events) {
    if (!pipeline::is_link_note(e.text) && e.sample + delay < rows) events.push_back({e.sample + delay, e.text});
  }
  return events;
}

std::vector<io::Event> gap_notes(std::span<const pipeline::LinkGap> gaps, const std::string& reason) {
  std::vector<io::Event> notes;
  for (const auto& g : gaps) notes.push_back({g.first, io::gap_annotation(g.count, reason, true)});
  return notes;
}

void add_gaps(std::vector<pipeline::LinkGap>& into, std::span<const pipeline::LinkGap> gaps, std::size_t offset) {
  for (auto g : gaps) {
    g.first += offset;
    into.push_back(g);
  }
  std::sort(into.begin(), into.end(), [](const auto& a, const auto& b) { return a.first < b.first; });
  std::vector<pipeline::LinkGap> runs;
  for (const auto& g : into) {
    if (!runs.empty() && runs.back().first + runs.back().count >= g.first) {
      runs.back().count = std::max(runs.back().count, g.first + g.count - runs.back().first);
    } else {
      runs.push_back(g);
    }
  }
  into = std::move(runs);
}

void add_events(std::vector<io::Event>& events, const std::vector<io::Event>& notes) {
  events.insert(events.end(), notes.begin(), notes.end());
  std::stable_sort(events.begin(), events.end(), [](const io::Event& a, const io::Event& b) { return a.sample < b.sample; });
}

}  // namespace dnfkit::tools
