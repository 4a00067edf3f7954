// `dnfkit bids RAW OUT --config F`: a BIDS dataset's EEG recordings cleaned
// into a BIDS derivatives dataset (docs/bids.md). Each recording is what
// `dnfkit clean` writes for it with the same --config, beside its
// sidecars; a recording whose outputs are there for the same input bytes,
// settings bytes and dnfkit version is skipped, so a second run rewrites
// nothing; the summary is written last, so an interrupted recording is
// cleaned again. Nothing written depends on the machine, the time or the
// number of workers: `dnfkit.bids.clean_dataset` on a Dask cluster runs
// this command per recording (--recording) and writes the same bytes.

#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cctype>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include <nlohmann/json.hpp>

#include "clean.hpp"
#include "commands.hpp"
#include "dnfkit/dsp/format.hpp"
#include "dnfkit/io/atomic_file.hpp"
#include "dnfkit/io/brainvision.hpp"
#include "dnfkit/io/fingerprint.hpp"

namespace dnfkit::tools {
namespace {

namespace fs = std::filesystem;

struct BidsOptions {
  std::string raw, out, config, desc = "dnfkit";
  std::vector<std::string> participants, tasks, sessions, recordings;
  unsigned jobs = 1;
  bool json = false, list = false;
};

/// One EEG recording of the raw dataset.
struct Recording {
  fs::path file;         ///< RAW/sub-01/[ses-1/]eeg/sub-01_task-x_eeg.edf
  fs::path folder;       ///< sub-01/[ses-1/]eeg, relative to RAW
  std::string entities;  ///< sub-01_task-x (the name before _eeg)
  std::map<std::string, std::string> entity;  ///< sub -> 01, task -> x, ...
};

constexpr const char* kEegExtensions[] = {".edf", ".bdf", ".vhdr"};

std::map<std::string, std::string> entities_of(const std::string& name) {
  std::map<std::string, std::string> out;
  std::stringstream parts(name);
  for (std::string part; std::getline(parts, part, '_');) {
    if (const auto dash = part.find('-'); dash != std::string::npos) out[part.substr(0, dash)] = part.substr(dash + 1);
  }
  return out;
}

std::vector<fs::path> sorted_children(const fs::path& folder, const std::string& prefix) {
  std::vector<fs::path> out;
  if (!fs::is_directory(folder)) return out;
  for (const auto& e : fs::directory_iterator(folder)) {
    if (e.is_directory() && e.path().filename().string().starts_with(prefix)) out.push_back(e.path());
  }
  std::sort(out.begin(), out.end());
  return out;
}

bool chosen(const std::vector<std::string>& wanted, const std::string& value) {
  return wanted.empty() || std::find(wanted.begin(), wanted.end(), value) != wanted.end();
}

// sub-*/[ses-*/]eeg/*_eeg.{edf,bdf,vhdr}, in path order, filtered as BIDS
// apps filter (labels without their sub-/ses-/task- prefix).
std::vector<Recording> find_recordings(const BidsOptions& o) {
  const fs::path raw = o.raw;
  std::vector<Recording> out;
  const auto take = [&](const fs::path& eeg) {
    if (!fs::is_directory(eeg)) return;
    std::vector<fs::path> files;
    for (const auto& e : fs::directory_iterator(eeg)) {
      const auto name = e.path().filename().string();
      const auto ext = e.path().extension().string();
      if (e.is_regular_file() && std::find(std::begin(kEegExtensions), std::end(kEegExtensions), ext) != std::end(kEegExtensions) &&
          name.size() > 4 + ext.size() && name.substr(name.size() - ext.size() - 4, 4) == "_eeg") {
        files.push_back(e.path());
      }
    }
    std::sort(files.begin(), files.end());
    for (const auto& f : files) {
      const auto name = f.filename().string();
      Recording r{f, fs::relative(eeg, raw), name.substr(0, name.size() - f.extension().string().size() - 4), {}};
      r.entity = entities_of(r.entities);
      if (!chosen(o.participants, r.entity["sub"]) || !chosen(o.tasks, r.entity["task"]) ||
          (!o.sessions.empty() && !chosen(o.sessions, r.entity["ses"]))) {
        continue;
      }
      if (!o.recordings.empty() &&
          std::find(o.recordings.begin(), o.recordings.end(), fs::relative(f, raw).generic_string()) == o.recordings.end()) {
        continue;
      }
      out.push_back(std::move(r));
    }
  };
  for (const auto& sub : sorted_children(raw, "sub-")) {
    take(sub / "eeg");
    for (const auto& ses : sorted_children(sub, "ses-")) take(ses / "eeg");
  }
  return out;
}

std::string file_bytes(const fs::path& file) {
  std::ifstream in(file, std::ios::binary);
  if (!in) throw std::runtime_error(file.string() + ": cannot read");
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

// The files' bytes' fingerprint, as text: what the skip compares (a change
// of the recording, or of a BrainVision recording's marker or data file).
std::string fingerprint(const std::vector<fs::path>& files) {
  std::uint64_t h = io::kFnv1a64Start;
  for (const auto& f : files) {
    std::ifstream in(f, std::ios::binary);
    if (!in) throw std::runtime_error(f.string() + ": cannot read");
    char block[1 << 16];
    while (in.read(block, sizeof block) || in.gcount() > 0) {
      h = io::fnv1a64(std::string_view(block, static_cast<std::size_t>(in.gcount())), h);
    }
  }
  char text[24];
  std::snprintf(text, sizeof text, "%016llx", static_cast<unsigned long long>(h));
  return text;
}

// The files a recording is made of: a BrainVision header names its data
// and marker files.
std::vector<fs::path> recording_files(const fs::path& file) {
  if (file.extension() != ".vhdr") return {file};
  const auto named = io::brainvision_files(file);
  std::vector<fs::path> out{file, named.data};
  if (!named.markers.empty()) out.push_back(named.markers);
  return out;
}

// Written only when the bytes differ: a second run touches nothing.
void write_if_changed(const fs::path& file, const std::string& text) {
  if (fs::exists(file) && file_bytes(file) == text) return;
  fs::create_directories(file.parent_path());
  io::AtomicFile out(file);
  out.stream() << text;
  out.commit();
}

std::string json_text(const nlohmann::json& j) { return j.dump(2) + "\n"; }

std::optional<nlohmann::json> read_json(const fs::path& file) {
  if (!fs::exists(file)) return std::nullopt;
  try {
    return nlohmann::json::parse(file_bytes(file));
  } catch (const nlohmann::json::exception& e) {
    throw std::runtime_error(file.string() + ": not JSON: " + e.what());
  }
}

// The raw sidecar as BIDS' inheritance gives it: the dataset's, the
// subject's, the session's task-level files, then the recording's own,
// each later one overriding.
nlohmann::json inherited_sidecar(const fs::path& raw, const Recording& r) {
  nlohmann::json merged = nlohmann::json::object();
  const auto task = r.entity.count("task") ? "task-" + r.entity.at("task") : std::string();
  std::vector<fs::path> candidates{raw / (task + "_eeg.json")};
  fs::path level = raw;
  for (const auto& part : r.folder) {
    level /= part;
    if (part.string().starts_with("sub-") || part.string().starts_with("ses-")) {
      const auto prefix = part.string().starts_with("sub-") ? part.string() : "sub-" + r.entity.at("sub") + "_" + part.string();
      candidates.push_back(level / (prefix + "_" + task + "_eeg.json"));
    }
  }
  candidates.push_back(raw / r.folder / (r.entities + "_eeg.json"));
  for (const auto& c : candidates) {
    if (auto j = read_json(c); j && j->is_object()) merged.merge_patch(*j);
  }
  return merged;
}

std::vector<std::vector<std::string>> read_tsv_text(const std::string& text) {
  std::vector<std::vector<std::string>> rows;
  std::istringstream in(text);
  for (std::string line; std::getline(in, line);) {
    if (!line.empty() && line.back() == '\r') line.pop_back();
    std::vector<std::string> cells;
    std::stringstream s(line);
    for (std::string cell; std::getline(s, cell, '\t');) cells.push_back(cell);
    if (!line.empty() && line.back() == '\t') cells.emplace_back();
    rows.push_back(std::move(cells));
  }
  return rows;
}

std::vector<std::vector<std::string>> read_tsv(const fs::path& file) { return read_tsv_text(file_bytes(file)); }

std::string tsv_text(const std::vector<std::vector<std::string>>& rows) {
  std::string out;
  for (const auto& row : rows) {
    for (std::size_t i = 0; i < row.size(); ++i) out += (i ? "\t" : "") + row[i];
    out += '\n';
  }
  return out;
}

// The raw channels.tsv's type of each channel (name -> type), where there is one.
std::map<std::string, std::string> raw_channel_types(const fs::path& file) {
  std::map<std::string, std::string> out;
  if (!fs::exists(file)) return out;
  const auto rows = read_tsv(file);
  if (rows.empty()) return out;
  const auto& head = rows.front();
  const auto name = std::find(head.begin(), head.end(), "name") - head.begin();
  const auto type = std::find(head.begin(), head.end(), "type") - head.begin();
  if (name == static_cast<std::ptrdiff_t>(head.size()) || type == static_cast<std::ptrdiff_t>(head.size())) return out;
  for (std::size_t i = 1; i < rows.size(); ++i) {
    const auto& row = rows[i];
    if (static_cast<std::size_t>(std::max(name, type)) < row.size()) {
      out[row[static_cast<std::size_t>(name)]] = row[static_cast<std::size_t>(type)];
    }
  }
  return out;
}

// The derivative's channels.tsv: every column of the cleaned file, typed
// from the raw channel it comes from, in the units it is stored in.
std::string channels_tsv(const nlohmann::json& figures, const std::map<std::string, std::string>& raw_types,
                         std::size_t delay) {
  std::vector<std::vector<std::string>> rows{{"name", "type", "units", "description"}};
  const auto& channels = figures["channels"];
  const auto columns = channels.front().value("columns", std::vector<std::string>{});
  const auto type_of = [&](const std::string& raw) {
    const auto t = raw_types.find(raw);
    return t == raw_types.end() ? std::string("EEG") : t->second;
  };
  const std::string volts = "µV";  // BIDS' spelling; the files store volts as uV
  const std::string lag = " (lags the raw data by " + std::to_string(delay) + " samples)";
  for (const auto& column : columns) {
    std::vector<std::string> row;
    if (column == "trigger") {
      row = {column, "TRIG", "n/a", "the trigger: each change to a non-zero code is an event" + lag};
    }
    for (const auto& c : channels) {
      if (!row.empty()) break;
      const auto signal = c.value("signal", std::string());
      const auto label = c.value("label", std::string());
      for (const auto& ref : c.value("references", std::vector<std::string>{})) {
        if (column == ref || column == signal + "_reference") {
          row = {column, type_of(ref), volts, "reference " + ref + " of " + label + ", pre-filtered" + lag};
        }
      }
      if (!row.empty()) break;
      for (const auto& base : {signal, label}) {
        if (column == base) row = {column, type_of(signal), volts, signal + " pre-filtered" + lag};
        if (column == base + "_dnf") row = {column, type_of(signal), volts, signal + " cleaned by the DNF" + lag};
        if (column == base + "_remover") row = {column, "MISC", volts, "what the DNF subtracted from " + signal + lag};
        if (row.empty() && column.starts_with(base + "_")) {
          row = {column, type_of(signal), volts, signal + " cleaned by the " + column.substr(base.size() + 1) + " baseline" + lag};
        }
        if (!row.empty()) break;
      }
    }
    if (row.empty()) row = {column, "MISC", "n/a", "n/a"};
    rows.push_back(std::move(row));
  }
  return tsv_text(rows);
}

// The raw events.tsv with each onset moved by the derivative's delay, so
// that it names the same instant of the cleaned data (whose rows lag the
// raw data by D samples).
std::optional<std::string> shifted_events(const fs::path& file, double shift_s) {
  if (!fs::exists(file)) return std::nullopt;
  auto rows = read_tsv(file);
  if (rows.empty()) return tsv_text(rows);
  const auto& head = rows.front();
  const auto onset = static_cast<std::size_t>(std::find(head.begin(), head.end(), "onset") - head.begin());
  if (onset == head.size()) throw std::runtime_error(file.string() + ":1: no 'onset' column");
  for (std::size_t i = 1; i < rows.size(); ++i) {
    if (onset >= rows[i].size() || rows[i][onset] == "n/a") continue;
    try {
      std::size_t used = 0;
      const double t = std::stod(rows[i][onset], &used);
      if (used != rows[i][onset].size()) throw std::invalid_argument("trailing text");
      char text[32];
      std::snprintf(text, sizeof text, "%.6f", t + shift_s);
      rows[i][onset] = text;
    } catch (const std::exception&) {
      throw std::runtime_error(file.string() + ":" + std::to_string(i + 1) + ": onset '" + rows[i][onset] +
                               "' is not a number");
    }
  }
  return tsv_text(rows);
}

// Figures that depend on the run, not on the data: left out of the files so
// that every run, on any machine or cluster, writes the same bytes.
void drop_run_figures(nlohmann::json& figures) {
  figures.erase("wall_s");
  figures.erase("samples_per_s");
}

struct Outcome {
  enum Kind { cleaned, skipped, failed } kind = failed;
  std::string message;
  double samples = 0, seconds = 0;
};

class Study {
 public:
  explicit Study(BidsOptions o) : o_(std::move(o)), raw_(o_.raw), out_(o_.out), config_(o_.config) {
    if (!fs::is_directory(raw_)) throw CLI::ValidationError("RAW", o_.raw + ": not a folder");
    if (!fs::exists(raw_ / "dataset_description.json")) {
      throw CLI::ValidationError("RAW", o_.raw + ": no dataset_description.json (not a BIDS dataset)");
    }
    if (fs::weakly_canonical(raw_) == fs::weakly_canonical(out_)) throw CLI::ValidationError("OUT", "is RAW itself");
    if (!config_has_channels(config_)) {
      throw CLI::ValidationError("--config", o_.config + ": names no [[channel]] tables (which channels to clean)");
    }
    settings_bytes_ = fingerprint({config_});
  }

  std::vector<Recording> recordings() const { return find_recordings(o_); }

  // The dataset's own files: written by every run and every task alike
  // (only when their bytes change), so that any one of them leaves them.
  void describe() const {
    const auto raw_description = read_json(raw_ / "dataset_description.json").value_or(nlohmann::json::object());
    nlohmann::json d{
        {"Name", raw_description.value("Name", raw_.filename().string()) + " (dnfkit, desc-" + o_.desc + ")"},
        {"BIDSVersion", raw_description.value("BIDSVersion", "1.8.0")},
        {"DatasetType", "derivative"},
        {"GeneratedBy",
         nlohmann::json::array({{{"Name", "dnfkit"},
                                 {"Version", DNFKIT_VERSION},
                                 {"Description", "Deep Neuronal Filter noise cancellation (dnfkit bids --config " +
                                                     settings_path().generic_string() + " --desc " + o_.desc + ")"}}})},
        {"SourceDatasets", nlohmann::json::array({{{"URL", "file://" + fs::absolute(raw_).lexically_normal().generic_string()}}})}};
    if (raw_description.contains("DatasetDOI")) d["SourceDatasets"][0]["DOI"] = raw_description["DatasetDOI"];
    write_if_changed(out_ / "dataset_description.json", json_text(d));
    write_if_changed(out_ / settings_path(), file_bytes(config_));
  }

  Outcome clean(const Recording& r) const {
    const auto started = std::chrono::steady_clock::now();
    const auto ext = r.file.extension().string();
    const fs::path folder = out_ / r.folder;
    const auto stem = r.entities + "_desc-" + o_.desc;
    const fs::path eeg = folder / (stem + "_eeg" + ext);
    const fs::path summary = folder / (stem + "_summary.json");
    const auto inputs = recording_files(r.file);
    const nlohmann::json provenance{{"input", fs::relative(r.file, raw_).generic_string()},
                                    {"input_fnv1a64", fingerprint(inputs)},
                                    {"settings", settings_path().generic_string()},
                                    {"settings_fnv1a64", settings_bytes_},
                                    {"dnfkit", DNFKIT_VERSION}};
    if (const auto before = read_json(summary); before && before->value("provenance", nlohmann::json()) == provenance &&
                                               fs::exists(eeg) && fs::exists(folder / (stem + "_eeg.json")) &&
                                               fs::exists(folder / (stem + "_channels.tsv"))) {
      return {Outcome::skipped, fs::relative(r.file, raw_).generic_string() + ": unchanged, skipped", 0, 0};
    }
    fs::create_directories(folder);
    // One recording's chains on one thread when several recordings run at once.
    auto figures = clean_file(r.file, eeg, config_, o_.jobs > 1 ? 1 : 0);
    drop_run_figures(figures);
    figures["input"] = provenance["input"];
    std::size_t delay = 0;
    double fs_hz = 0, samples = 0;
    for (auto& c : figures["channels"]) {
      c["output"] = fs::relative(eeg, out_).generic_string();
      delay = std::max(delay, c.value("delay", std::size_t{0}));
      fs_hz = c.value("fs", 0.0);
      samples += c.value("samples", 0.0);
    }
    // The sidecar: the raw one's fields, its filters with dnfkit's added.
    auto sidecar = inherited_sidecar(raw_, r);
    nlohmann::json chain = nlohmann::json::object();
    for (const auto& c : figures["channels"]) {
      chain[c.value("label", std::string())] = {{"Signal", c["signal"]}, {"References", c["references"]},
                                                {"Taps", c["taps"]}, {"Layers", c["layers"]}, {"DelaySamples", c["delay"]}};
    }
    if (!sidecar.contains("SoftwareFilters") || !sidecar["SoftwareFilters"].is_object()) {
      sidecar["SoftwareFilters"] = nlohmann::json::object();
    }
    sidecar["SoftwareFilters"]["dnfkit"] = {
        {"Description", "Deep Neuronal Filter noise cancellation of each channel against its reference, after the chain's "
                        "high-pass and mains band-stop pre-filters (dnfkit " DNFKIT_VERSION ")"},
        {"SettingsFile", settings_path().generic_string()},
        {"DelaySamples", delay},
        {"Channels", chain}};
    if (fs_hz > 0 && sidecar.value("SamplingFrequency", 0.0) != fs_hz) sidecar["SamplingFrequency"] = fs_hz;
    const auto raw_folder = raw_ / r.folder;
    const auto channels = channels_tsv(figures, raw_channel_types(raw_folder / (r.entities + "_channels.tsv")), delay);
    // The channel counts are the derivative's, from its channels.tsv.
    for (auto it = sidecar.begin(); it != sidecar.end();) {
      it = it.key().ends_with("ChannelCount") ? sidecar.erase(it) : std::next(it);
    }
    for (const auto& row : read_tsv_text(channels)) {
      static const std::map<std::string, std::string> count_keys{
          {"EEG", "EEGChannelCount"}, {"EOG", "EOGChannelCount"}, {"ECG", "ECGChannelCount"},
          {"EMG", "EMGChannelCount"}, {"MISC", "MiscChannelCount"}, {"TRIG", "TriggerChannelCount"}};
      if (row.size() > 1 && count_keys.count(row[1])) {
        auto& n = sidecar[count_keys.at(row[1])];
        n = n.is_number() ? n.get<int>() + 1 : 1;
      }
    }
    write_if_changed(folder / (stem + "_eeg.json"), json_text(sidecar));
    write_if_changed(folder / (stem + "_channels.tsv"), channels);
    if (const auto events = shifted_events(raw_folder / (r.entities + "_events.tsv"), fs_hz > 0 ? static_cast<double>(delay) / fs_hz : 0.0)) {
      write_if_changed(folder / (stem + "_events.tsv"), *events);
    }
    figures["provenance"] = provenance;
    write_if_changed(summary, json_text(figures));  // last: the mark of a recording done
    const double took = std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
    return {Outcome::cleaned, fs::relative(r.file, raw_).generic_string() + " -> " + fs::relative(eeg, out_).generic_string(),
            samples, took};
  }

 private:
  fs::path settings_path() const { return fs::path("code") / "dnfkit" / config_.filename(); }

  BidsOptions o_;
  fs::path raw_, out_, config_;
  std::string settings_bytes_;
};

// The study's progress: a bar on a terminal, a line per recording
// elsewhere, JSON lines with --json (on stdout).
class StudyProgress {
 public:
  StudyProgress(std::size_t total, bool json) : total_(total), json_(json), tty_(::isatty(STDERR_FILENO) == 1) {}

  void done(const Outcome& r) {
    std::lock_guard g(lock_);
    ++count_[r.kind];
    samples_ += r.samples;
    const std::size_t finished = count_[0] + count_[1] + count_[2];
    const double elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
    const double rate = elapsed > 0 ? samples_ / elapsed : 0;
    const double left = finished ? elapsed / static_cast<double>(finished) * static_cast<double>(total_ - finished) : 0;
    static constexpr const char* kinds[] = {"cleaned", "skipped", "failed"};
    if (json_) {
      const nlohmann::json line{{"recording", r.message}, {"status", kinds[r.kind]}, {"done", finished}, {"of", total_},
                                {"samples_per_s", rate}, {"seconds_left", left}};
      std::printf("%s\n", line.dump().c_str());
      std::fflush(stdout);
      return;
    }
    if (r.kind == Outcome::failed) std::fprintf(stderr, "%sdnfkit bids: %s\n", tty_ ? "\r\033[K" : "", r.message.c_str());
    if (tty_) {
      const int width = 30, filled = static_cast<int>(width * static_cast<double>(finished) / static_cast<double>(total_));
      std::fprintf(stderr, "\r\033[K[%s%s] %zu/%zu recordings, %s samples/s, %.0f s left", std::string(static_cast<std::size_t>(filled), '#').c_str(),
                   std::string(static_cast<std::size_t>(width - filled), ' ').c_str(), finished, total_,
                   dsp::format_number(std::round(rate)).c_str(), left);
      if (finished == total_) std::fprintf(stderr, "\n");
    } else if (r.kind != Outcome::failed) {
      std::printf("%s (%zu/%zu)\n", r.message.c_str(), finished, total_);
      std::fflush(stdout);
    }
  }

  std::size_t count(Outcome::Kind k) const { return count_[k]; }

 private:
  std::size_t total_;
  bool json_, tty_;
  std::mutex lock_;
  std::size_t count_[3] = {0, 0, 0};
  double samples_ = 0;
  std::chrono::steady_clock::time_point start_ = std::chrono::steady_clock::now();
};

int run_bids(const BidsOptions& o) {
  const Study study(o);
  const auto recordings = study.recordings();
  if (o.list) {
    for (const auto& r : recordings) std::printf("%s\n", fs::relative(r.file, o.raw).generic_string().c_str());
    return 0;
  }
  if (recordings.empty()) throw CLI::ValidationError("RAW", o.raw + ": no EEG recording (sub-*/[ses-*/]eeg/*_eeg.edf|bdf|vhdr) matches");
  study.describe();
  StudyProgress progress(recordings.size(), o.json);
  std::atomic<std::size_t> next{0};
  const auto worker = [&] {
    for (std::size_t i; (i = next++) < recordings.size();) {
      Outcome r;
      try {
        r = study.clean(recordings[i]);
      } catch (const std::exception& e) {
        r = {Outcome::failed, fs::relative(recordings[i].file, o.raw).generic_string() + ": " + e.what(), 0, 0};
      }
      progress.done(r);
    }
  };
  std::vector<std::thread> pool;
  for (unsigned j = 0; j < std::max(1u, std::min<unsigned>(o.jobs, static_cast<unsigned>(recordings.size()))); ++j) {
    pool.emplace_back(worker);
  }
  for (auto& t : pool) t.join();
  const auto failed = progress.count(Outcome::failed);
  std::fprintf(o.json ? stderr : stdout, "%zu of %zu cleaned, %zu skipped, %zu failed\n", progress.count(Outcome::cleaned),
               recordings.size(), progress.count(Outcome::skipped), failed);
  return failed ? 1 : 0;
}

}  // namespace

Action add_bids_command(CLI::App& app) {
  auto o = std::make_shared<BidsOptions>();
  auto* cmd = app.add_subcommand("bids", "Clean a BIDS dataset's EEG recordings into a BIDS derivatives dataset");
  cmd->add_option("raw", o->raw, "The raw BIDS dataset (its dataset_description.json, sub-*/...)")->required();
  cmd->add_option("out", o->out, "The derivatives dataset to write (created if missing)")->required();
  cmd->add_option("--config", o->config, "TOML settings with the [[channel]] tables to clean (as dnfkit clean --config)")
      ->required()
      ->check(CLI::ExistingFile);
  cmd->add_option("--participant-label", o->participants, "Only these subjects (without 'sub-')")->delimiter(',');
  cmd->add_option("--task", o->tasks, "Only these tasks (without 'task-')")->delimiter(',');
  cmd->add_option("--session", o->sessions, "Only these sessions (without 'ses-')")->delimiter(',');
  cmd->add_option("--recording", o->recordings,
                  "Only these recordings, by their path in RAW (sub-01/eeg/sub-01_task-x_eeg.edf): one task of a cluster run");
  cmd->add_option("--desc", o->desc, "The derivatives' desc- label (letters and digits)")
      ->check([](const std::string& v) {
        return std::all_of(v.begin(), v.end(), [](unsigned char c) { return std::isalnum(c); }) ? std::string()
                                                                                                : v + ": letters and digits only";
      });
  cmd->add_option("-j,--jobs", o->jobs, "Recordings cleaned at once (each on one thread)")->check(CLI::Range(1u, 256u));
  cmd->add_flag("--json", o->json, "Progress as JSON lines on stdout, one per recording");
  cmd->add_flag("--list", o->list, "Print the recordings that would be cleaned (paths in RAW), and exit");
  return [o] { return run_bids(*o); };
}

}  // namespace dnfkit::tools
