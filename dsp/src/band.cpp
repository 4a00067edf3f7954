#include "dnfkit/dsp/band.hpp"

#include <cmath>
#include <stdexcept>
#include <string>

#include "dnfkit/dsp/format.hpp"

namespace dnfkit::dsp {
namespace {

void validate_edge(std::string_view design, const char* edge, double f, double fs) {
  if (!std::isfinite(f) || f <= 0.0 || f >= fs / 2.0) {
    throw std::invalid_argument(std::string(design) + ": " + edge + " frequency " + format_number(f) +
                                " Hz must lie strictly between 0 and fs/2 = " + format_number(fs / 2.0) + " Hz");
  }
}

}  // namespace

void validate_band(std::string_view design, BandType type, double fs, double low, double high) {
  if (!std::isfinite(fs) || fs <= 0.0) {
    throw std::invalid_argument(std::string(design) + ": sampling rate " + format_number(fs) +
                                " Hz must be positive and finite");
  }
  const bool two_edges = has_two_edges(type);
  validate_edge(design, two_edges ? "lower edge" : "cut-off", low, fs);
  if (!two_edges) return;
  validate_edge(design, "upper edge", high, fs);
  if (!(low < high)) {
    throw std::invalid_argument(std::string(design) + ": lower edge " + format_number(low) +
                                " Hz must be below the upper edge " + format_number(high) + " Hz");
  }
}

}  // namespace dnfkit::dsp
