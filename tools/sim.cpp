// `dnfkit sim`: writes a simulated ring-electrode recording with ground truth.

#include <cstdio>
#include <filesystem>
#include <stdexcept>
#include <memory>

#include "commands.hpp"
#include "dnfkit/datasets/glasgow.hpp"
#include "dnfkit/datasets/simulator.hpp"
#include "dnfkit/io/recording.hpp"

namespace dnfkit::tools {
namespace {

struct SimOptions {
  std::string output, model = "ring", glasgow;
  datasets::SimConfig config;
};

// A participant folder of the Glasgow data set's layout: rawp300.tsv from
// the ring model at 250 Hz, jawclench.tsv from the published model at 500 Hz.
int run_glasgow(const SimOptions& o) {
  std::filesystem::create_directories(o.glasgow);
  auto p300 = o.config;
  p300.model = datasets::SimModel::ring;
  p300.fs = 250.0;
  auto jaw = o.config;
  jaw.model = datasets::SimModel::published;
  datasets::write_glasgow(o.glasgow, "p300", datasets::simulate(p300));
  datasets::write_glasgow(o.glasgow, "jawclench", datasets::simulate(jaw));
  std::printf("wrote %s/rawp300.tsv (250 Hz) and %s/jawclench.tsv (500 Hz), seed %llu\n", o.glasgow.c_str(),
              o.glasgow.c_str(), static_cast<unsigned long long>(o.config.seed));
  return 0;
}

int run_sim(SimOptions& o) {
  if (!o.glasgow.empty()) return run_glasgow(o);
  if (o.output.empty()) throw std::runtime_error("give -o FILE (or --glasgow DIR)");
  o.config.model = datasets::parse_sim_model(o.model);
  const auto rec = datasets::simulate(o.config);
  io::Recording out;
  out.fs = rec.fs;
  // The layout of the data sets (index, inner, outer, trigger), then the truth.
  out.labels = {"sample", "inner", "outer", "trigger", "clean", "noise"};
  std::vector<double> index(rec.inner.size());
  for (std::size_t i = 0; i < index.size(); ++i) index[i] = static_cast<double>(i);
  out.channels = {index, rec.inner, rec.outer, rec.trigger, rec.clean, rec.noise};
  if (io::file_kind(o.output) != io::FileKind::text) {
    out.channels.erase(out.channels.begin());
    out.labels.erase(out.labels.begin());
    for (std::size_t i = 0; i < rec.trigger.size(); ++i) {
      if (rec.trigger[i] > 0.5) out.events.push_back({i, "P300"});
    }
  }
  io::write_recording(o.output, out);
  std::printf("wrote %s: %zu samples at %g Hz (%s model, seed %llu)\n", o.output.c_str(), rec.inner.size(), rec.fs,
              o.model.c_str(), static_cast<unsigned long long>(o.config.seed));
  return 0;
}

}  // namespace

Action add_sim_command(CLI::App& app) {
  auto o = std::make_shared<SimOptions>();
  auto* cmd = app.add_subcommand("sim", "Simulate a two-channel ring-electrode recording with ground truth");
  cmd->add_option("-o,--output", o->output, "Output file (.tsv, .edf, .wav, ...)");
  cmd->add_option("--glasgow", o->glasgow, "Write a participant folder in the Glasgow data set's layout instead");
  cmd->add_option("--seconds", o->config.seconds, "Duration in s");
  cmd->add_option("--seed", o->config.seed, "Random seed");
  cmd->add_option("--fs", o->config.fs, "Sampling rate in Hz (ring model)");
  cmd->add_option("--model", o->model, "ring (default) or published")->check(CLI::IsMember({"ring", "published"}));
  cmd->add_option("--crosstalk", o->config.crosstalk, "Fraction of the signal in the ring electrode (ring model)");
  return [o] { return run_sim(*o); };
}

}  // namespace dnfkit::tools
