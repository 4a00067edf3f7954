#pragma once
// The dense-layer arithmetic of every network (the DNF's forward pass, its
// fused backward pass and weight update), compiled once per instruction set
// and chosen at run time: the portable build runs the widest kernels the CPU
// offers. One dispatch point: the active kernel set, picked at first use
// (the widest supported, or DNFKIT_ISA=baseline|avx2|avx512 from the
// environment) and changeable with use_isa() for tests and benchmarks.
//
// The kernels differ from one another only in the order of additions (and
// fused multiply-adds where the set has FMA): results agree to rounding,
// not bit for bit. On one machine and one set the results are reproducible.

#include <cstddef>
#include <string_view>
#include <vector>

namespace dnfkit::dnf::kernels {

/// Weights are row-major, rows x cols (w(j, i) at w[j * cols + i]).
template <class T>
struct Dense {
  /// y = W x.
  void (*forward)(const T* w, const T* x, T* y, std::size_t rows, std::size_t cols);
  /// back = W^T delta with the weights as they were, then W += rate delta x^T:
  /// one pass over the weights for a layer's backward step and its update.
  void (*backward_update)(T* w, const T* x, const T* delta, T rate, T* back, std::size_t rows, std::size_t cols);
  /// W += rate delta x^T.
  void (*update)(T* w, const T* x, const T* delta, T rate, std::size_t rows, std::size_t cols);
  /// W += step x_old^T (step: rate times delta, per row), then y = W x_new,
  /// in one pass: a layer's deferred update and its next forward pass.
  void (*update_forward)(T* w, const T* x_old, const T* step, const T* x_new, T* y, std::size_t rows,
                         std::size_t cols);
  /// y = tanh(v) elementwise, as 1 - 2 / (e^(2|v|) + 1) with SLEEF's vector
  /// exp and v's sign: within 2 epsilon absolutely (not relatively: tanh of
  /// a tiny v may be 0), NaN stays NaN, tanh(-0) = -0.
  void (*tanh)(const T* v, T* y, std::size_t n);
};

struct KernelSet {
  const char* name;  // (no std::string_view: the kernel files may use nothing inline from headers)
  Dense<double> f64;
  Dense<float> f32;
};

enum class Isa { baseline, avx2, avx512 };

/// "baseline", "avx2" (AVX2 + FMA) or "avx512" (AVX-512F).
std::string_view to_string(Isa isa);
/// The set built for `isa`, whether or not this CPU can run it (nullptr when
/// this build has none, e.g. off x86-64).
const KernelSet* built(Isa isa);
/// Whether this build has the set and this CPU (and OS) can run it.
bool supported(Isa isa);
/// Every supported set, narrowest first.
std::vector<Isa> supported_isas();
/// The set networks use now.
Isa active_isa();
/// Makes `isa` the active set for every network; std::invalid_argument when
/// it is not supported here.
void use_isa(Isa isa);
/// By name, as to_string writes it; std::invalid_argument naming the value otherwise.
Isa parse_isa(std::string_view name);

/// The active set's kernels for T (one atomic load).
template <class T>
const Dense<T>& active();
template <>
const Dense<double>& active<double>();
template <>
const Dense<float>& active<float>();

}  // namespace dnfkit::dnf::kernels
