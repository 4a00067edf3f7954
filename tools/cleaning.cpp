#include "cleaning.hpp"

#include <algorithm>
#include <stdexcept>

namespace dnfkit::tools {

template <class T>
CleanedRecording run_canceller(dnf::BasicNoiseCanceller<T>& chain, double fs, std::span<const double> signal,
                               std::span<const double> reference, std::span<const double> trigger,
                               const ProgressCallback& progress) {
  const std::size_t n = signal.size(), layers = chain.dnf().network().size();
  if (reference.size() != n || trigger.size() != n) {
    throw std::invalid_argument("clean: signal, reference and trigger differ in length");
  }
  CleanedRecording r;
  auto& out = r.output;
  out.fs = fs;
  out.labels = {"time", "signal", "dnf", "remover", "lms", "nlms", "laplace", "trigger", "reference"};
  out.channels.assign(out.labels.size(), std::vector<double>(n));
  r.distances.resize(layers);
  const auto distance_step = std::max<std::size_t>(1, static_cast<std::size_t>(fs / 10));
  for (std::size_t i = 0; i < n; ++i) {
    const auto s = chain.process(signal[i], reference[i], trigger[i]);
    const double values[] = {static_cast<double>(i) / fs, s.signal, s.dnf, s.remover, s.lms, s.nlms, s.laplace,
                             s.trigger, s.reference};
    for (std::size_t c = 0; c < out.channels.size(); ++c) out.channels[c][i] = values[c];
    if (s.trigger > 0.5 && (i == 0 || out.channels[7][i - 1] <= 0.5)) out.events.push_back({i, "trigger"});
    if (i % distance_step == 0) {
      r.distance_times.push_back(static_cast<double>(i) / fs);
      for (std::size_t l = 0; l < layers; ++l) r.distances[l].push_back(chain.dnf().network().weight_distance(l));
    }
    if (progress && ((i & 1023) == 0 || i + 1 == n)) progress(i + 1, n);
  }
  r.delay = chain.delay();
  r.divergences = chain.dnf().divergence_events();
  r.nonfinite = chain.dnf().nonfinite_events() + chain.nonfinite_events();
  return r;
}

template CleanedRecording run_canceller(dnf::BasicNoiseCanceller<double>&, double, std::span<const double>,
                                        std::span<const double>, std::span<const double>, const ProgressCallback&);
template CleanedRecording run_canceller(dnf::BasicNoiseCanceller<float>&, double, std::span<const double>,
                                        std::span<const double>, std::span<const double>, const ProgressCallback&);

CleanedRecording clean(const dnf::CancellerConfig& config, std::span<const double> signal,
                       std::span<const double> reference, std::span<const double> trigger) {
  dnf::NoiseCanceller chain(config);
  return run_canceller(chain, config.fs, signal, reference, trigger);
}

const std::vector<double>& column(const io::Recording& output, const std::string& label) {
  const auto it = std::find(output.labels.begin(), output.labels.end(), label);
  if (it == output.labels.end()) throw std::runtime_error("no column '" + label + "'");
  return output.channels[static_cast<std::size_t>(it - output.labels.begin())];
}

}  // namespace dnfkit::tools
