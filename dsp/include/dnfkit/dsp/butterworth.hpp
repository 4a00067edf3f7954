#pragma once
// Butterworth design: analogue prototype, frequency transformation, bilinear
// transform with pre-warping, and pairing into second-order sections. Each
// step follows scipy.signal (butter, zpk2sos with pairing='nearest'), so the
// sections equal `butter(N, Wn, btype, fs=fs, output='sos')` row for row.

#include <vector>

#include "dnfkit/dsp/band.hpp"
#include "dnfkit/dsp/biquad.hpp"

namespace dnfkit::dsp {

/// Order 1..16. For band-pass and band-stop the order is that of the
/// prototype (scipy's convention): the digital filter has order 2N and N
/// sections. Frequencies in Hz, strictly between 0 and fs / 2.
std::vector<SecondOrderSection> butterworth_lowpass(int order, double fs, double cutoff);
std::vector<SecondOrderSection> butterworth_highpass(int order, double fs, double cutoff);
std::vector<SecondOrderSection> butterworth_bandpass(int order, double fs, double low, double high);
std::vector<SecondOrderSection> butterworth_bandstop(int order, double fs, double low, double high);

/// The same, chosen by band type; `high` is ignored for low/high-pass.
std::vector<SecondOrderSection> butterworth(int order, BandType type, double fs, double low,
                                            double high = 0.0);

}  // namespace dnfkit::dsp
