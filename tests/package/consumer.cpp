#include <dnfkit/dsp/biquad.hpp>
#include <dnfkit/dsp/butterworth.hpp>
#include <dnfkit/dsp/welch.hpp>

#include <cmath>
#include <cstdio>
#include <vector>

int main() {
  dnfkit::dsp::BiquadCascade<double> f(dnfkit::dsp::butterworth_lowpass(4, 250.0, 30.0));
  std::vector<double> y(1000);
  for (double& v : y) v = f.filter(1.0);
  dnfkit::dsp::Welch welch({.fs = 250.0, .nperseg = 250});
  const auto s = welch.estimate(y);
  // A settled low-pass passes DC with unit gain.
  const bool ok = std::abs(y.back() - 1.0) < 1e-9 && s.power.size() == 126;
  std::printf("consumer: %s\n", ok ? "ok" : "WRONG");
  return ok ? 0 : 1;
}
