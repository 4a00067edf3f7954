#include "dnfkit/dsp/fir.hpp"

#include "dnfkit/dsp/format.hpp"

#include <cmath>
#include <numbers>
#include <stdexcept>
#include <string>
#include <utility>

namespace dnfkit::dsp {
namespace {

double numpy_sinc(double x) {
  // numpy.sinc replaces 0 by 1e-20 rather than special-casing it.
  const double y = std::numbers::pi * (x == 0.0 ? 1.0e-20 : x);
  return std::sin(y) / y;
}

}  // namespace

void validate_taps(std::span<const double> taps) {
  if (taps.empty()) throw std::invalid_argument("FirFilter: needs at least one tap, got 0");
  for (std::size_t i = 0; i < taps.size(); ++i) {
    if (!std::isfinite(taps[i])) {
      throw std::invalid_argument("FirFilter: tap " + std::to_string(i) + " is not finite (" +
                                  format_number(taps[i]) + ")");
    }
  }
}

std::vector<double> firwin(std::size_t numtaps, BandType type, double fs, double low, double high,
                           const Window& window, bool scale) {
  if (numtaps == 0) throw std::invalid_argument("firwin: numtaps must be at least 1, got 0");
  validate_band("firwin", type, fs, low, high);
  const bool passes_nyquist = type == BandType::highpass || type == BandType::bandstop;
  if (passes_nyquist && numtaps % 2 == 0) {
    throw std::invalid_argument("firwin: a filter that passes Nyquist needs an odd number of taps, got " +
                                std::to_string(numtaps));
  }

  // Pass bands as (left, right) pairs in units of Nyquist.
  const double nyq = fs / 2.0;
  std::vector<std::pair<double, double>> bands;
  switch (type) {
    case BandType::lowpass: bands = {{0.0, low / nyq}}; break;
    case BandType::highpass: bands = {{low / nyq, 1.0}}; break;
    case BandType::bandpass: bands = {{low / nyq, high / nyq}}; break;
    case BandType::bandstop: bands = {{0.0, low / nyq}, {high / nyq, 1.0}}; break;
  }

  const double alpha = 0.5 * static_cast<double>(numtaps - 1);
  std::vector<double> h(numtaps, 0.0);
  for (std::size_t i = 0; i < numtaps; ++i) {
    const double m = static_cast<double>(i) - alpha;
    for (const auto& [left, right] : bands) {
      h[i] += right * numpy_sinc(right * m);
      h[i] -= left * numpy_sinc(left * m);
    }
  }
  const auto w = make_window(window, numtaps, WindowSymmetry::symmetric);
  for (std::size_t i = 0; i < numtaps; ++i) h[i] *= w[i];

  if (scale) {
    // Unit gain at the centre of the first pass band (DC, Nyquist, or mid-band).
    const auto [left, right] = bands.front();
    const double f = left == 0.0 ? 0.0 : (right == 1.0 ? 1.0 : 0.5 * (left + right));
    double s = 0.0;
    for (std::size_t i = 0; i < numtaps; ++i) {
      s += h[i] * std::cos(std::numbers::pi * (static_cast<double>(i) - alpha) * f);
    }
    for (auto& v : h) v /= s;
  }
  return h;
}

}  // namespace dnfkit::dsp
