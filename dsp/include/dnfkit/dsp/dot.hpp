#pragma once
// The inner product of the FIR and LMS kernels, in one place so that it can
// be tuned once. A plain sequential sum: four interleaved partial sums
// measured slower here (bench_dsp, BM_Fir/65: 27 vs 35 Msamples/s).

#include <cstddef>

namespace dnfkit::dsp {

template <class T>
[[nodiscard]] inline T dot(const T* a, const T* b, std::size_t n) noexcept {
  T sum{};
  for (std::size_t k = 0; k < n; ++k) sum += a[k] * b[k];
  return sum;
}

}  // namespace dnfkit::dsp
