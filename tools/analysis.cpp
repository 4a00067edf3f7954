#include "analysis.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <stdexcept>

#include "dnfkit/dnf/noise_canceller.hpp"
#include "dnfkit/pipeline/chain.hpp"
#include "dnfkit/pipeline/channels.hpp"
#include "dnfkit/dsp/format.hpp"
#include "dnfkit/io/atomic_file.hpp"

namespace dnfkit::tools {

using dsp::format_number;

// The writer's label of the time column is the one the reader infers a rate from.
static_assert(pipeline::time_label == io::time_column_label);

LoadedRecording load_recording(const std::filesystem::path& file, std::optional<double> fs, const io::ReadOptions& read) {
  LoadedRecording r{file, io::read_recording(file, read), 0.0};
  if (r.data.fs > 0) {
    if (fs && std::abs(*fs - r.data.fs) > 1e-9) {
      throw std::runtime_error(file.string() + ": --fs " + format_number(*fs) + " contradicts the file's " +
                               format_number(r.data.fs) + " Hz");
    }
    r.fs = r.data.fs;
  } else if (fs) {
    check_time_column_rate(file, *fs, r.data.time_column_fs);
    r.fs = *fs;
  } else if (r.data.time_column_fs) {
    r.fs = *r.data.time_column_fs;
  } else if (!r.data.time_column_problem.empty()) {
    throw std::runtime_error(r.data.time_column_problem + ": pass --fs");
  } else {
    throw std::runtime_error(file.string() +
                             ": the file does not give its sampling rate (no rate in its header, no 'time' column): "
                             "pass --fs");
  }
  return r;
}

// The tolerance of io::infer_rate_from_time_column, for --fs against its rate.
constexpr double kTimeStepTolerance = 0.01;

void check_time_column_rate(const std::filesystem::path& file, double fs, std::optional<double> time_column_fs) {
  if (!time_column_fs || std::abs(fs - *time_column_fs) <= kTimeStepTolerance * *time_column_fs) return;
  throw std::runtime_error(file.string() + ": --fs " + format_number(fs) + " contradicts its time column's " +
                           format_number(*time_column_fs) + " Hz (leave --fs out to take the time column's rate)");
}

std::size_t column_index(const LoadedRecording& r, const std::string& spec, const char* role) {
  const auto& labels = r.data.labels;
  if (const auto it = std::find(labels.begin(), labels.end(), spec); it != labels.end()) {
    return static_cast<std::size_t>(it - labels.begin());
  }
  std::size_t number = 0;
  const auto [end, ec] = std::from_chars(spec.data(), spec.data() + spec.size(), number);
  if (ec == std::errc() && end == spec.data() + spec.size() && number >= 1 && number <= r.data.channels.size()) {
    return number - 1;
  }
  std::string why;
  try {
    for (const auto& c : pipeline::chain_columns_in(labels, r.channel)) {
      if (c.column == spec) return c.index;
    }
  } catch (const std::runtime_error& e) {
    why = std::string("; ") + e.what();
  }
  std::string known;
  for (std::size_t i = 0; i < labels.size(); ++i) known += (i ? ", " : "") + labels[i];
  throw std::runtime_error(r.file.string() + ": no " + role + " column '" + spec + "' (columns 1.." +
                           std::to_string(r.data.channels.size()) + ": " + known + ")" + why);
}

io::Recording with_chain_labels(LoadedRecording r) {
  io::Recording out = std::move(r.data);
  out.fs = r.fs;
  std::vector<pipeline::ChainColumn> columns;
  try {
    columns = pipeline::chain_columns_in(out.labels, r.channel);
  } catch (const std::runtime_error& e) {
    throw std::runtime_error(r.file.string() + ": " + e.what());
  }
  for (const auto& c : columns) out.labels[c.index] = c.column;
  if (std::find(out.labels.begin(), out.labels.end(), pipeline::time_label) == out.labels.end()) {
    std::vector<double> time(out.samples());
    for (std::size_t i = 0; i < time.size(); ++i) time[i] = static_cast<double>(i) / r.fs;
    out.labels.insert(out.labels.begin(), std::string(pipeline::time_label));
    out.channels.insert(out.channels.begin(), std::move(time));
    if (!out.units.empty()) out.units.insert(out.units.begin(), "s");
  }
  return out;
}

std::span<const double> finite_column(const LoadedRecording& r, std::size_t index, const char* role) {
  const auto& x = r.data.channels.at(index);
  for (std::size_t i = 0; i < x.size(); ++i) {
    if (!std::isfinite(x[i])) {
      throw std::runtime_error(r.data.where(r.file, i) + ": " + role + " column '" + r.data.labels.at(index) +
                               "' holds " + format_number(x[i]) + "; remove or repair such samples first");
    }
  }
  return x;
}

std::vector<double> trigger_signal(const LoadedRecording& r, const std::optional<std::string>& spec) {
  std::vector<double> trigger;
  std::string what;
  const auto& labels = r.data.labels;
  if (spec || std::find(labels.begin(), labels.end(), "trigger") != labels.end()) {
    const auto index = column_index(r, spec.value_or("trigger"), "trigger");
    const auto x = finite_column(r, index, "trigger");
    trigger.assign(x.begin(), x.end());
    what = "trigger column '" + labels.at(index) + "'";
  } else if (!r.data.events.empty()) {
    trigger.assign(r.data.samples(), 0.0);
    for (const auto& e : r.data.events) {
      if (e.sample < trigger.size()) trigger[e.sample] = 1.0;
    }
    what = "events";
  } else {
    throw std::runtime_error(r.file.string() + ": no trigger: the file has neither a 'trigger' column nor "
                             "events; name one with --trigger-column");
  }
  const auto [lo, hi] = std::minmax_element(trigger.begin(), trigger.end());
  if (trigger.empty() || *lo == *hi) {
    throw std::runtime_error(r.file.string() + ": the " + what + " is constant (" +
                             format_number(trigger.empty() ? 0.0 : *lo) + " throughout): no events to average");
  }
  return trigger;
}

void write_text(const std::string& path, const std::string& text) {
  if (path.empty()) {
    std::fwrite(text.data(), 1, text.size(), stdout);
    return;
  }
  io::AtomicFile out(path);
  out.stream() << text;
  out.commit();
}

std::string two_column_text(const std::string& header, const std::vector<double>& a, const std::vector<double>& b) {
  std::string text = header + "\n";
  char line[64];
  for (std::size_t i = 0; i < a.size() && i < b.size(); ++i) {
    std::snprintf(line, sizeof line, "%.17g\t%.17g\n", a[i], b[i]);
    text += line;
  }
  return text;
}

std::pair<double, double> parse_range(const std::string& text, const char* what) {
  const auto colon = text.find(':');
  double a = 0, b = 0;
  const auto parse = [](std::string_view s, double& v) {
    const auto [end, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
    return ec == std::errc() && end == s.data() + s.size() && std::isfinite(v);
  };
  if (colon == std::string::npos || !parse(std::string_view(text).substr(0, colon), a) ||
      !parse(std::string_view(text).substr(colon + 1), b) || !(a < b)) {
    throw std::runtime_error(std::string(what) + " '" + text + "': expected LOW:HIGH with LOW < HIGH");
  }
  return {a, b};
}

double default_warmup_seconds(double fs) {
  return std::ceil(static_cast<double>(dnf::CancellerConfig::defaults_for(fs).dnf.warmup) / fs);
}

}  // namespace dnfkit::tools
