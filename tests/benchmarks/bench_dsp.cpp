// Throughput of the dsp kernels. Each kernel has a baseline measured in the
// same run, so figures can be quoted as ratios:
//  - biquad cascade vs a textbook direct-form-I loop over the same sections;
//  - FIR on the double-buffered delay line vs a modulo-indexed ring buffer;
//  - Welch on one hour at 500 Hz, also as a multiple of real time.

#include <benchmark/benchmark.h>

#include <vector>

#include "dnfkit/dsp/biquad.hpp"
#include "dnfkit/dsp/butterworth.hpp"
#include "dnfkit/dsp/fir.hpp"
#include "dnfkit/dsp/lms.hpp"
#include "dnfkit/dsp/welch.hpp"
#include "support/reference.hpp"

using namespace dnfkit::dsp;

namespace {

// Samples processed by all iterations, for items_per_second.
void count_samples(benchmark::State& state, std::size_t per_iteration) {
  state.SetItemsProcessed(state.iterations() * static_cast<std::int64_t>(per_iteration));
}

const std::vector<double>& noise() {
  static const auto x = dnfkit::test::splitmix64_uniform(99, 1 << 16);
  return x;
}

void BM_BiquadCascade(benchmark::State& state) {
  BiquadCascade<double> f(butterworth_lowpass(static_cast<int>(state.range(0)), 500.0, 40.0));
  const auto& x = noise();
  std::vector<double> y(x.size());
  for (auto _ : state) {
    f.filter(std::span<const double>(x), std::span<double>(y));
    benchmark::DoNotOptimize(y.data());
  }
  count_samples(state, x.size());
}
BENCHMARK(BM_BiquadCascade)->Arg(2)->Arg(4)->Arg(8)->Arg(16);

void BM_BiquadBaselineDirectForm1(benchmark::State& state) {
  const auto sections = butterworth_lowpass(static_cast<int>(state.range(0)), 500.0, 40.0);
  std::vector<double> x1(sections.size()), x2(sections.size()), y1(sections.size()), y2(sections.size());
  const auto& x = noise();
  std::vector<double> y(x.size());
  for (auto _ : state) {
    for (std::size_t n = 0; n < x.size(); ++n) {
      double v = x[n];
      for (std::size_t s = 0; s < sections.size(); ++s) {
        const auto& c = sections[s];
        const double out = c.b0 * v + c.b1 * x1[s] + c.b2 * x2[s] - c.a1 * y1[s] - c.a2 * y2[s];
        x2[s] = x1[s];
        x1[s] = v;
        y2[s] = y1[s];
        y1[s] = out;
        v = out;
      }
      y[n] = v;
    }
    benchmark::DoNotOptimize(y.data());
  }
  count_samples(state, x.size());
}
BENCHMARK(BM_BiquadBaselineDirectForm1)->Arg(2)->Arg(4)->Arg(8)->Arg(16);

void BM_Fir(benchmark::State& state) {
  FirFilter<double> f(firwin(static_cast<std::size_t>(state.range(0)), BandType::lowpass, 500.0, 40.0));
  const auto& x = noise();
  std::vector<double> y(x.size());
  for (auto _ : state) {
    f.filter(std::span<const double>(x), std::span<double>(y));
    benchmark::DoNotOptimize(y.data());
  }
  count_samples(state, x.size());
}
BENCHMARK(BM_Fir)->Arg(33)->Arg(65)->Arg(255);

void BM_FirBaselineModuloRing(benchmark::State& state) {
  const auto taps = firwin(static_cast<std::size_t>(state.range(0)), BandType::lowpass, 500.0, 40.0);
  std::vector<double> ring(taps.size(), 0.0);
  std::size_t head = 0;
  const auto& x = noise();
  std::vector<double> y(x.size());
  for (auto _ : state) {
    for (std::size_t n = 0; n < x.size(); ++n) {
      ring[head] = x[n];
      double acc = 0.0;
      for (std::size_t k = 0; k < taps.size(); ++k) acc += taps[k] * ring[(head + taps.size() - k) % taps.size()];
      head = (head + 1) % taps.size();
      y[n] = acc;
    }
    benchmark::DoNotOptimize(y.data());
  }
  count_samples(state, x.size());
}
BENCHMARK(BM_FirBaselineModuloRing)->Arg(33)->Arg(65)->Arg(255);

void BM_NlmsFilterAndUpdate(benchmark::State& state) {
  LmsFilter<double> lms({.taps = static_cast<std::size_t>(state.range(0)), .step = 0.1, .normalised = true});
  const auto& x = noise();
  for (auto _ : state) {
    for (std::size_t n = 1; n < x.size(); ++n) lms.update(x[n - 1] - lms.filter(x[n]));
    benchmark::DoNotOptimize(lms.weights().data());
  }
  count_samples(state, (x.size() - 1));
}
BENCHMARK(BM_NlmsFilterAndUpdate)->Arg(32)->Arg(250);

void BM_WelchOneHourAt500Hz(benchmark::State& state) {
  const double fs = 500.0;
  const auto x = dnfkit::test::splitmix64_uniform(100, static_cast<std::size_t>(3600 * fs));
  Welch welch({.fs = fs, .nperseg = static_cast<std::size_t>(state.range(0))});
  for (auto _ : state) {
    auto s = welch.estimate(x);
    benchmark::DoNotOptimize(s.power.data());
  }
  count_samples(state, x.size());
  // Seconds of signal analysed per second of compute.
  state.counters["x_realtime"] = benchmark::Counter(3600.0 * static_cast<double>(state.iterations()),
                                                    benchmark::Counter::kIsRate);
}
BENCHMARK(BM_WelchOneHourAt500Hz)->Arg(500)->Arg(2048)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
