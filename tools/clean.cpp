// `dnfkit clean`: cleans whole recordings with the DNF chain (and the LMS,
// NLMS and Laplace baselines on the same delay). This file is the run; its
// options, columns and summaries are in clean_options.cpp, clean_columns.cpp
// and clean_summary.cpp.

#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <future>
#include <mutex>
#include <optional>
#include <span>
#include <string>
#include <thread>
#include <vector>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include "analysis.hpp"
#include "clean.hpp"
#include "clean_parts.hpp"
#include "dnfkit/io/atomic_file.hpp"
#include "dnfkit/io/table.hpp"

namespace dnfkit::tools {
namespace {

namespace fs = std::filesystem;

class Progress {
 public:
  Progress(bool enabled, std::string name) : enabled_(enabled && ::isatty(2)), name_(std::move(name)) {}
  void update(std::size_t done, std::size_t total) {
    if (!enabled_ || total == 0) return;
    const auto percent = done * 100 / total;
    if (percent == last_) return;
    last_ = percent;
    const auto bar = static_cast<int>(percent * 30 / 100);
    std::fprintf(stderr, "\r%s [%-30.*s] %3zu%%", name_.c_str(), bar, "##############################", percent);
    if (done == total) std::fputc('\n', stderr);
  }

 private:
  bool enabled_;
  std::string name_;
  std::size_t last_ = 101;
};

// The settings resolved at a recording's rate: a setting that does not fit
// them (a high-pass above fs/2, the guard's band empty) is bad usage, exit 2.
pipeline::ChainConfig resolved(const pipeline::ChainSettings& settings, double fs, std::size_t references) {
  try {
    return settings.resolve(fs, references);
  } catch (const std::invalid_argument& e) {
    throw CLI::ValidationError(e.what());
  }
}

// The chain for one recording: loaded whole from a saved chain (the
// settings given must agree with it), or built from the settings.
pipeline::Chain make_chain(const CleanOptions& o, double fs, std::size_t references) {
  if (o.load_chain.empty()) return pipeline::Chain(resolved(o.settings, fs, references));
  auto chain = pipeline::Chain::load(o.load_chain);
  o.settings.check_matches(chain.config(), o.load_chain);
  pipeline::check_chain_fits(chain, o.load_chain, fs, references);
  return chain;
}

// Every [[channel]]'s chain: loaded from a file of several chains (by
// label; each channel's settings must agree with its chain), or built.
std::vector<pipeline::Chain> make_chains(const CleanOptions& o, double fs) {
  std::vector<pipeline::Chain> chains;
  if (o.load_chain.empty()) {
    for (const auto& spec : o.channels) chains.emplace_back(resolved(spec.settings, fs, spec.references.size()));
    return chains;
  }
  for (auto& loaded : pipeline::load_chains_for(o.load_chain, o.channels, fs)) chains.push_back(std::move(loaded.chain));
  return chains;
}

void write_weight_distances(const std::string& file, const pipeline::CleanedRecording& cleaned) {
  io::AtomicFile side(file);
  std::vector<std::string> header{std::string(pipeline::time_label)};
  std::vector<const std::vector<double>*> columns{&cleaned.distance_times};
  for (std::size_t l = 0; l < cleaned.distances.size(); ++l) {
    header.push_back("layer" + std::to_string(l + 1));
    columns.push_back(&cleaned.distances[l]);
  }
  io::write_table(side.stream(), header, columns);
  side.commit();
}

// Rate-carrying formats need no time column.
void drop_time_unless_text(io::Recording& out, const fs::path& output) {
  if (io::file_kind(output) == io::FileKind::text) return;
  out.channels.erase(out.channels.begin());
  out.labels.erase(out.labels.begin());
  if (!out.units.empty()) out.units.erase(out.units.begin());
}

// Rows a block of a streamed text table holds: large enough that handing
// blocks between threads costs nothing beside the chain, small enough to
// stay in the caches' reach (2 x 32768 rows x 4 columns x 8 bytes).
constexpr std::size_t kBlockRows = std::size_t{1} << 15;

// The input of clean_one a block of rows at a time. A text table with its
// rate given (--fs) is read as it is cleaned: the next block on another
// thread while the chain cleans this one (reading 30 minutes at 500 Hz took
// 0.2 s of 2.4). Any other input, and a table whose rate its time column
// gives (from its whole span), is loaded whole: one block.
class InputBlocks {
 public:
  InputBlocks(const fs::path& file, std::optional<double> fs, const io::ReadOptions& read) {
    if (io::file_kind(file) == io::FileKind::text && fs) {
      table_.emplace(file);
      fs_ = *fs;
    } else {
      auto loaded = load_recording(file, fs, read);
      fs_ = loaded.fs;
      whole_ = std::move(loaded.data);
    }
  }
  [[nodiscard]] double fs() const noexcept { return fs_; }
  [[nodiscard]] bool streamed() const noexcept { return table_.has_value(); }
  /// The next block into `into`; false at the end.
  bool read(io::Recording& into) {
    if (!table_) {
      if (!whole_) return false;
      into = std::move(*whole_);
      whole_.reset();
      return true;
    }
    if (table_->read(block_, kBlockRows) == 0) return false;
    if (into.labels.empty()) into.labels = block_.labels();
    into.channels.swap(block_.columns);
    into.lines.swap(block_.lines);
    return true;
  }
  /// Bytes read of the table, and its size (0: unknown, or not streamed).
  [[nodiscard]] std::size_t done() const noexcept { return table_ ? table_->bytes_read() : 0; }
  [[nodiscard]] std::size_t total() const noexcept { return table_ ? table_->file_size() : 0; }

 private:
  double fs_ = 0.0;
  std::optional<io::TableReader> table_;
  io::Table block_;
  std::optional<io::Recording> whole_;
};

// Where clean_one's cleaned blocks go: a text table row by row as they come,
// any other format whole at the end. It keeps what the summary and the
// weight distances need: the signal and DNF columns (every column when the
// file is written at the end), the distances and the last counts.
class OutputBlocks {
 public:
  /// The reason in the notes of the bridged non-finite input.
  /// (EDF's annotations hold 40 characters: "gap 12345 samples (non-finite), bridged".)
  static constexpr const char* non_finite_reason = "non-finite";
  OutputBlocks(fs::path file, ChannelNaming naming, std::optional<io::StartTime> start)
      : file_(std::move(file)), text_(io::file_kind(file_) == io::FileKind::text), naming_(std::move(naming)) {
    whole_.start = start;
  }
  void add(pipeline::CleanedRecording&& block) {
    auto& out = block.output;
    if (kept_.output.labels.empty()) {
      for (std::size_t c = 0; c < out.labels.size(); ++c) {
        const auto& label = out.labels[c];
        if (label == dnf::signal_column || label == dnf::dnf_column) summary_columns_.push_back(c);
        // Other formats carry their rate and are written without the time column.
        if (!text_ && label != pipeline::time_label) whole_columns_.push_back(c);
      }
      for (const auto c : summary_columns_) kept_.output.labels.push_back(out.labels[c]);
      kept_.output.channels.resize(summary_columns_.size());
      kept_.output.fs = out.fs;
      file_labels_ = naming_.labels(out.labels);
      const auto units = naming_.units(out.labels);
      if (text_) {
        file_out_.emplace(file_);
        io::write_table_header(file_out_->stream(), file_labels_);
      } else {
        whole_.fs = out.fs;
        for (const auto c : whole_columns_) {
          whole_.labels.push_back(file_labels_[c]);
          whole_.units.push_back(units[c]);
        }
        whole_.channels.resize(whole_columns_.size());
        file_labels_ = whole_.labels;
      }
    }
    const auto notes = gap_notes(block.nonfinite_gaps, non_finite_reason);
    if (text_) {
      std::vector<const std::vector<double>*> columns;
      for (const auto& c : out.channels) columns.push_back(&c);
      io::write_table_rows(file_out_->stream(), columns, notes);
    } else {
      add_events(out.events, notes);
      for (auto& e : out.events) whole_.events.push_back({e.sample + rows_, std::move(e.text)});
      append(whole_.channels, whole_columns_, out.channels);
    }
    add_gaps(kept_.nonfinite_gaps, block.nonfinite_gaps, rows_);
    append(kept_.output.channels, summary_columns_, out.channels);
    rows_ += out.samples();
    kept_.distance_times.insert(kept_.distance_times.end(), block.distance_times.begin(), block.distance_times.end());
    kept_.distances.resize(block.distances.size());
    for (std::size_t l = 0; l < block.distances.size(); ++l) {
      kept_.distances[l].insert(kept_.distances[l].end(), block.distances[l].begin(), block.distances[l].end());
    }
    kept_.delay = block.delay;
    kept_.divergences = block.divergences;  // the chain's counts so far
    kept_.nonfinite = block.nonfinite;
    kept_.guard = std::move(block.guard);
  }
  /// Writes the file (text: commits it); kept() stays as it is.
  void finish() {
    if (text_) {
      if (file_out_) file_out_->commit();
      return;
    }
    io::write_recording(file_, whole_);
  }
  /// The signal and DNF columns (by the chain's names) and the figures, for the summary.
  [[nodiscard]] const pipeline::CleanedRecording& kept() const noexcept { return kept_; }
  /// The labels of the file's columns.
  [[nodiscard]] const std::vector<std::string>& file_labels() const noexcept { return file_labels_; }

 private:
  static void append(std::vector<std::vector<double>>& into, std::span<const std::size_t> columns,
                     const std::vector<std::vector<double>>& from) {
    for (std::size_t k = 0; k < columns.size(); ++k) {
      const auto& c = from[columns[k]];
      into[k].insert(into[k].end(), c.begin(), c.end());
    }
  }
  fs::path file_;
  bool text_;
  ChannelNaming naming_;
  std::optional<io::AtomicFile> file_out_;
  std::vector<std::size_t> summary_columns_, whole_columns_;
  std::vector<std::string> file_labels_;
  pipeline::CleanedRecording kept_;
  io::Recording whole_;  ///< a file in another format than text, written at the end
  std::size_t rows_ = 0;
};

FileSummary clean_one(const CleanOptions& o, const fs::path& input, const fs::path& output, bool show_progress) {
  const auto start = std::chrono::steady_clock::now();
  InputBlocks blocks(input, o.fs, o.read);
  io::Recording block, next;
  if (!blocks.read(block)) throw std::runtime_error(input.string() + ": no data rows");
  // load_recording checks a table read whole; one read as it streams, here by its first block.
  if (blocks.streamed()) {
    io::infer_rate_from_time_column(input, block);
    check_time_column_rate(input, blocks.fs(), block.time_column_fs);
  }
  const auto cols = columns_for(o, input, block);
  nlohmann::json figures{{"output", output.string()}};
  {
    const auto labels = block.labels;
    const auto label_of = [&](std::size_t one_based) {
      return one_based >= 1 && one_based <= labels.size() ? nlohmann::json(labels[one_based - 1]) : nlohmann::json(nullptr);
    };
    figures["label"] = o.selected ? nlohmann::json(o.selected->label) : label_of(cols.signal);
    figures["signal"] = label_of(cols.signal);
    figures["references"] = nlohmann::json::array();
    for (const auto r : cols.references) figures["references"].push_back(label_of(r));
  }
  // A dnfkitd recording: its gaps are bridged or restart the chain as they
  // did live (only recordings read whole carry them: text tables have no
  // annotations).
  const auto gaps = pipeline::link_gaps(block);
  auto chain = make_chain(o, blocks.fs(), cols.references.size());
  chain.sample_weight_distances(!o.weight_distances.empty());  // only what is written
  Progress progress(show_progress && !o.quiet, input.filename().string());
  const auto in_block = [&](std::size_t done, std::size_t total) {
    if (!blocks.streamed()) progress.update(done, total);
  };
  const auto naming = naming_for(block, cols);
  OutputBlocks written(output, naming, block.start);
  std::size_t samples = 0;
  // Declared after the blocks they fill: destroyed (and so waited for) first.
  std::future<bool> reading;
  std::future<void> writing;
  for (bool more = true; more;) {
    reading = std::async(std::launch::async, [&] { return blocks.read(next); });
    const auto& signal = channel(block, cols.signal, "signal", input);
    std::vector<std::span<const double>> references;
    for (const auto r : cols.references) references.emplace_back(channel(block, r, "reference", input));
    const auto trigger = trigger_of(block, cols.trigger, input);
    auto cleaned = chain.run(signal, references, trigger, in_block, gaps);
    cleaned.output.events =
        output_events(block, naming, std::move(cleaned.output.events), chain.delay(), cleaned.output.samples());
    samples += signal.size();
    if (writing.valid()) writing.get();
    writing = std::async(std::launch::async, [&written, c = std::move(cleaned)]() mutable { written.add(std::move(c)); });
    more = reading.get();
    std::swap(block, next);
    if (blocks.streamed()) progress.update(more ? blocks.done() : blocks.total(), blocks.total());
  }
  writing.get();
  // The file is finished while the summary's spectra are estimated.
  auto finishing = std::async(std::launch::async, [&written] { written.finish(); });
  const auto summary =
      channel_summary(input.string() + " -> " + output.string() + channels_named(figures), chain, written.kept(), o.load_chain,
                      figures);
  finishing.get();
  figures["columns"] = written.file_labels();
  if (!o.weight_distances.empty()) write_weight_distances(o.weight_distances, written.kept());
  if (!o.save_chain.empty()) chain.save(o.save_chain);
  FileSummary done{summary, {{"input", input.string()}, {"channels", nlohmann::json::array({std::move(figures)})}}};
  done.prose += timing(start, samples, done.figures);
  return done;
}

// Every [[channel]] of the --config over one recording in one pass. With
// -o, one table of every channel's columns (Cz, Cz_dnf, Cz_remover, Cz_lms
// ..., Cz_reference; by the [[channel]] label where two clean one signal),
// then the trigger, on the longest of their delays; with -O DIR, one file
// per channel, STEM.LABEL.EXT, each what `--channel LABEL` writes.
FileSummary clean_channels(const CleanOptions& o, const fs::path& input, const fs::path& output, bool per_channel) {
  const auto start = std::chrono::steady_clock::now();
  const auto loaded = load_recording(input, o.fs, o.read);
  const io::Recording& in = loaded.data;
  std::vector<pipeline::ChannelInputs> inputs;
  std::vector<ChannelNaming> naming;
  const auto trigger_column = named_trigger_column(o, in);
  for (std::size_t i = 0; i < o.channels.size(); ++i) {
    const auto& spec = o.channels[i];
    const std::string where = o.config_file + ": channel[" + std::to_string(i) + "] of " + input.string();
    Columns cols{pipeline::find_channel(in.labels, spec.signal, where + ": signal") + 1, trigger_column, {}};
    pipeline::ChannelInputs ci{in.channels[cols.signal - 1], {}};
    for (const auto& r : spec.references) {
      cols.references.push_back(pipeline::find_channel(in.labels, r, where + ": reference") + 1);
      ci.references.emplace_back(in.channels[cols.references.back() - 1]);
    }
    inputs.push_back(std::move(ci));
    naming.push_back(naming_for(in, cols));
  }
  // Two channels that clean the same signal are told apart by their labels.
  for (std::size_t i = 0; i < naming.size(); ++i) {
    for (std::size_t j = 0; j < naming.size(); ++j) {
      if (i != j && naming[i].prefix == naming[j].prefix) {
        naming[i].prefix = o.channels[i].label;
        break;
      }
    }
  }
  const auto trigger = trigger_of(in, trigger_column, input);
  const auto gaps = pipeline::link_gaps(in);

  auto chains = make_chains(o, loaded.fs);
  for (auto& chain : chains) chain.sample_weight_distances(false);
  auto cleaned = pipeline::run_channels(chains, inputs, trigger, gaps, o.threads);

  std::string summary;
  auto channels = nlohmann::json::array();
  const auto stem = input.stem().string();
  for (std::size_t i = 0; i < chains.size(); ++i) {
    const auto& spec = o.channels[i];
    const auto& label = spec.label;
    const fs::path file = per_channel ? output / (stem + "." + label + "." + o.output_format) : output;
    nlohmann::json figures{{"output", file.string()}, {"label", label}, {"signal", spec.signal}, {"references", spec.references}};
    summary += channel_summary(input.string() + " [" + label + "] -> " + file.string(), chains[i], cleaned[i],
                               o.load_chain, figures) + "\n";
    if (per_channel) {
      auto& out = cleaned[i].output;
      out.events = output_events(in, naming[i], std::move(out.events), chains[i].delay(), out.samples());
      add_events(out.events, gap_notes(cleaned[i].nonfinite_gaps, OutputBlocks::non_finite_reason));
      out.units = naming[i].units(out.labels);
      out.labels = naming[i].labels(out.labels);
      out.start = in.start;
      drop_time_unless_text(out, file);
      figures["columns"] = out.labels;
      io::write_recording(file, out);
    }
    channels.push_back(std::move(figures));
  }
  if (!per_channel) {
    // One table on the longest delay: a channel whose chain lags less is
    // delayed by the difference (its first rows 0), so that every row holds
    // one instant of every channel, and the trigger (of that chain) with it.
    std::size_t longest = 0;
    for (std::size_t i = 1; i < chains.size(); ++i) {
      if (chains[i].delay() > chains[longest].delay()) longest = i;
    }
    const auto aligned = [&](const std::vector<double>& column, std::size_t i) {
      const std::size_t shift = chains[longest].delay() - chains[i].delay();
      if (shift == 0) return column;
      std::vector<double> out(column.size(), 0.0);
      std::copy(column.begin(), column.end() - static_cast<std::ptrdiff_t>(std::min(shift, column.size())),
                out.begin() + static_cast<std::ptrdiff_t>(std::min(shift, column.size())));
      return out;
    };
    io::Recording table;
    table.fs = loaded.fs;
    table.start = in.start;
    table.labels = {std::string(pipeline::time_label)};
    table.units = {"s"};
    table.channels.push_back(cleaned[0].output.channels[0]);
    for (std::size_t i = 0; i < chains.size(); ++i) {
      // Each channel's columns but time and the trigger, the reference as
      // PREFIX_reference (channels may share one).
      auto& out = cleaned[i].output;
      auto name = naming[i];
      name.reference.clear();
      const auto labels = name.labels(out.labels);
      const auto units = name.units(out.labels);
      for (std::size_t c = 0; c < out.labels.size(); ++c) {
        if (out.labels[c] == pipeline::time_label || out.labels[c] == dnf::trigger_column) continue;
        table.labels.push_back(labels[c]);
        table.units.push_back(units[c]);
        table.channels.push_back(aligned(out.channels[c], i));
      }
    }
    table.labels.emplace_back(dnf::trigger_column);
    table.units.push_back(naming[longest].trigger_unit);
    table.channels.push_back(cleaned[longest].output.channels[chains[longest].canceller().trigger_index() + 1]);
    table.events = output_events(in, naming[longest], std::move(cleaned[longest].output.events),
                                 chains[longest].delay(), table.samples());
    // One note per run of rows where any channel was bridged (the summary
    // names the channel), each channel's on its rows of the table: EDF's
    // annotations hold 40 characters.
    std::vector<pipeline::LinkGap> bridged;
    for (std::size_t i = 0; i < chains.size(); ++i) {
      add_gaps(bridged, cleaned[i].nonfinite_gaps, chains[longest].delay() - chains[i].delay());
    }
    add_events(table.events, gap_notes(bridged, OutputBlocks::non_finite_reason));
    drop_time_unless_text(table, output);
    for (auto& c : channels) c["columns"] = table.labels;
    io::write_recording(output, table);
  }
  if (!o.save_chain.empty()) {
    std::vector<std::string> labels;
    std::vector<const dnf::NoiseCanceller*> running;
    for (std::size_t i = 0; i < chains.size(); ++i) {
      labels.push_back(o.channels[i].label);
      running.push_back(&chains[i].canceller());
    }
    pipeline::save_chains(o.save_chain, labels, running);
  }
  FileSummary done{summary + input.string() + ": " + std::to_string(chains.size()) + " channels in one pass.",
                   {{"input", input.string()}, {"channels", std::move(channels)}}};
  done.prose += timing(start, in.samples() * chains.size(), done.figures);
  return done;
}

// A file clean writes after the cleaning (the summary, an EDF, the saved
// chain) is checked before it: a folder that is not there is bad usage,
// not an error after minutes of work.
void check_folder_of(const std::string& file, const char* flag) {
  if (file.empty()) return;
  const auto folder = fs::path(file).parent_path();
  if (folder.empty() || fs::is_directory(folder)) return;
  throw CLI::ValidationError(flag, file + ": the folder " + folder.string() +
                                       (fs::exists(folder) ? " is not a folder" : " does not exist"));
}

}  // namespace

int run_clean(CleanOptions& o) {
  read_config(o);
  check_folder_of(o.output, "-o");
  check_folder_of(o.summary_file, "--summary");
  check_folder_of(o.save_chain, "--save-chain");
  check_folder_of(o.weight_distances, "--weight-distances");
  if (!o.read.stream.empty()) {
    for (const auto& input : o.inputs) {
      if (io::file_kind(input) != io::FileKind::xdf) {
        throw CLI::ValidationError("--stream", input + ": not an XDF file; --stream chooses a stream of an XDF recording");
      }
    }
  }
  if (o.inputs.size() > 1 && o.output_dir.empty()) {
    throw CLI::ValidationError("several inputs need -O OUTDIR (one output per input)");
  }
  if (o.output.empty() == o.output_dir.empty()) throw CLI::ValidationError("give exactly one of -o OUTPUT and -O OUTDIR");
  const bool all_channels = !o.channels.empty();
  if (all_channels && !o.weight_distances.empty()) {
    throw CLI::ValidationError("--weight-distances", "names one file: use it with --channel LABEL");
  }
  if (!o.output.empty()) {
    const auto summary = all_channels ? clean_channels(o, o.inputs.front(), o.output, false)
                                      : clean_one(o, o.inputs.front(), o.output, true);
    if (!o.json) std::printf("%s\n", summary.prose.c_str());
    write_json_summary(o, {summary.figures}, {});
    return 0;
  }
  if (fs::exists(o.output_dir) && !fs::is_directory(o.output_dir)) {
    throw CLI::ValidationError("--output-dir", o.output_dir + ": exists and is not a folder");
  }
  if (!o.weight_distances.empty() || (!o.save_chain.empty() && !(all_channels && o.inputs.size() == 1))) {
    throw CLI::ValidationError("--weight-distances and --save-chain name one file: use them with -o, one input at a time");
  }
  // One output per input name: two inputs with the same stem would overwrite each other.
  std::vector<std::string> stems;
  for (const auto& in : o.inputs) stems.push_back(fs::path(in).stem().string());
  std::sort(stems.begin(), stems.end());
  if (const auto dup = std::adjacent_find(stems.begin(), stems.end()); dup != stems.end()) {
    throw CLI::ValidationError("two inputs are named '" + *dup + "': their outputs in " + o.output_dir +
                               " would overwrite each other");
  }
  fs::create_directories(o.output_dir);
  std::atomic<std::size_t> next{0};
  std::mutex lock;
  std::vector<std::string> failures;
  std::vector<std::optional<nlohmann::json>> figures(o.inputs.size());
  const auto worker = [&] {
    for (std::size_t i; (i = next++) < o.inputs.size();) {
      const fs::path in = o.inputs[i];
      const fs::path outp = fs::path(o.output_dir) / (in.stem().string() + "." + o.output_format);
      try {
        auto summary = all_channels ? clean_channels(o, in, o.output_dir, true) : clean_one(o, in, outp, false);
        std::lock_guard g(lock);
        figures[i] = std::move(summary.figures);
        if (o.json) continue;
        std::printf("%s\n", summary.prose.c_str());
        std::fflush(stdout);
      } catch (const std::exception& e) {
        std::lock_guard g(lock);
        failures.push_back(e.what());
        std::fprintf(stderr, "dnfkit clean: %s\n", e.what());
      }
    }
  };
  std::vector<std::thread> pool;
  for (unsigned j = 0; j < std::max(1u, o.jobs); ++j) pool.emplace_back(worker);
  for (auto& t : pool) t.join();
  if (!failures.empty()) {
    std::fprintf(stderr, "dnfkit clean: %zu of %zu files failed:\n", failures.size(), o.inputs.size());
    for (const auto& f : failures) std::fprintf(stderr, "  %s\n", f.c_str());
  }
  std::vector<nlohmann::json> files;
  for (auto& f : figures) {
    if (f) files.push_back(std::move(*f));
  }
  if (o.inputs.size() > 1) {
    // The batch's last line (on stderr beside --json's document).
    std::fprintf(o.json ? stderr : stdout, "%zu of %zu files cleaned\n", files.size(), o.inputs.size());
  }
  write_json_summary(o, files, failures);
  return failures.empty() ? 0 : 1;
}

nlohmann::json clean_file(const std::filesystem::path& input, const std::filesystem::path& output,
                          const std::filesystem::path& config, std::size_t threads) {
  CleanOptions o;
  o.inputs = {input.string()};
  o.output = output.string();
  o.config_file = config.string();
  o.quiet = true;
  o.threads = threads;
  read_config(o);
  auto summary = o.channels.empty() ? clean_one(o, input, output, false) : clean_channels(o, input, output, false);
  return std::move(summary.figures);
}

}  // namespace dnfkit::tools
