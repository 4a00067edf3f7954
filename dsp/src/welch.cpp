#include "dnfkit/dsp/welch.hpp"

#include <fftw3.h>

#include <algorithm>
#include <cmath>
#include <mutex>
#include <stdexcept>
#include <string>

#include "dnfkit/dsp/format.hpp"

namespace dnfkit::dsp {
namespace {

// FFTW's planner is not thread-safe; execution with a plan is.
std::mutex& planner_mutex() {
  static std::mutex m;
  return m;
}

WelchConfig completed(WelchConfig c) {
  if (!std::isfinite(c.fs) || c.fs <= 0.0) {
    throw std::invalid_argument("welch: fs " + format_number(c.fs) + " must be positive and finite");
  }
  if (c.nperseg == 0) throw std::invalid_argument("welch: nperseg must be at least 1, got 0");
  if (!c.noverlap) c.noverlap = c.nperseg / 2;
  if (!c.nfft) c.nfft = c.nperseg;
  if (*c.noverlap >= c.nperseg) {
    throw std::invalid_argument("welch: noverlap " + std::to_string(*c.noverlap) +
                                " must be less than nperseg " + std::to_string(c.nperseg));
  }
  if (*c.nfft < c.nperseg) {
    throw std::invalid_argument("welch: nfft " + std::to_string(*c.nfft) +
                                " must be at least nperseg " + std::to_string(c.nperseg));
  }
  return c;
}

// Bias of the median of n chi-squared(2) estimates (scipy's _median_bias).
double median_bias(std::size_t n) {
  double bias = 1.0;
  for (std::size_t k = 1; k <= (n - 1) / 2; ++k) {
    const double ii = 2.0 * static_cast<double>(k);
    bias += 1.0 / (ii + 1.0) - 1.0 / ii;
  }
  return bias;
}

double median(std::vector<double>& v) {
  const auto mid = v.begin() + static_cast<std::ptrdiff_t>(v.size() / 2);
  std::nth_element(v.begin(), mid, v.end());
  if (v.size() % 2 == 1) return *mid;
  const double upper = *mid;
  const double lower = *std::max_element(v.begin(), mid);
  return (lower + upper) / 2.0;
}

}  // namespace

struct Welch::Impl {
  WelchConfig config;
  std::vector<double> window;
  double scale = 1.0;
  std::size_t bins = 0;
  double* input = nullptr;
  fftw_complex* output = nullptr;
  fftw_plan plan = nullptr;

  explicit Impl(const WelchConfig& c) : config(completed(c)) {
    const std::size_t nfft = *config.nfft;
    window = make_window(config.window, config.nperseg, WindowSymmetry::periodic);
    double sum = 0.0, sum_sq = 0.0;
    for (double w : window) {
      sum += w;
      sum_sq += w * w;
    }
    scale = config.scaling == SpectrumScaling::density ? 1.0 / (config.fs * sum_sq) : 1.0 / (sum * sum);
    bins = nfft / 2 + 1;
    std::lock_guard lock(planner_mutex());
    input = fftw_alloc_real(nfft);
    output = fftw_alloc_complex(bins);
    if (input == nullptr || output == nullptr) {
      release();
      throw std::bad_alloc();
    }
    plan = fftw_plan_dft_r2c_1d(static_cast<int>(nfft), input, output, FFTW_ESTIMATE);
    if (plan == nullptr) {
      release();
      throw std::runtime_error("welch: FFTW could not plan a transform of length " +
                               std::to_string(nfft));
    }
  }
  ~Impl() {
    std::lock_guard lock(planner_mutex());
    release();
  }
  Impl(const Impl&) = delete;
  Impl& operator=(const Impl&) = delete;

  void release() noexcept {
    if (plan != nullptr) fftw_destroy_plan(plan);
    fftw_free(input);
    fftw_free(output);
    plan = nullptr;
    input = nullptr;
    output = nullptr;
  }
};

Welch::Welch(const WelchConfig& config) : impl_(std::make_unique<Impl>(config)) {}
Welch::~Welch() = default;
Welch::Welch(Welch&&) noexcept = default;
Welch& Welch::operator=(Welch&&) noexcept = default;

const WelchConfig& Welch::config() const noexcept { return impl_->config; }

PowerSpectrum Welch::estimate(std::span<const double> x) {
  const auto& c = impl_->config;
  const std::size_t nperseg = c.nperseg, nfft = *c.nfft, step = nperseg - *c.noverlap;
  if (x.size() < nperseg) {
    throw std::invalid_argument("welch: signal of " + std::to_string(x.size()) +
                                " samples is shorter than nperseg " + std::to_string(nperseg));
  }
  for (std::size_t i = 0; i < x.size(); ++i) {
    if (!std::isfinite(x[i])) {
      throw std::invalid_argument("welch: sample " + std::to_string(i) + " is not finite (" +
                                  format_number(x[i]) + ")");
    }
  }
  const std::size_t segments = (x.size() - *c.noverlap) / step;
  const std::size_t bins = impl_->bins;

  // periodograms[bin * segments + segment], so that the median sees a row.
  std::vector<double> periodograms(bins * segments);
  double* in = impl_->input;
  for (std::size_t s = 0; s < segments; ++s) {
    const double* seg = x.data() + s * step;
    double mean = 0.0;
    if (c.detrend == Detrend::constant) {
      for (std::size_t i = 0; i < nperseg; ++i) mean += seg[i];
      mean /= static_cast<double>(nperseg);
    }
    for (std::size_t i = 0; i < nperseg; ++i) in[i] = impl_->window[i] * (seg[i] - mean);
    for (std::size_t i = nperseg; i < nfft; ++i) in[i] = 0.0;
    fftw_execute(impl_->plan);
    for (std::size_t k = 0; k < bins; ++k) {
      const double re = impl_->output[k][0], im = impl_->output[k][1];
      double p = (re * re + im * im) * impl_->scale;
      // One-sided: fold negative frequencies, except DC and (even nfft) Nyquist.
      const bool unpaired = k == 0 || (nfft % 2 == 0 && k == bins - 1);
      if (!unpaired) p *= 2.0;
      periodograms[k * segments + s] = p;
    }
  }

  PowerSpectrum out;
  out.scaling = c.scaling;
  out.resolution = c.fs / static_cast<double>(nfft);
  out.segments = segments;
  out.frequencies.resize(bins);
  out.power.resize(bins);
  std::vector<double> row(segments);
  // numpy.fft.rfftfreq's arithmetic, so that band edges select the same bins.
  const double bin_width = 1.0 / (static_cast<double>(nfft) * (1.0 / c.fs));
  for (std::size_t k = 0; k < bins; ++k) {
    out.frequencies[k] = static_cast<double>(k) * bin_width;
    const double* r = periodograms.data() + k * segments;
    if (c.average == SpectrumAverage::mean || segments == 1) {
      double sum = 0.0;
      for (std::size_t s = 0; s < segments; ++s) sum += r[s];
      out.power[k] = sum / static_cast<double>(segments);
    } else {
      row.assign(r, r + segments);
      out.power[k] = median(row) / median_bias(segments);
    }
  }
  return out;
}

double band_power(const PowerSpectrum& spectrum, double f_low, double f_high) {
  if (!(f_low <= f_high)) {
    throw std::invalid_argument("band_power: lower edge " + format_number(f_low) +
                                " Hz is above the upper edge " + format_number(f_high) + " Hz");
  }
  double sum = 0.0;
  std::size_t bins = 0;
  for (std::size_t k = 0; k < spectrum.power.size(); ++k) {
    const double f = spectrum.frequencies[k];
    if (f >= f_low && f <= f_high) {
      sum += spectrum.power[k];
      ++bins;
    }
  }
  // An empty band would read as "no power": a wrong answer, not a small one.
  if (bins == 0) {
    throw std::invalid_argument("band_power: no frequency bin lies in " + format_number(f_low) + " .. " +
                                format_number(f_high) + " Hz (bins every " + format_number(spectrum.resolution) + " Hz)");
  }
  return spectrum.scaling == SpectrumScaling::density ? sum * spectrum.resolution : sum;
}

SpectrumScaling parse_scaling(const std::string& name) {
  if (name == "density") return SpectrumScaling::density;
  if (name == "spectrum") return SpectrumScaling::spectrum;
  throw std::invalid_argument("unknown scaling '" + name + "' (expected density or spectrum)");
}

SpectrumAverage parse_average(const std::string& name) {
  if (name == "mean") return SpectrumAverage::mean;
  if (name == "median") return SpectrumAverage::median;
  throw std::invalid_argument("unknown average '" + name + "' (expected mean or median)");
}

}  // namespace dnfkit::dsp
