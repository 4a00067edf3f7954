#pragma once
// Window functions as scipy.signal.get_window computes them.

#include <cstddef>
#include <string>
#include <vector>

namespace dnfkit::dsp {

enum class WindowType { boxcar, hann, hamming, blackman, kaiser };

struct Window {
  WindowType type = WindowType::hann;
  double beta = 0.0;  ///< Kaiser shape parameter; ignored by the others.

  static Window kaiser(double beta) { return {WindowType::kaiser, beta}; }
};

/// Symmetric windows are for filter design (scipy fftbins=False); periodic
/// ones for spectral analysis (fftbins=True: N + 1 symmetric, last dropped).
enum class WindowSymmetry { symmetric, periodic };

std::vector<double> make_window(const Window& window, std::size_t length, WindowSymmetry symmetry);

/// Parses "boxcar", "hann", "hamming", "blackman" (kaiser needs a beta).
WindowType parse_window_type(const std::string& name);
std::string to_string(WindowType type);

}  // namespace dnfkit::dsp
