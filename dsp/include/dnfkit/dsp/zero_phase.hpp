#pragma once
// Offline zero-phase filtering and peak picking, as scipy.signal does them,
// for analyses of whole recordings (never for the streaming chain).

#include <cstddef>
#include <span>
#include <vector>

#include "dnfkit/dsp/biquad.hpp"

namespace dnfkit::dsp {

/// scipy.signal.sosfilt_zi: the state (z1, z2 per section) of the cascade
/// at rest after a unit step, to be scaled by the first input sample.
std::vector<double> sosfilt_zi(std::span<const SecondOrderSection> sections);

/// scipy.signal.sosfiltfilt(sos, x) with its defaults: odd extension by
/// padlen = 3 (2 sections + 1 - trailing zeros) samples at both ends, each
/// pass started from sosfilt_zi. Throws std::invalid_argument when x is not
/// longer than padlen (scipy's condition) or holds a non-finite sample.
std::vector<double> sosfiltfilt(std::span<const SecondOrderSection> sections, std::span<const double> x);

/// scipy.signal.find_peaks(x, height=min_height, distance=min_distance):
/// local maxima (the middle of a flat top, rounded down), at least
/// min_height, and, from the highest down, none closer than
/// ceil(min_distance) samples to a higher one kept.
std::vector<std::size_t> find_peaks(std::span<const double> x, double min_height, double min_distance);

}  // namespace dnfkit::dsp
