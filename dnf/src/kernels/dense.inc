// The dense kernels, written once with GCC/Clang vector types and compiled
// once per instruction set (kernels_*.cpp define DNFKIT_KERNEL_NS and
// DNFKIT_VECTOR_BYTES and are built with that set's flags).
//
// Nothing here may use a function with external linkage from a header: an
// inline function compiled with AVX-512 flags could be picked by the linker
// for the whole program and fault on an older CPU. Everything is in an
// anonymous namespace except the one table getter.

#include <sleef.h>

#include "dnfkit/dnf/kernels.hpp"

namespace dnfkit::dnf::kernels::DNFKIT_KERNEL_NS {
namespace {

using std::size_t;

template <class T, size_t N>
struct VectorOf {
  typedef T type __attribute__((vector_size(N * sizeof(T))));
};
template <class T, size_t N = DNFKIT_VECTOR_BYTES / sizeof(T)>
using V = typename VectorOf<T, N>::type;
template <class T>
constexpr size_t kLanes = DNFKIT_VECTOR_BYTES / sizeof(T);

// Unaligned: Eigen aligns its storage to 16 bytes only.
template <class T>
inline V<T> load(const T* p) {
  V<T> v;
  __builtin_memcpy(&v, p, sizeof v);
  return v;
}
template <class T>
inline void store(T* p, V<T> v) {
  __builtin_memcpy(p, &v, sizeof v);
}

// Pairwise, in registers.
template <class T, size_t N>
inline T horizontal_sum(V<T, N> v) {
  if constexpr (N == 1) {
    return v[0];
  } else if constexpr (N == 2) {
    return v[0] + v[1];
  } else if constexpr (N == 4) {
    return horizontal_sum<T, 2>(__builtin_shufflevector(v, v, 0, 1) + __builtin_shufflevector(v, v, 2, 3));
  } else if constexpr (N == 8) {
    return horizontal_sum<T, 4>(__builtin_shufflevector(v, v, 0, 1, 2, 3) + __builtin_shufflevector(v, v, 4, 5, 6, 7));
  } else {
    static_assert(N == 16);
    return horizontal_sum<T, 8>(__builtin_shufflevector(v, v, 0, 1, 2, 3, 4, 5, 6, 7) +
                                __builtin_shufflevector(v, v, 8, 9, 10, 11, 12, 13, 14, 15));
  }
}

// Rows whose length is not a multiple of the vector width end with one more
// full vector, the last L columns, against x with the columns already
// covered set to 0: their weights then get + 0 (unchanged) and add 0 to a
// sum. Needs cols >= L; narrower layers take the scalar loops.
template <class T>
struct Tail {
  size_t start = 0;  ///< cols - L
  size_t body = 0;   ///< columns covered by whole vectors from 0
  V<T> x{};          ///< x[start..cols), 0 in the lanes below body
  bool any = false;
};
template <class T>
inline Tail<T> tail_of(const T* x, size_t cols) {
  constexpr size_t L = kLanes<T>;
  Tail<T> t;
  t.body = cols - cols % L;
  t.any = t.body != cols;
  if (t.any) {
    t.start = cols - L;
    for (size_t k = 0; k < L; ++k) t.x[k] = t.start + k >= t.body ? x[t.start + k] : T(0);
  }
  return t;
}

// R rows at a time share each load of x, R independent chains of
// multiply-adds. The order of additions per row is the one update_forward
// uses, so that a deferred update gives the same sums whenever it is applied.
template <size_t R, class T>
inline void forward_rows(const T* w, const T* x, const Tail<T>& tail, T* y, size_t cols) {
  constexpr size_t L = kLanes<T>;
  V<T> a[R];
  for (size_t r = 0; r < R; ++r) a[r] = V<T>{};
  for (size_t i = 0; i < tail.body; i += L) {
    const V<T> xv = load(x + i);
    for (size_t r = 0; r < R; ++r) a[r] += load(w + r * cols + i) * xv;
  }
  if (tail.any) {
    for (size_t r = 0; r < R; ++r) a[r] += load(w + r * cols + tail.start) * tail.x;
  }
  for (size_t r = 0; r < R; ++r) y[r] = horizontal_sum<T, L>(a[r]);
}

template <class T>
void forward_scalar(const T* w, const T* x, T* y, size_t rows, size_t cols) {
  for (size_t j = 0; j < rows; ++j) {
    T s = 0;
    for (size_t i = 0; i < cols; ++i) s += w[j * cols + i] * x[i];
    y[j] = s;
  }
}

template <class T>
void forward(const T* w, const T* x, T* y, size_t rows, size_t cols) {
  if (cols < kLanes<T>) return forward_scalar(w, x, y, rows, cols);
  const Tail<T> tail = tail_of(x, cols);
  size_t j = 0;
  // 8 accumulators, x and a load fit even 16 vector registers; 8 chains
  // hide the add latency where there is no FMA.
  if constexpr (DNFKIT_VECTOR_REGISTERS >= 16) {
    for (; j + 8 <= rows; j += 8) forward_rows<8>(w + j * cols, x, tail, y + j, cols);
  }
  for (; j + 4 <= rows; j += 4) forward_rows<4>(w + j * cols, x, tail, y + j, cols);
  for (; j < rows; ++j) forward_rows<1>(w + j * cols, x, tail, y + j, cols);
}

// One block of L columns over all rows: the block of `back` stays in
// registers, each weight is loaded and stored once; four accumulators (rows
// taken four at a time, named so that they stay in registers) hide the
// multiply-add latency.
template <class T>
inline V<T> backward_update_block(T* w, V<T> x, const T* delta, T rate, size_t rows, size_t cols) {
  V<T> a0{}, a1{}, a2{}, a3{};
  const auto row = [&](size_t j, V<T>& acc) {
    T* p = w + j * cols;
    const V<T> wv = load(p);
    acc += wv * delta[j];
    store(p, wv + (rate * delta[j]) * x);
  };
  size_t j = 0;
  for (; j + 4 <= rows; j += 4) {
    row(j, a0);
    row(j + 1, a1);
    row(j + 2, a2);
    row(j + 3, a3);
  }
  for (; j < rows; ++j) row(j, a0);
  return (a0 + a1) + (a2 + a3);
}

template <class T>
void backward_update(T* w, const T* x, const T* delta, T rate, T* back, size_t rows, size_t cols) {
  constexpr size_t L = kLanes<T>;
  if (cols < L) {
    for (size_t i = 0; i < cols; ++i) {
      T s = 0;
      for (size_t j = 0; j < rows; ++j) {
        T& wji = w[j * cols + i];
        s += wji * delta[j];
        wji += (rate * delta[j]) * x[i];
      }
      back[i] = s;
    }
    return;
  }
  const Tail<T> tail = tail_of(x, cols);
  // The tail first: its sums need every weight as it was, and it updates
  // only the columns past the body (x is 0 in the others).
  if (tail.any) store(back + tail.start, backward_update_block(w + tail.start, tail.x, delta, rate, rows, cols));
  for (size_t i = 0; i < tail.body; i += L) store(back + i, backward_update_block(w + i, load(x + i), delta, rate, rows, cols));
}

template <class T>
void update(T* w, const T* x, const T* delta, T rate, size_t rows, size_t cols) {
  constexpr size_t L = kLanes<T>;
  if (cols < L) {
    for (size_t j = 0; j < rows; ++j) {
      for (size_t i = 0; i < cols; ++i) w[j * cols + i] += (rate * delta[j]) * x[i];
    }
    return;
  }
  const Tail<T> tail = tail_of(x, cols);
  for (size_t j = 0; j < rows; ++j) {
    T* row = w + j * cols;
    const T step = rate * delta[j];
    for (size_t i = 0; i < tail.body; i += L) store(row + i, load(row + i) + step * load(x + i));
    if (tail.any) store(row + tail.start, load(row + tail.start) + step * tail.x);
  }
}

template <size_t R, class T>
inline void update_forward_rows(T* w, const T* x_old, const Tail<T>& old_tail, const T* step, const T* x_new,
                                const Tail<T>& new_tail, T* y, size_t cols) {
  constexpr size_t L = kLanes<T>;
  V<T> a[R];
  for (size_t r = 0; r < R; ++r) a[r] = V<T>{};
  for (size_t i = 0; i < new_tail.body; i += L) {
    const V<T> xo = load(x_old + i), xn = load(x_new + i);
    for (size_t r = 0; r < R; ++r) {
      T* p = w + r * cols + i;
      const V<T> wv = load(p) + step[r] * xo;
      store(p, wv);
      a[r] += wv * xn;
    }
  }
  if (new_tail.any) {
    for (size_t r = 0; r < R; ++r) {
      T* p = w + r * cols + new_tail.start;
      const V<T> wv = load(p) + step[r] * old_tail.x;
      store(p, wv);
      a[r] += wv * new_tail.x;
    }
  }
  for (size_t r = 0; r < R; ++r) y[r] = horizontal_sum<T, L>(a[r]);
}

template <class T>
void update_forward(T* w, const T* x_old, const T* step, const T* x_new, T* y, size_t rows, size_t cols) {
  if (cols < kLanes<T>) {
    for (size_t j = 0; j < rows; ++j) {
      for (size_t i = 0; i < cols; ++i) w[j * cols + i] += step[j] * x_old[i];
    }
    return forward_scalar(w, x_new, y, rows, cols);
  }
  const Tail<T> old_tail = tail_of(x_old, cols), new_tail = tail_of(x_new, cols);
  size_t j = 0;
  // R accumulators, two x vectors and a step (12 registers for R = 8).
  if constexpr (DNFKIT_VECTOR_REGISTERS >= 16) {
    for (; j + 8 <= rows; j += 8) update_forward_rows<8>(w + j * cols, x_old, old_tail, step + j, x_new, new_tail, y + j, cols);
  }
  for (; j + 4 <= rows; j += 4) update_forward_rows<4>(w + j * cols, x_old, old_tail, step + j, x_new, new_tail, y + j, cols);
  for (; j < rows; ++j) update_forward_rows<1>(w + j * cols, x_old, old_tail, step + j, x_new, new_tail, y + j, cols);
}

// tanh(x) = sign(x) (1 - 2 / (e^(2|x|) + 1)) with SLEEF's 1-ulp exp for
// this set's vectors (DNFKIT_SLEEF_EXP_D/F name them): SLEEF's own tanh took
// 29 % of a 50-tap DNF and is 2.5 times slower than this on AVX-512. The
// error is absolute, at most 2 epsilon (the net sums activations of size up
// to 1, whose rounding is of that order anyway), not relative: tanh of a
// tiny x may come out 0. |x| is clamped where tanh is 1 to the type's
// precision (so that exp cannot overflow), NaN passes through, and the sign
// bit is x's (so tanh(-0) = -0).
template <class T>
inline V<T> tanh_vector(V<T> v) {
#ifndef DNFKIT_SLEEF_EXP_D
  // No SLEEF vector exp named for this architecture: the compiler's tanh,
  // lane by lane (only the baseline set, built with the default flags, gets here).
  for (size_t k = 0; k < kLanes<T>; ++k) v[k] = sizeof(T) == sizeof(double) ? T(__builtin_tanh(double(v[k]))) : T(__builtin_tanhf(float(v[k])));
  return v;
#else
  using Bits = decltype(V<T>{} > V<T>{});  // the lanes' integer type
  constexpr T kSaturated = sizeof(T) == 8 ? T(20) : T(10);  // tanh = 1 - 2e-17 / 4e-9
  const Bits sign = __builtin_bit_cast(Bits, -V<T>{});  // -0: the sign bit alone
  const Bits bits = __builtin_bit_cast(Bits, v);
  const V<T> magnitude = __builtin_bit_cast(V<T>, bits & ~sign);
  const V<T> limit = V<T>{} + kSaturated;
  const Bits over = magnitude > limit;  // false for NaN, which stays NaN
  const V<T> a = __builtin_bit_cast(V<T>, (over & __builtin_bit_cast(Bits, limit)) | (~over & __builtin_bit_cast(Bits, magnitude)));
  V<T> e;
  if constexpr (sizeof(T) == sizeof(double)) {
    e = __builtin_bit_cast(V<T>, DNFKIT_SLEEF_EXP_D(__builtin_bit_cast(DNFKIT_SLEEF_VECTOR_D, a + a)));
  } else {
    e = __builtin_bit_cast(V<T>, DNFKIT_SLEEF_EXP_F(__builtin_bit_cast(DNFKIT_SLEEF_VECTOR_F, a + a)));
  }
  const V<T> t = T(1) - T(2) / (e + T(1));
  return __builtin_bit_cast(V<T>, __builtin_bit_cast(Bits, t) | (bits & sign));
#endif
}

// A partial last vector goes through zero-padded scratch.
template <class T>
void tanh(const T* v, T* y, size_t n) {
  constexpr size_t L = kLanes<T>;
  size_t i = 0;
  for (; i + L <= n; i += L) store(y + i, tanh_vector<T>(load(v + i)));
  if (i < n) {
    V<T> rest{};
    for (size_t k = 0; k < n - i; ++k) rest[k] = v[i + k];
    rest = tanh_vector<T>(rest);
    for (size_t k = 0; k < n - i; ++k) y[i + k] = rest[k];
  }
}

template <class T>
constexpr Dense<T> dense() {
  return {&forward<T>, &backward_update<T>, &update<T>, &update_forward<T>, &tanh<T>};
}

}  // namespace

// Constant-initialised data, not a function: nothing compiled with this
// set's flags may run before the dispatcher has checked the CPU (a function
// returning the table would itself use the wider registers).
extern const KernelSet kTable;
constinit const KernelSet kTable{DNFKIT_KERNEL_NAME, dense<double>(), dense<float>()};

}  // namespace dnfkit::dnf::kernels::DNFKIT_KERNEL_NS
