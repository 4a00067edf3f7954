// `dnfkit demo`: the paper's inner-channel pre-filter (0.5 Hz high-pass and
// a 50 Hz band-stop, 2nd-order Butterworth) on a generated EEG-like signal
// with a DC offset, slow drift and mains hum; prints how much of each
// component survives.

#include <cmath>
#include <memory>
#include <span>
#include <cstdio>
#include <numbers>
#include <random>
#include <vector>

#include "commands.hpp"
#include "dnfkit/dsp/biquad.hpp"
#include "dnfkit/dsp/butterworth.hpp"
#include "dnfkit/dsp/welch.hpp"

namespace dnfkit::tools {
namespace {

struct DemoOptions {
  double fs = 250.0;
  double seconds = 60.0;
  double mains = 50.0;
  unsigned seed = 1;
};

int run_demo(const DemoOptions& o) {
  using namespace dnfkit::dsp;
  const auto n = static_cast<std::size_t>(o.seconds * o.fs);
  std::mt19937_64 rng(o.seed);
  std::normal_distribution<double> noise(0.0, 2e-6);
  std::vector<double> raw(n);
  for (std::size_t i = 0; i < n; ++i) {
    const double t = static_cast<double>(i) / o.fs;
    raw[i] = 20e-3                                                  // electrode DC offset
             + 1e-3 * std::sin(2 * std::numbers::pi * 0.1 * t)     // drift
             + 10e-6 * std::sin(2 * std::numbers::pi * 10.0 * t)   // alpha
             + 200e-6 * std::sin(2 * std::numbers::pi * o.mains * t)  // mains
             + noise(rng);
  }

  auto sections = butterworth_highpass(2, o.fs, 0.5);
  const auto notch = butterworth_bandstop(2, o.fs, o.mains - 1.25, o.mains + 1.25);
  sections.insert(sections.end(), notch.begin(), notch.end());
  BiquadCascade<double> prefilter(sections);
  std::vector<double> clean(n);
  prefilter.filter(std::span<const double>(raw), std::span<double>(clean));

  // Leave out the filters' settling time (about 3 time constants of 0.5 Hz).
  const auto settle = static_cast<std::size_t>(10.0 * o.fs);
  const auto raw_part = std::span<const double>(raw).subspan(settle);
  const auto clean_part = std::span<const double>(clean).subspan(settle);
  // 1 Hz bins for the EEG bands, 0.05 Hz bins to resolve the 0.1 Hz drift.
  Welch fine({.fs = o.fs, .nperseg = static_cast<std::size_t>(o.fs)});
  Welch coarse({.fs = o.fs, .nperseg = static_cast<std::size_t>(20.0 * o.fs)});
  const auto before = fine.estimate(raw_part), after = fine.estimate(clean_part);
  const auto before_slow = coarse.estimate(raw_part), after_slow = coarse.estimate(clean_part);
  const auto mean = [](std::span<const double> x) {
    double sum = 0.0;
    for (double v : x) sum += v;
    return sum / static_cast<double>(x.size());
  };

  std::printf("dnfkit demo: %.0f s of generated EEG at %.0f Hz through the DNF paper's inner-channel pre-filter\n"
              "(2nd-order Butterworth 0.5 Hz high-pass + %.0f Hz band-stop 2.5 Hz wide); first 10 s skipped\n\n",
              o.seconds, o.fs, o.mains);
  std::printf("%-26s %13s %13s %10s\n", "component", "before", "after", "change dB");
  const double dc_before = mean(raw_part), dc_after = mean(clean_part);
  std::printf("%-26s %13.3e %13.3e %10.1f\n", "DC offset 20 mV (mean, V)", dc_before, dc_after,
              20.0 * std::log10(std::abs(dc_after) / std::abs(dc_before)));
  const auto row = [](const char* name, const PowerSpectrum& b, const PowerSpectrum& a, double lo,
                      double hi) {
    const double pb = band_power(b, lo, hi), pa = band_power(a, lo, hi);
    std::printf("%-26s %13.3e %13.3e %10.1f\n", name, pb, pa, 10.0 * std::log10(pa / pb));
  };
  row("drift 0.1 Hz (V^2)", before_slow, after_slow, 0.05, 0.15);
  row("alpha 9-11 Hz (V^2)", before, after, 9.0, 11.0);
  char mains_label[32];
  std::snprintf(mains_label, sizeof mains_label, "mains %.0f-%.0f Hz (V^2)", o.mains - 1, o.mains + 1);
  row(mains_label, before, after, o.mains - 1.0, o.mains + 1.0);
  std::printf("\nnon-finite samples: %zu\n", prefilter.nonfinite_events());
  return 0;
}

}  // namespace

Action add_demo_command(CLI::App& app) {
  auto options = std::make_shared<DemoOptions>();
  auto* cmd = app.add_subcommand("demo", "Pre-filter a generated EEG-like signal and report what survives");
  cmd->add_option("--fs", options->fs, "Sampling rate in Hz")->check(CLI::PositiveNumber);
  cmd->add_option("--seconds", options->seconds, "Length of the generated signal in s")->check(CLI::Range(20.0, 3600.0));
  cmd->add_option("--mains", options->mains, "Mains frequency in Hz (50 or 60)")->check(CLI::IsMember({50.0, 60.0}));
  cmd->add_option("--seed", options->seed, "Seed of the noise generator");
  return [options] { return run_demo(*options); };
}

}  // namespace dnfkit::tools
