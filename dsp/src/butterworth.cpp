#include "dnfkit/dsp/butterworth.hpp"


#include <algorithm>
#include <cmath>
#include <complex>
#include <limits>
#include <numbers>
#include <stdexcept>
#include <string>
#include <vector>

namespace dnfkit::dsp {
namespace {

using Complex = std::complex<double>;

struct Zpk {
  std::vector<Complex> zeros;
  std::vector<Complex> poles;
  double gain = 1.0;
};

Complex product(const std::vector<Complex>& values, double offset, double sign) {
  // prod(offset + sign * v), multiplied left to right as numpy.prod does.
  Complex result = 1.0;
  for (const auto& v : values) result *= Complex(offset) + sign * v;
  return result;
}

// scipy.signal._cplxreal: conjugate pairs as their upper halves (sorted by
// real part, runs of equal real part by |imag|), then the real values.
std::vector<Complex> upper_halves_then_reals(std::vector<Complex> values) {
  constexpr double tol = 100.0 * std::numeric_limits<double>::epsilon();
  std::stable_sort(values.begin(), values.end(), [](const Complex& a, const Complex& b) {
    if (a.real() != b.real()) return a.real() < b.real();
    return std::abs(a.imag()) < std::abs(b.imag());
  });
  std::vector<Complex> reals, upper, lower;
  for (const auto& v : values) {
    if (std::abs(v.imag()) <= tol * std::abs(v)) {
      reals.emplace_back(v.real(), 0.0);
    } else if (v.imag() > 0) {
      upper.push_back(v);
    } else {
      lower.push_back(v);
    }
  }
  if (upper.size() != lower.size()) {
    throw std::logic_error("butterworth: complex root without a conjugate");
  }
  const auto by_abs_imag = [](const Complex& a, const Complex& b) {
    return std::abs(a.imag()) < std::abs(b.imag());
  };
  for (std::size_t start = 0; start < upper.size();) {
    std::size_t stop = start + 1;
    while (stop < upper.size() &&
           upper[stop].real() - upper[stop - 1].real() <= tol * std::abs(upper[stop - 1])) {
      ++stop;
    }
    const auto s = static_cast<std::ptrdiff_t>(start);
    const auto e = static_cast<std::ptrdiff_t>(stop);
    std::stable_sort(upper.begin() + s, upper.begin() + e, by_abs_imag);
    std::stable_sort(lower.begin() + s, lower.begin() + e, by_abs_imag);
    start = stop;
  }
  std::vector<Complex> result;
  result.reserve(values.size());
  for (std::size_t i = 0; i < upper.size(); ++i) result.push_back((upper[i] + std::conj(lower[i])) / 2.0);
  result.insert(result.end(), reals.begin(), reals.end());
  return result;
}

bool is_real(const Complex& c) { return c.imag() == 0.0; }

std::size_t closest_to_unit_circle(const std::vector<Complex>& poles) {
  std::size_t best = 0;
  for (std::size_t i = 1; i < poles.size(); ++i) {
    if (std::abs(1.0 - std::abs(poles[i])) < std::abs(1.0 - std::abs(poles[best]))) best = i;
  }
  return best;
}

enum class Kind { any, real, complex };

std::size_t nearest(const std::vector<Complex>& from, const Complex& to, Kind kind) {
  std::size_t best = from.size();
  for (std::size_t i = 0; i < from.size(); ++i) {
    if (kind == Kind::real && !is_real(from[i])) continue;
    if (kind == Kind::complex && is_real(from[i])) continue;
    if (best == from.size() || std::abs(from[i] - to) < std::abs(from[best] - to)) best = i;
  }
  if (best == from.size()) throw std::logic_error("butterworth: no zero left to pair");
  return best;
}

Complex take(std::vector<Complex>& v, std::size_t i) {
  const Complex c = v[i];
  v.erase(v.begin() + static_cast<std::ptrdiff_t>(i));
  return c;
}

// Monic polynomial with the given (at most two) roots, as numpy.poly.
std::vector<double> monic(const std::vector<Complex>& roots) {
  std::vector<Complex> c{1.0};
  for (const auto& r : roots) {
    std::vector<Complex> next(c.size() + 1, 0.0);
    for (std::size_t i = 0; i < c.size(); ++i) {
      next[i] += c[i];
      next[i + 1] += -r * c[i];
    }
    c = std::move(next);
  }
  std::vector<double> out;
  for (const auto& v : c) out.push_back(v.real());
  return out;
}

SecondOrderSection section(const std::vector<Complex>& zeros, const std::vector<Complex>& poles) {
  const auto b = monic(zeros);
  const auto a = monic(poles);
  double row[6] = {0, 0, 0, 0, 0, 0};
  for (std::size_t i = 0; i < b.size(); ++i) row[3 - b.size() + i] = b[i];
  for (std::size_t i = 0; i < a.size(); ++i) row[6 - a.size() + i] = a[i];
  return {row[0], row[1], row[2], row[3], row[4], row[5]};
}

// scipy.signal.zpk2sos(z, p, k, pairing='nearest') for a digital filter.
std::vector<SecondOrderSection> to_sections(Zpk zpk) {
  auto& z = zpk.zeros;
  auto& p = zpk.poles;
  while (p.size() < z.size()) p.emplace_back(0.0);
  while (z.size() < p.size()) z.emplace_back(0.0);
  const std::size_t n_sections = (p.size() + 1) / 2;
  if (p.size() % 2 == 1) {
    p.emplace_back(0.0);
    z.emplace_back(0.0);
  }
  z = upper_halves_then_reals(z);
  p = upper_halves_then_reals(p);

  std::vector<SecondOrderSection> sos(n_sections);
  for (std::size_t si = n_sections; si-- > 0;) {
    const Complex p1 = take(p, closest_to_unit_circle(p));
    const auto real_count = [](const std::vector<Complex>& v) {
      return std::count_if(v.begin(), v.end(), is_real);
    };
    if (is_real(p1) && real_count(p) == 0) {
      const Complex z1 = take(z, nearest(z, p1, Kind::real));
      sos[si] = section({z1, 0.0}, {p1, 0.0});
    } else if (p.size() + 1 == z.size() && !is_real(p1) && real_count(p) == 1 &&
               real_count(z) == 1) {
      const Complex z1 = take(z, nearest(z, p1, Kind::complex));
      sos[si] = section({z1, std::conj(z1)}, {p1, std::conj(p1)});
    } else {
      Complex p2;
      if (is_real(p1)) {
        std::vector<Complex> reals;
        std::vector<std::size_t> where;
        for (std::size_t i = 0; i < p.size(); ++i) {
          if (is_real(p[i])) {
            reals.push_back(p[i]);
            where.push_back(i);
          }
        }
        p2 = take(p, where[closest_to_unit_circle(reals)]);
      } else {
        p2 = std::conj(p1);
      }
      if (!z.empty()) {
        const Complex z1 = take(z, nearest(z, p1, Kind::any));
        if (!is_real(z1)) {
          sos[si] = section({z1, std::conj(z1)}, {p1, p2});
        } else if (!z.empty()) {
          const Complex z2 = take(z, nearest(z, p1, Kind::real));
          sos[si] = section({z1, z2}, {p1, p2});
        } else {
          sos[si] = section({z1}, {p1, p2});
        }
      } else {
        sos[si] = section({}, {p1, p2});
      }
    }
  }
  sos[0].b0 *= zpk.gain;
  sos[0].b1 *= zpk.gain;
  sos[0].b2 *= zpk.gain;
  return sos;
}

}  // namespace

std::vector<SecondOrderSection> butterworth(int order, BandType type, double fs, double low,
                                            double high) {
  if (order < 1 || order > 16) {
    throw std::invalid_argument("butterworth: order " + std::to_string(order) +
                                " is outside 1..16");
  }
  validate_band("butterworth", type, fs, low, high);

  // Analogue prototype: poles on the left unit half circle.
  const auto n = static_cast<std::size_t>(order);
  std::vector<Complex> prototype;
  for (int m = -order + 1; m < order; m += 2) {
    const double theta = std::numbers::pi * m / (2.0 * order);
    prototype.push_back(-std::exp(Complex(0.0, theta)));
  }

  // Pre-warp the edges for the bilinear transform with fs = 2 (scipy's
  // normalised design: Wn in half-cycles per sample).
  const auto warp = [fs](double f) { return 4.0 * std::tan(std::numbers::pi * (2.0 * f / fs) / 2.0); };
  Zpk analogue;
  const Complex one_over_prod_minus_p = 1.0 / product(prototype, 0.0, -1.0);
  switch (type) {
    case BandType::lowpass: {
      const double wo = warp(low);
      for (const auto& p : prototype) analogue.poles.push_back(wo * p);
      analogue.gain = std::pow(wo, static_cast<double>(order));
      break;
    }
    case BandType::highpass: {
      const double wo = warp(low);
      for (const auto& p : prototype) analogue.poles.push_back(wo / p);
      analogue.zeros.assign(n, 0.0);
      analogue.gain = one_over_prod_minus_p.real();
      break;
    }
    case BandType::bandpass:
    case BandType::bandstop: {
      const double w1 = warp(low), w2 = warp(high);
      const double bw = w2 - w1, wo = std::sqrt(w1 * w2);
      std::vector<Complex> shifted;
      for (const auto& p : prototype) {
        shifted.push_back(type == BandType::bandpass ? p * bw / 2.0 : (bw / 2.0) / p);
      }
      for (const auto& s : shifted) analogue.poles.push_back(s + std::sqrt(s * s - wo * wo));
      for (const auto& s : shifted) analogue.poles.push_back(s - std::sqrt(s * s - wo * wo));
      if (type == BandType::bandpass) {
        analogue.zeros.assign(n, 0.0);
        analogue.gain = std::pow(bw, static_cast<double>(order));
      } else {
        analogue.zeros.assign(n, Complex(0.0, wo));
        analogue.zeros.insert(analogue.zeros.end(), n, Complex(0.0, -wo));
        analogue.gain = one_over_prod_minus_p.real();
      }
      break;
    }
  }

  // Bilinear transform (fs = 2, so 2 fs = 4); zeros at infinity map to -1.
  Zpk digital;
  constexpr double fs2 = 4.0;
  for (const auto& z : analogue.zeros) digital.zeros.push_back((fs2 + z) / (fs2 - z));
  for (const auto& p : analogue.poles) digital.poles.push_back((fs2 + p) / (fs2 - p));
  digital.zeros.insert(digital.zeros.end(), analogue.poles.size() - analogue.zeros.size(), -1.0);
  digital.gain = analogue.gain *
                 (product(analogue.zeros, fs2, -1.0) / product(analogue.poles, fs2, -1.0)).real();
  return to_sections(std::move(digital));
}

std::vector<SecondOrderSection> butterworth_lowpass(int order, double fs, double cutoff) {
  return butterworth(order, BandType::lowpass, fs, cutoff);
}
std::vector<SecondOrderSection> butterworth_highpass(int order, double fs, double cutoff) {
  return butterworth(order, BandType::highpass, fs, cutoff);
}
std::vector<SecondOrderSection> butterworth_bandpass(int order, double fs, double low, double high) {
  return butterworth(order, BandType::bandpass, fs, low, high);
}
std::vector<SecondOrderSection> butterworth_bandstop(int order, double fs, double low, double high) {
  return butterworth(order, BandType::bandstop, fs, low, high);
}

}  // namespace dnfkit::dsp
