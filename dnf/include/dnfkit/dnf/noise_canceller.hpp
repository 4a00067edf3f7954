#pragma once
// The paper's processing chain for one signal channel: pre-filters, the DNF,
// and the baselines (LMS, NLMS, Laplace) on the same delay, so that every
// output column lines up with the DNF output.
//
//   signal    -> 0.5 Hz high-pass -> mains band-stop -> s
//   reference -> 5 Hz high-pass   -> mains band-stop -> r
//   dnf     = s[n-D] - DNF remover(r[n..n-N+1])
//   lms     = s[n-D] - LMS(r),  nlms = s[n-D] - NLMS(r)
//   laplace = s[n-D] - r[n-D]
//   trigger = trigger[n-D], reference = r[n-D]
// with D the DNF's signal delay.

#include <cstddef>
#include <optional>
#include <span>
#include <vector>

#include "dnfkit/dnf/deep_neuronal_filter.hpp"
#include "dnfkit/dsp/biquad.hpp"
#include "dnfkit/dsp/delay_line.hpp"
#include "dnfkit/dsp/lms.hpp"

namespace dnfkit::dnf {

struct PrefilterConfig {
  bool enabled = true;
  int order = 2;                     ///< Butterworth order of each filter
  double signal_highpass = 0.5;      ///< Hz
  /// Hz. The paper uses 5; 20 keeps more of the EEG out of the reference,
  /// so less of it is cancelled with the noise (signal gain 0.33 -> 0.62 on
  /// the published simulation) while EMG (mostly above 20 Hz) stays in.
  double reference_highpass = 20.0;
  double mains = 50.0;               ///< Hz; 0 = no band-stop
  double mains_width = 2.5;          ///< Hz, the width of the band-stop
};

struct CancellerConfig {
  double fs = 250.0;
  PrefilterConfig prefilter;
  DnfConfig dnf;
  /// The LMS and NLMS baselines see the reference and signal in units of
  /// their running RMS, as the DNF does, so one step suits any recording.
  double lms_step = 2e-4;   ///< LMS: w += step e x (unit-RMS inputs)
  double nlms_step = 0.05;  ///< NLMS: w += step e x / (x.x)
  bool baselines = true;

  void validate() const;
  /// Defaults from the sampling rate: taps = fs / 5 (the paper), delay
  /// taps / 2, learning off for the pre-filters' settling time
  /// (3 fs / 0.5 + taps samples), running RMS over 10 s.
  static CancellerConfig defaults_for(double fs);
  /// Sets the taps and the warm-up that depends on them (the pre-filters'
  /// settling time 3 fs / 0.5 plus the taps).
  void set_taps(std::size_t taps);
};

/// The sections of one pre-filter: high-pass at `highpass` Hz, then the
/// mains band-stop. Empty when pre-filtering is off.
std::vector<dsp::SecondOrderSection> prefilter_sections(const PrefilterConfig& p, double fs, double highpass);

struct CancellerConfig;
/// A known clean signal as the chain's outputs carry it: through the signal
/// pre-filter and delayed by D, for scoring outputs against ground truth.
std::vector<double> clean_as_output(std::span<const double> clean, const CancellerConfig& config);

struct CleanedSample {
  double signal = 0;  ///< the pre-filtered signal, delayed by D
  double dnf = 0;
  double remover = 0;
  double lms = 0;
  double nlms = 0;
  double laplace = 0;
  double trigger = 0;  ///< delayed by D
  double reference = 0;  ///< the pre-filtered reference, delayed by D (laplace = signal - reference)
};

/// T is the DNF net's arithmetic (double, or float for speed); everything
/// else runs in double.
template <class T>
class BasicNoiseCanceller {
 public:
  explicit BasicNoiseCanceller(const CancellerConfig& config);

  CleanedSample process(double signal, double reference, double trigger = 0.0);

  [[nodiscard]] const BasicDeepNeuronalFilter<T>& dnf() const noexcept { return dnf_; }
  [[nodiscard]] BasicDeepNeuronalFilter<T>& dnf() noexcept { return dnf_; }
  [[nodiscard]] std::size_t delay() const noexcept { return dnf_.delay(); }
  [[nodiscard]] const CancellerConfig& config() const noexcept { return config_; }
  /// Non-finite samples seen by the pre-filters.
  [[nodiscard]] std::size_t nonfinite_events() const noexcept;

 private:
  CancellerConfig config_;
  std::optional<dsp::BiquadCascade<double>> signal_prefilter_, reference_prefilter_;
  BasicDeepNeuronalFilter<T> dnf_;
  dsp::DelayLine<double> reference_delay_, trigger_delay_;
  dsp::LmsFilter<double> lms_, nlms_;
};

using NoiseCanceller = BasicNoiseCanceller<double>;
using NoiseCancellerFloat = BasicNoiseCanceller<float>;
extern template class BasicNoiseCanceller<double>;
extern template class BasicNoiseCanceller<float>;

/// One DNF chain per signal channel of an interleaved frame. Each channel
/// names its reference channel; several may share one.
struct ChannelRoute {
  std::size_t signal = 0;
  std::size_t reference = 1;
};

class CancellerBank {
 public:
  CancellerBank(const CancellerConfig& config, std::vector<ChannelRoute> routes, std::size_t frame_width);

  /// frame: frame_width samples of one instant; out: one cleaned (DNF)
  /// sample per route.
  void process(std::span<const double> frame, std::span<double> out);

  [[nodiscard]] std::size_t size() const noexcept { return chains_.size(); }
  [[nodiscard]] const NoiseCanceller& chain(std::size_t i) const { return chains_.at(i); }

 private:
  std::vector<ChannelRoute> routes_;
  std::size_t frame_width_;
  std::vector<NoiseCanceller> chains_;
};

}  // namespace dnfkit::dnf
