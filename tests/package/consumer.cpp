#include <dnfkit/dsp/biquad.hpp>
#include <dnfkit/dsp/butterworth.hpp>
#include <dnfkit/dsp/welch.hpp>
#include <dnfkit/dnf/deep_neuronal_filter.hpp>
#include <dnfkit/io/table.hpp>

#include <cmath>
#include <cstdio>
#include <vector>

int main() {
  dnfkit::dsp::BiquadCascade<double> f(dnfkit::dsp::butterworth_lowpass(4, 250.0, 30.0));
  std::vector<double> y(1000);
  for (double& v : y) v = f.filter(1.0);
  dnfkit::dsp::Welch welch({.fs = 250.0, .nperseg = 250});
  const auto s = welch.estimate(y);
  dnfkit::dnf::DeepNeuronalFilter dnf({.taps = 10});
  double out = 0.0;
  for (int i = 0; i < 100; ++i) out = dnf.filter(std::sin(i * 0.3), std::sin(i * 0.3));
  // A settled low-pass passes DC with unit gain; the DNF runs and stays finite.
  const bool ok = std::abs(y.back() - 1.0) < 1e-9 && s.power.size() == 126 && std::isfinite(out);
  std::printf("consumer: %s\n", ok ? "ok" : "WRONG");
  return ok ? 0 : 1;
}
