#include "dnfkit/dsp/lms.hpp"

#include "dnfkit/dsp/format.hpp"

namespace dnfkit::dsp {

void LmsConfig::validate() const {
  if (taps == 0) throw std::invalid_argument("LmsConfig: taps must be at least 1, got 0");
  if (!std::isfinite(step) || step <= 0.0) {
    throw std::invalid_argument("LmsConfig: step " + format_number(step) +
                                " must be positive and finite");
  }
  if (normalised && step >= 2.0) {
    throw std::invalid_argument("LmsConfig: NLMS step " + format_number(step) +
                                " must be below 2 to be stable");
  }
  if (!std::isfinite(regulariser) || regulariser <= 0.0) {
    throw std::invalid_argument("LmsConfig: regulariser " + format_number(regulariser) +
                                " must be positive and finite");
  }
}

}  // namespace dnfkit::dsp
