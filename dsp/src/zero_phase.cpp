#include "dnfkit/dsp/zero_phase.hpp"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <stdexcept>
#include <string>

namespace dnfkit::dsp {

std::vector<double> sosfilt_zi(std::span<const SecondOrderSection> raw) {
  const auto sections = normalised_sections({raw.begin(), raw.end()});
  std::vector<double> zi;
  double scale = 1.0;
  for (const auto& s : sections) {
    // lfilter_zi of one section: solve (I - companion(a)^T) z = b[1:] - a[1:] b0.
    const double u0 = s.b1 - s.a1 * s.b0, u1 = s.b2 - s.a2 * s.b0;
    const double z0 = (u0 + u1) / (1.0 + s.a1 + s.a2);
    zi.push_back(scale * z0);
    zi.push_back(scale * (u1 - s.a2 * z0));
    scale *= (s.b0 + s.b1 + s.b2) / (1.0 + s.a1 + s.a2);
  }
  return zi;
}

namespace {

// One pass of the cascade from state zi * x[0].
std::vector<double> pass(std::span<const SecondOrderSection> sections, const std::vector<double>& zi,
                         std::span<const double> x) {
  BiquadCascade<double> f({sections.begin(), sections.end()});
  std::vector<double> state(zi);
  for (auto& v : state) v *= x.front();
  f.set_memory(state);
  std::vector<double> y(x.size());
  for (std::size_t i = 0; i < x.size(); ++i) y[i] = f.filter(x[i]);
  return y;
}

}  // namespace

std::vector<double> sosfiltfilt(std::span<const SecondOrderSection> sections, std::span<const double> x) {
  const auto zeros_b2 = std::count_if(sections.begin(), sections.end(), [](const auto& s) { return s.b2 == 0.0; });
  const auto zeros_a2 = std::count_if(sections.begin(), sections.end(), [](const auto& s) { return s.a2 == 0.0; });
  const auto padlen = static_cast<std::size_t>(3 * (2 * static_cast<std::ptrdiff_t>(sections.size()) + 1 -
                                                    std::min(zeros_b2, zeros_a2)));
  const std::size_t n = x.size();
  if (n <= padlen) {
    throw std::invalid_argument("sosfiltfilt: " + std::to_string(n) + " samples, more than " +
                                std::to_string(padlen) + " needed");
  }
  for (std::size_t i = 0; i < n; ++i) {
    if (!std::isfinite(x[i])) throw std::invalid_argument("sosfiltfilt: non-finite sample " + std::to_string(i));
  }
  std::vector<double> ext;
  ext.reserve(n + 2 * padlen);
  for (std::size_t i = padlen; i >= 1; --i) ext.push_back(2.0 * x[0] - x[i]);
  ext.insert(ext.end(), x.begin(), x.end());
  for (std::size_t i = 1; i <= padlen; ++i) ext.push_back(2.0 * x[n - 1] - x[n - 1 - i]);
  const auto zi = sosfilt_zi(sections);
  auto y = pass(sections, zi, ext);
  std::reverse(y.begin(), y.end());
  y = pass(sections, zi, y);
  std::reverse(y.begin(), y.end());
  return {y.begin() + static_cast<std::ptrdiff_t>(padlen), y.end() - static_cast<std::ptrdiff_t>(padlen)};
}

std::vector<std::size_t> find_peaks(std::span<const double> x, double min_height, double min_distance) {
  if (!(min_distance >= 1.0)) throw std::invalid_argument("find_peaks: distance must be at least 1 sample");
  std::vector<std::size_t> peaks;
  // Local maxima, a flat top counted once at its middle (scipy's rule).
  for (std::size_t i = 1; i + 1 < x.size();) {
    if (x[i - 1] < x[i]) {
      std::size_t ahead = i + 1;
      while (ahead + 1 < x.size() && x[ahead] == x[i]) ++ahead;
      if (x[ahead] < x[i]) {
        const std::size_t peak = (i + ahead - 1) / 2;
        if (x[peak] >= min_height) peaks.push_back(peak);
        i = ahead;
        continue;
      }
    }
    ++i;
  }
  const auto distance = static_cast<std::size_t>(std::ceil(min_distance));
  std::vector<std::size_t> order(peaks.size());
  std::iota(order.begin(), order.end(), std::size_t{0});
  std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return x[peaks[a]] > x[peaks[b]]; });
  std::vector<bool> keep(peaks.size(), true);
  for (const auto i : order) {
    if (!keep[i]) continue;
    for (std::size_t j = i; j-- > 0 && peaks[i] - peaks[j] < distance;) keep[j] = false;
    for (std::size_t j = i + 1; j < peaks.size() && peaks[j] - peaks[i] < distance; ++j) keep[j] = false;
  }
  std::vector<std::size_t> kept;
  for (std::size_t i = 0; i < peaks.size(); ++i) {
    if (keep[i]) kept.push_back(peaks[i]);
  }
  return kept;
}

}  // namespace dnfkit::dsp
