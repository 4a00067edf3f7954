#include "dnfkit/dsp/window.hpp"

#include "dnfkit/dsp/format.hpp"

#include <cmath>
#include <initializer_list>
#include <numbers>
#include <stdexcept>

namespace dnfkit::dsp {
namespace {

// scipy.signal.windows.general_cosine: sum_k a_k cos(k * fac) with fac =
// linspace(-pi, pi, M).
std::vector<double> general_cosine(std::size_t m, std::initializer_list<double> a) {
  std::vector<double> w(m, 0.0);
  const double step = 2.0 * std::numbers::pi / static_cast<double>(m - 1);
  for (std::size_t i = 0; i < m; ++i) {
    const double fac = (i + 1 == m) ? std::numbers::pi
                                    : static_cast<double>(i) * step - std::numbers::pi;
    double k = 0.0;
    for (double ak : a) {
      w[i] += ak * std::cos(k * fac);
      k += 1.0;
    }
  }
  return w;
}

std::vector<double> kaiser(std::size_t m, double beta) {
  std::vector<double> w(m);
  const double alpha = static_cast<double>(m - 1) / 2.0;
  const double norm = std::cyl_bessel_i(0.0, beta);
  for (std::size_t i = 0; i < m; ++i) {
    const double r = (static_cast<double>(i) - alpha) / alpha;
    w[i] = std::cyl_bessel_i(0.0, beta * std::sqrt(1.0 - r * r)) / norm;
  }
  return w;
}

std::vector<double> symmetric(const Window& window, std::size_t m) {
  if (m <= 1) return std::vector<double>(m, 1.0);
  switch (window.type) {
    case WindowType::boxcar: return std::vector<double>(m, 1.0);
    case WindowType::hann: return general_cosine(m, {0.5, 0.5});
    case WindowType::hamming: return general_cosine(m, {0.54, 0.46});
    case WindowType::blackman: return general_cosine(m, {0.42, 0.50, 0.08});
    case WindowType::kaiser: return kaiser(m, window.beta);
  }
  throw std::invalid_argument("make_window: unknown window type");
}

}  // namespace

std::vector<double> make_window(const Window& window, std::size_t length, WindowSymmetry symmetry) {
  if (length == 0) throw std::invalid_argument("make_window: length must be at least 1, got 0");
  if (window.type == WindowType::kaiser && (!std::isfinite(window.beta) || window.beta < 0.0)) {
    throw std::invalid_argument("make_window: Kaiser beta " + format_number(window.beta) +
                                " must be finite and non-negative");
  }
  if (symmetry == WindowSymmetry::symmetric) return symmetric(window, length);
  auto w = symmetric(window, length + 1);
  w.pop_back();
  return w;
}

WindowType parse_window_type(const std::string& name) {
  if (name == "boxcar") return WindowType::boxcar;
  if (name == "hann") return WindowType::hann;
  if (name == "hamming") return WindowType::hamming;
  if (name == "blackman") return WindowType::blackman;
  if (name == "kaiser") return WindowType::kaiser;
  throw std::invalid_argument("unknown window '" + name +
                              "' (expected boxcar, hann, hamming, blackman or kaiser)");
}

std::string to_string(WindowType type) {
  switch (type) {
    case WindowType::boxcar: return "boxcar";
    case WindowType::hann: return "hann";
    case WindowType::hamming: return "hamming";
    case WindowType::blackman: return "blackman";
    case WindowType::kaiser: return "kaiser";
  }
  return "unknown";
}

}  // namespace dnfkit::dsp
