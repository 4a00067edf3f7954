// `dnfkit psd`: the Welch power spectral density of one column, with the
// arguments and numbers of scipy.signal.welch.

#include <cstdio>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>

#include "analysis.hpp"
#include "commands.hpp"
#include "dnfkit/dsp/welch.hpp"
#include "dnfkit/dsp/window.hpp"

namespace dnfkit::tools {
namespace {

struct PsdOptions {
  std::string file, column, output;
  std::optional<double> fs;
  std::optional<std::size_t> nperseg, noverlap, nfft;
  std::string window = "hann", scaling = "density", average = "mean", detrend = "constant";
  bool json = false;
};

int run_psd(const PsdOptions& o) {
  const auto rec = load_recording(o.file, o.fs);
  const auto index = column_index(rec, o.column, "PSD");
  const auto x = finite_column(rec, index, "PSD");
  dsp::WelchConfig c{.fs = rec.fs,
                     .window = {dsp::parse_window_type(o.window), 0.0},
                     .nperseg = o.nperseg.value_or(256),
                     .noverlap = o.noverlap,
                     .nfft = o.nfft,
                     .detrend = o.detrend == "none" ? dsp::Detrend::none : dsp::Detrend::constant,
                     .scaling = dsp::parse_scaling(o.scaling),
                     .average = dsp::parse_average(o.average)};
  if (c.nperseg > x.size()) {
    // As scipy: a segment longer than the data is shortened to it.
    std::fprintf(stderr, "dnfkit psd: nperseg %zu is longer than the %zu samples of %s; using %zu\n", c.nperseg,
                 x.size(), o.file.c_str(), x.size());
    c.nperseg = x.size();
  }
  dsp::Welch welch(c);
  const auto s = welch.estimate(x);
  std::string text;
  if (o.json) {
    const nlohmann::json j{{"file", o.file},
                           {"column", rec.data.labels.at(index)},
                           {"fs", rec.fs},
                           {"window", o.window},
                           {"nperseg", c.nperseg},
                           {"noverlap", c.noverlap.value_or(c.nperseg / 2)},
                           {"nfft", c.nfft.value_or(c.nperseg)},
                           {"detrend", o.detrend},
                           {"scaling", o.scaling},
                           {"average", o.average},
                           {"segments", s.segments},
                           {"unit", o.scaling == "density" ? "V^2/Hz" : "V^2"},
                           {"freq", s.frequencies},
                           {"psd", s.power}};
    text = j.dump() + "\n";
  } else {
    text = two_column_text("freq\tpsd", s.frequencies, s.power);
  }
  write_text(o.output, text);
  return 0;
}

}  // namespace

Action add_psd_command(CLI::App& app) {
  auto o = std::make_shared<PsdOptions>();
  auto* cmd = app.add_subcommand("psd", "Welch power spectral density of one column (scipy.signal.welch's numbers)");
  cmd->add_option("file", o->file, "Recording (text, audio, EDF/BDF)")->required()->check(CLI::ExistingFile);
  cmd->add_option("--column", o->column, "Column label (Cz_dnf), 1-based number, or the chain's name in a file of one cleaned channel (dnf)")->required();
  cmd->add_option("--fs", o->fs, "Sampling rate in Hz (text files without a time column)")->check(CLI::PositiveNumber);
  cmd->add_option("--nperseg", o->nperseg, "Segment length (default 256)")->check(CLI::PositiveNumber);
  cmd->add_option("--noverlap", o->noverlap, "Overlap (default nperseg/2)");
  cmd->add_option("--nfft", o->nfft, "FFT length >= nperseg (default nperseg)")->check(CLI::PositiveNumber);
  cmd->add_option("--window", o->window, "hann, hamming, boxcar or blackman")
      ->check(CLI::IsMember({"hann", "hamming", "boxcar", "blackman"}));
  cmd->add_option("--scaling", o->scaling, "density (V^2/Hz) or spectrum (V^2)")->check(CLI::IsMember({"density", "spectrum"}));
  cmd->add_option("--average", o->average, "mean or median of the segments")->check(CLI::IsMember({"mean", "median"}));
  cmd->add_option("--detrend", o->detrend, "constant or none")->check(CLI::IsMember({"constant", "none"}));
  cmd->add_flag("--json", o->json, "JSON {\"freq\": [...], \"psd\": [...], ...} instead of two columns");
  cmd->add_option("-o,--output", o->output, "Write to this file (default standard output)");
  return [o] { return run_psd(*o); };
}

}  // namespace dnfkit::tools
