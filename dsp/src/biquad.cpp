#include "dnfkit/dsp/biquad.hpp"

#include "dnfkit/dsp/format.hpp"

#include <cmath>
#include <numbers>
#include <stdexcept>
#include <string>

namespace dnfkit::dsp {

std::vector<SecondOrderSection> normalised_sections(std::vector<SecondOrderSection> sections) {
  if (sections.empty()) {
    throw std::invalid_argument("BiquadCascade: needs at least one second-order section, got 0");
  }
  for (std::size_t i = 0; i < sections.size(); ++i) {
    auto& s = sections[i];
    for (double c : {s.b0, s.b1, s.b2, s.a0, s.a1, s.a2}) {
      if (!std::isfinite(c)) {
        throw std::invalid_argument("BiquadCascade: section " + std::to_string(i) +
                                    " has a non-finite coefficient " + format_number(c));
      }
    }
    if (s.a0 == 0.0) {
      throw std::invalid_argument("BiquadCascade: section " + std::to_string(i) + " has a0 = 0");
    }
    const double a0 = s.a0;
    s = {s.b0 / a0, s.b1 / a0, s.b2 / a0, 1.0, s.a1 / a0, s.a2 / a0};
  }
  return sections;
}

std::complex<double> frequency_response(std::span<const SecondOrderSection> sections,
                                        double frequency, double fs) {
  const auto z1 = std::exp(std::complex<double>(0.0, -2.0 * std::numbers::pi * frequency / fs));
  const auto z2 = z1 * z1;
  std::complex<double> h = 1.0;
  for (const auto& s : sections) {
    h *= (s.b0 + s.b1 * z1 + s.b2 * z2) / (s.a0 + s.a1 * z1 + s.a2 * z2);
  }
  return h;
}

}  // namespace dnfkit::dsp
