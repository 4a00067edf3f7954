// `dnfkit clean`: cleans whole recordings with the DNF chain (and the LMS,
// NLMS and Laplace baselines on the same delay).

#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <toml++/toml.h>
#include <vector>

#include "analysis.hpp"
#include "cleaning.hpp"
#include "commands.hpp"
#include "dnfkit/dnf/noise_canceller.hpp"
#include "dnfkit/dsp/quality.hpp"
#include "dnfkit/io/atomic_file.hpp"
#include "dnfkit/io/recording.hpp"
#include "dnfkit/io/table.hpp"

namespace dnfkit::tools {
namespace {

namespace fs = std::filesystem;

// Settings as given; unset ones fall back to the config file, then to the
// defaults chosen from the sampling rate.
struct CleanOptions {
  std::vector<std::string> inputs;
  std::string output, output_dir, config_file, weight_distances, save_weights, load_weights;
  std::string output_format = "tsv";
  unsigned jobs = 1;
  bool quiet = false;
  std::optional<double> fs;
  std::optional<std::size_t> signal_column, reference_column, trigger_column;
  std::optional<std::size_t> taps, layers, delay, warmup;
  std::optional<double> learning_rate, power_seconds, lms_step, nlms_step;
  std::optional<std::string> activation, output_activation;
  std::optional<std::uint64_t> seed;
  bool no_normalise = false, no_prefilter = false, float_net = false, bias = false, random_output = false;
  std::optional<double> mains, signal_highpass, reference_highpass, mains_width, input_gain, divergence_bound;
  std::optional<std::size_t> prefilter_order;
};

struct Columns {
  std::size_t signal = 0, reference = 0, trigger = 0;  // 1-based, trigger 0 = none
};

template <class T>
void take(const toml::table& t, const char* section, const char* key, std::optional<T>& into) {
  if (into) return;  // the command line wins
  const auto node = t[section][key];
  if (!node) return;
  if constexpr (std::is_same_v<T, std::string>) {
    if (auto v = node.template value<std::string>()) into = *v;
    else throw std::runtime_error(std::string("config: ") + section + "." + key + " must be a string");
  } else if constexpr (std::is_floating_point_v<T>) {
    if (auto v = node.template value<double>()) into = *v;
    else throw std::runtime_error(std::string("config: ") + section + "." + key + " must be a number");
  } else {
    auto v = node.template value<std::int64_t>();
    if (!v || *v < 0) throw std::runtime_error(std::string("config: ") + section + "." + key + " must be a non-negative integer");
    into = static_cast<T>(*v);
  }
}

void read_config_file(CleanOptions& o) {
  if (o.config_file.empty()) return;
  toml::table t;
  try {
    t = toml::parse_file(o.config_file);
  } catch (const toml::parse_error& e) {
    throw std::runtime_error(o.config_file + ":" + std::to_string(e.source().begin.line) + ": " +
                             std::string(e.description()));
  }
  static const std::vector<std::pair<std::string, std::vector<std::string>>> known{
      {"input", {"fs", "signal_column", "reference_column", "trigger_column"}},
      {"dnf", {"taps", "layers", "delay", "warmup", "learning_rate", "activation", "output_activation", "seed",
               "normalise", "power_seconds", "float", "bias", "input_gain", "divergence_bound",
               "random_output_weights"}},
      {"prefilter", {"enabled", "order", "mains", "signal_highpass", "reference_highpass", "mains_width"}},
      {"baselines", {"lms_step", "nlms_step"}}};
  for (const auto& [section, node] : t) {
    const auto it = std::find_if(known.begin(), known.end(), [&](const auto& k) { return k.first == section.str(); });
    if (it == known.end() || !node.is_table()) {
      throw std::runtime_error(o.config_file + ": unknown section [" + std::string(section.str()) + "]");
    }
    for (const auto& [key, value] : *node.as_table()) {
      if (std::find(it->second.begin(), it->second.end(), key.str()) == it->second.end()) {
        throw std::runtime_error(o.config_file + ":" + std::to_string(value.source().begin.line) + ": unknown key " +
                                 std::string(section.str()) + "." + std::string(key.str()));
      }
    }
  }
  take(t, "input", "fs", o.fs);
  take(t, "input", "signal_column", o.signal_column);
  take(t, "input", "reference_column", o.reference_column);
  take(t, "input", "trigger_column", o.trigger_column);
  take(t, "dnf", "taps", o.taps);
  take(t, "dnf", "layers", o.layers);
  take(t, "dnf", "delay", o.delay);
  take(t, "dnf", "warmup", o.warmup);
  take(t, "dnf", "learning_rate", o.learning_rate);
  take(t, "dnf", "activation", o.activation);
  take(t, "dnf", "output_activation", o.output_activation);
  take(t, "dnf", "power_seconds", o.power_seconds);
  std::optional<std::size_t> seed;
  take(t, "dnf", "seed", seed);
  if (seed && !o.seed) o.seed = *seed;
  if (auto n = t["dnf"]["normalise"].value<bool>(); n && !*n) o.no_normalise = true;
  if (auto f = t["dnf"]["float"].value<bool>(); f && *f) o.float_net = true;
  if (auto b = t["dnf"]["bias"].value<bool>(); b && *b) o.bias = true;
  if (auto r = t["dnf"]["random_output_weights"].value<bool>(); r && *r) o.random_output = true;
  take(t, "dnf", "input_gain", o.input_gain);
  take(t, "dnf", "divergence_bound", o.divergence_bound);
  take(t, "prefilter", "order", o.prefilter_order);
  if (auto p = t["prefilter"]["enabled"].value<bool>(); p && !*p) o.no_prefilter = true;
  take(t, "prefilter", "mains", o.mains);
  take(t, "prefilter", "signal_highpass", o.signal_highpass);
  take(t, "prefilter", "reference_highpass", o.reference_highpass);
  take(t, "prefilter", "mains_width", o.mains_width);
  take(t, "baselines", "lms_step", o.lms_step);
  take(t, "baselines", "nlms_step", o.nlms_step);
}

dnf::CancellerConfig canceller_config(const CleanOptions& o, double fs) {
  auto c = dnf::CancellerConfig::defaults_for(fs);
  if (o.taps) c.set_taps(*o.taps);
  if (o.layers) c.dnf.layers = *o.layers;
  if (o.delay) c.dnf.signal_delay = *o.delay;
  if (o.warmup) c.dnf.warmup = *o.warmup;
  if (o.learning_rate) c.dnf.learning_rate = *o.learning_rate;
  if (o.activation) c.dnf.activation = dnf::parse_activation(*o.activation);
  if (o.output_activation) c.dnf.output_activation = dnf::parse_activation(*o.output_activation);
  if (o.seed) c.dnf.seed = *o.seed;
  if (o.power_seconds) c.dnf.power_time_constant = *o.power_seconds * fs;
  c.dnf.normalise = !o.no_normalise;
  c.dnf.bias = o.bias;
  c.dnf.zero_output_weights = !o.random_output;
  if (o.input_gain) c.dnf.input_gain = *o.input_gain;
  if (o.divergence_bound) c.dnf.divergence_bound = *o.divergence_bound;
  if (o.prefilter_order) c.prefilter.order = static_cast<int>(*o.prefilter_order);
  c.prefilter.enabled = !o.no_prefilter;
  if (o.mains) c.prefilter.mains = *o.mains;
  if (o.signal_highpass) c.prefilter.signal_highpass = *o.signal_highpass;
  if (o.reference_highpass) c.prefilter.reference_highpass = *o.reference_highpass;
  if (o.mains_width) c.prefilter.mains_width = *o.mains_width;
  if (o.lms_step) c.lms_step = *o.lms_step;
  if (o.nlms_step) c.nlms_step = *o.nlms_step;
  c.validate();
  return c;
}

Columns columns_for(const CleanOptions& o, const fs::path& input) {
  // The data sets: 1 sample index, 2 signal, 3 reference, 4 trigger. Audio
  // and EDF carry no index column: 1 signal, 2 reference, triggers from
  // annotations.
  const bool text = io::file_kind(input) == io::FileKind::text;
  return {o.signal_column.value_or(text ? 2 : 1), o.reference_column.value_or(text ? 3 : 2),
          o.trigger_column.value_or(text ? 4 : 0)};
}

const std::vector<double>& channel(const io::Recording& r, std::size_t one_based, const char* role,
                                   const fs::path& file) {
  if (one_based == 0 || one_based > r.channels.size()) {
    throw std::runtime_error(file.string() + ": " + role + " column " + std::to_string(one_based) +
                             " does not exist (the file has " + std::to_string(r.channels.size()) + ")");
  }
  return r.channels[one_based - 1];
}

double noise_band_power(const std::vector<double>& x, double fs, std::size_t skip) {
  return dsp::noise_band_power(std::span<const double>(x).subspan(std::min(skip, x.size())), fs);
}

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

// What running the chain over a recording leaves for the summary.
struct ChainResult {
  double before = 0, after = 0;
  std::size_t delay = 0, divergences = 0, nonfinite = 0;
};

template <class T>
ChainResult run_chain(const CleanOptions& o, const dnf::CancellerConfig& config, double fs,
                      const std::vector<double>& signal, const std::vector<double>& reference,
                      const std::vector<double>& trigger, const fs::path& input, const fs::path& output,
                      bool show_progress) {
  dnf::BasicNoiseCanceller<T> chain(config);
  if (!o.load_weights.empty()) {
    std::ifstream w(o.load_weights);
    if (!w) throw std::runtime_error(o.load_weights + ": cannot open");
    chain.dnf() = dnf::BasicDeepNeuronalFilter<T>::load(w);
  }
  const std::size_t n = signal.size();
  Progress progress(show_progress && !o.quiet, input.filename().string());
  auto cleaned = run_canceller(chain, fs, signal, reference, trigger,
                               [&](std::size_t done, std::size_t total) { progress.update(done, total); });
  auto& out = cleaned.output;

  // Noise-band figures for the summary, on the signal and DNF columns.
  const std::size_t skip = std::min(n, config.dnf.warmup);
  ChainResult result{noise_band_power(out.channels[1], fs, skip), noise_band_power(out.channels[2], fs, skip),
                     cleaned.delay, cleaned.divergences, cleaned.nonfinite};
  if (io::file_kind(output) != io::FileKind::text) {
    // Rate-carrying formats need no time column.
    out.channels.erase(out.channels.begin());
    out.labels.erase(out.labels.begin());
  }
  io::write_recording(output, out);
  if (!o.weight_distances.empty()) {
    io::AtomicFile side(o.weight_distances);
    std::vector<std::string> header{"time"};
    std::vector<const std::vector<double>*> cols_out{&cleaned.distance_times};
    for (std::size_t l = 0; l < cleaned.distances.size(); ++l) {
      header.push_back("layer" + std::to_string(l + 1));
      cols_out.push_back(&cleaned.distances[l]);
    }
    io::write_table(side.stream(), header, cols_out);
    side.commit();
  }
  if (!o.save_weights.empty()) {
    io::AtomicFile w(o.save_weights);
    chain.dnf().save(w.stream());
    w.commit();
  }

  return result;
}

std::string clean_one(const CleanOptions& o, const fs::path& input, const fs::path& output, bool show_progress) {
  const auto start = std::chrono::steady_clock::now();
  const auto loaded = load_recording(input, o.fs);
  const io::Recording& in = loaded.data;
  const double fs = loaded.fs;
  const auto cols = columns_for(o, input);
  const auto& signal = channel(in, cols.signal, "signal", input);
  const auto& reference = channel(in, cols.reference, "reference", input);
  std::vector<double> trigger(in.samples(), 0.0);
  if (cols.trigger > 0) {
    trigger = channel(in, cols.trigger, "trigger", input);
  } else {
    for (const auto& e : in.events) {
      if (e.sample < trigger.size()) trigger[e.sample] = 1.0;
    }
  }

  const auto config = canceller_config(o, fs);
  const auto r = o.float_net ? run_chain<float>(o, config, fs, signal, reference, trigger, input, output, show_progress)
                             : run_chain<double>(o, config, fs, signal, reference, trigger, input, output, show_progress);
  const std::size_t n = signal.size();
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  char text[1024];
  std::snprintf(text, sizeof text,
                "%s -> %s: %zu samples (%.1f s at %g Hz), DNF %zu taps, %zu layers, delay %zu samples. "
                "Noise-band (5-%g Hz) power after the warm-up: %.3e before, %.3e after the DNF (%+.1f dB). "
                "Divergence events %zu, non-finite samples %zu. %.2f s wall time, %.0f samples/s.",
                input.string().c_str(), output.string().c_str(), n, static_cast<double>(n) / fs, fs, config.dnf.taps,
                config.dnf.layers, r.delay, std::min(125.0, fs / 2), r.before, r.after,
                10 * std::log10(r.after / r.before), r.divergences, r.nonfinite, seconds,
                static_cast<double>(n) / seconds);
  return text;
}

int run_clean(CleanOptions& o) {
  read_config_file(o);
  if (o.inputs.size() > 1 && o.output_dir.empty()) {
    throw std::runtime_error("several inputs need -O OUTDIR (one output per input)");
  }
  if (o.output.empty() == o.output_dir.empty()) throw std::runtime_error("give exactly one of -o OUTPUT and -O OUTDIR");
  if (!o.output.empty()) {
    std::printf("%s\n", clean_one(o, o.inputs.front(), o.output, true).c_str());
    return 0;
  }
  if (!fs::is_directory(o.output_dir)) throw std::runtime_error(o.output_dir + ": not a folder");
  if (!o.weight_distances.empty() || !o.save_weights.empty()) {
    throw std::runtime_error("--weight-distances and --save-weights name one file: use them with -o, one input at a time");
  }
  // One output per input name: two inputs with the same stem would overwrite each other.
  std::vector<std::string> stems;
  for (const auto& in : o.inputs) stems.push_back(fs::path(in).stem().string());
  std::sort(stems.begin(), stems.end());
  if (const auto dup = std::adjacent_find(stems.begin(), stems.end()); dup != stems.end()) {
    throw std::runtime_error("two inputs are named '" + *dup + "': their outputs in " + o.output_dir +
                             " would overwrite each other");
  }
  std::atomic<std::size_t> next{0};
  std::mutex lock;
  std::vector<std::string> failures;
  const auto worker = [&] {
    for (std::size_t i; (i = next++) < o.inputs.size();) {
      const fs::path in = o.inputs[i];
      const fs::path outp = fs::path(o.output_dir) / (in.stem().string() + "." + o.output_format);
      try {
        const auto summary = clean_one(o, in, outp, false);
        std::lock_guard g(lock);
        std::printf("%s\n", summary.c_str());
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
    return 1;
  }
  return 0;
}

}  // namespace

Action add_clean_command(CLI::App& app) {
  auto o = std::make_shared<CleanOptions>();
  auto* cmd = app.add_subcommand("clean", "Clean recordings with the Deep Neuronal Filter (and LMS/NLMS/Laplace baselines)");
  cmd->add_option("inputs", o->inputs, "Recordings: TSV/CSV text, WAV/FLAC, EDF/BDF")->required()->check(CLI::ExistingFile);
  cmd->add_option("-o,--output", o->output, "Output file (.tsv, .edf, .bdf, .wav, .flac)");
  cmd->add_option("-O,--output-dir", o->output_dir, "Output folder for several inputs");
  cmd->add_option("--format", o->output_format, "Output extension with -O")->check(CLI::IsMember({"tsv", "edf", "bdf", "wav", "flac"}));
  cmd->add_option("-j,--jobs", o->jobs, "Files cleaned at once with -O")->check(CLI::Range(1u, 256u));
  cmd->add_option("--config", o->config_file, "TOML settings ([input], [dnf], [prefilter], [baselines])")->check(CLI::ExistingFile);
  cmd->add_option("--fs", o->fs, "Sampling rate in Hz (required for text files)")->check(CLI::PositiveNumber);
  cmd->add_option("--signal-column", o->signal_column, "1-based column/channel of the signal (default 2 text, 1 audio/EDF)");
  cmd->add_option("--reference-column", o->reference_column, "1-based column/channel of the reference (default 3 text, 2 audio/EDF)");
  cmd->add_option("--trigger-column", o->trigger_column, "1-based trigger column, 0 = none (default 4 text; EDF: annotations)");
  cmd->add_option("--taps", o->taps, "Delay-line taps (default fs/5)")->check(CLI::Range(std::size_t{1}, std::size_t{100000}));
  cmd->add_option("--layers", o->layers, "Layers including the output neuron (default 3)")->check(CLI::Range(std::size_t{1}, std::size_t{64}));
  cmd->add_option("--delay", o->delay, "Signal delay in samples (default taps/2)");
  cmd->add_option("--warmup", o->warmup, "Samples without learning (default 3 fs/0.5 + taps)");
  cmd->add_option("--eta,--learning-rate", o->learning_rate, "DNF learning rate (default 0.01)");
  cmd->add_option("--activation", o->activation, "Hidden activation: tanh, shifted_logistic, relu, linear");
  cmd->add_option("--output-activation", o->output_activation, "Output activation (default linear)");
  cmd->add_option("--seed", o->seed, "Seed of the initial weights");
  cmd->add_option("--power-seconds", o->power_seconds, "Time constant of the running RMS normalisation (default 10 s)");
  cmd->add_flag("--no-normalise", o->no_normalise, "Feed raw values to the net (the published form)");
  cmd->add_flag("--no-prefilter", o->no_prefilter, "Skip the high-pass and mains band-stop pre-filters");
  cmd->add_flag("--float", o->float_net, "Run the DNF's net in single precision (faster)");
  cmd->add_flag("--bias", o->bias, "Give the neurons a bias (off: signals are DC-free)");
  cmd->add_flag("--random-output-weights", o->random_output, "Start the output neuron from random weights (published form)");
  cmd->add_option("--input-gain", o->input_gain, "Multiplies the net's inputs with --no-normalise (published: 1000/taps)");
  cmd->add_option("--divergence-bound", o->divergence_bound, "Net output beyond which the net is reset (default 1000)");
  cmd->add_option("--prefilter-order", o->prefilter_order, "Butterworth order of each pre-filter (default 2)")
      ->check(CLI::Range(std::size_t{1}, std::size_t{16}));
  cmd->add_option("--mains", o->mains, "Mains frequency: 50, 60, or 0 for no band-stop");
  cmd->add_option("--signal-highpass", o->signal_highpass, "Signal high-pass in Hz (default 0.5)");
  cmd->add_option("--reference-highpass", o->reference_highpass, "Reference high-pass in Hz (default 20)");
  cmd->add_option("--mains-width", o->mains_width, "Band-stop width in Hz (default 2.5)");
  cmd->add_option("--lms-step", o->lms_step, "LMS baseline step");
  cmd->add_option("--nlms-step", o->nlms_step, "NLMS baseline step");
  cmd->add_option("--weight-distances", o->weight_distances, "Write per-layer weight distances (TSV, 10 per second)");
  cmd->add_option("--save-weights", o->save_weights, "Write the trained DNF (settings and weights)");
  cmd->add_option("--load-weights", o->load_weights, "Start from a saved DNF")->check(CLI::ExistingFile);
  cmd->add_flag("-q,--quiet", o->quiet, "No progress bar");
  return [o] { return run_clean(*o); };
}

}  // namespace dnfkit::tools
