#pragma once
// numpy arrays in and out of the bindings, with one policy for every call:
//
// - A float64 binding takes a numpy array of dtype float64 (any byte order,
//   any strides: a non-contiguous or byte-swapped array is copied first) or
//   a list of numbers (converted by numpy; for float32 only what numpy
//   makes float32 without rounding, i.e. no list of Python floats).
//   A float32 binding takes float32 the same way. Any other dtype is a
//   TypeError naming the argument, the dtype wanted and the one given: the
//   bindings never round or reinterpret samples silently.
// - One dimension only (ValueError otherwise), and arguments that run side
//   by side must have the same length (ValueError, worded as the C++ side).
// - NaN and infinity follow the library: streaming blocks give NaN for the
//   sample and count it; batch analyses refuse them (ValueError naming the
//   sample index).

#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

#include <cstddef>
#include <span>
#include <stdexcept>
#include <string>
#include <vector>

namespace dnfkit::python {

namespace py = pybind11;

/// "float64", "int64", ... for messages.
inline std::string dtype_name(const py::dtype& d) { return py::str(py::handle(d)).cast<std::string>(); }

/// A read-only view of a 1-D array of T; `keep` holds the (possibly converted) array.
template <class T>
struct Samples {
  py::array_t<T, py::array::c_style> keep;
  std::span<const T> span;
  [[nodiscard]] std::size_t size() const noexcept { return span.size(); }
};

template <class T>
constexpr const char* dtype_of() {
  return sizeof(T) == 8 ? "float64" : "float32";
}

/// The argument `name` as contiguous samples of T (see the policy above).
template <class T>
Samples<T> samples(const py::handle& obj, const char* name) {
  if (obj.is_none()) throw py::type_error(std::string(name) + ": expected a " + dtype_of<T>() + " array, got None");
  py::array arr;
  if (py::isinstance<py::array>(obj)) {
    arr = py::reinterpret_borrow<py::array>(obj);
    const auto d = arr.dtype();
    if (d.kind() != 'f' || d.itemsize() != static_cast<py::ssize_t>(sizeof(T))) {
      throw py::type_error(std::string(name) + ": expected a " + dtype_of<T>() + " array, got " + dtype_name(d));
    }
  } else {
    // A list: numpy's own conversion, then the same dtype rule (so [1, 2]
    // and [0.5] become float64, but ["a"] or [1j] is refused, and a
    // float32 block refuses a list of Python floats rather than round them).
    py::module_ np = py::module_::import("numpy");
    arr = np.attr("asarray")(obj);
    const auto d = arr.dtype();
    const bool exact = d.kind() == 'f' ? d.itemsize() <= static_cast<py::ssize_t>(sizeof(T))
                                       : (d.kind() == 'i' || d.kind() == 'u') && sizeof(T) == 8;
    if (exact) {
      arr = np.attr("asarray")(obj, py::dtype::of<T>());
    } else {
      throw py::type_error(std::string(name) + ": expected a " + dtype_of<T>() + " array, got " + dtype_name(d));
    }
  }
  if (arr.ndim() != 1) {
    throw py::value_error(std::string(name) + ": expected a 1-D array, got " + std::to_string(arr.ndim()) +
                          " dimensions");
  }
  auto contiguous = py::array_t<T, py::array::c_style | py::array::forcecast>::ensure(arr);
  if (!contiguous) throw py::error_already_set();
  Samples<T> s{contiguous, {}};
  s.span = std::span<const T>(s.keep.data(), static_cast<std::size_t>(s.keep.size()));
  return s;
}

/// Throws ValueError "what: a has N samples but b has M" unless equal.
inline void same_length(const char* what, const char* a, std::size_t na, const char* b, std::size_t nb) {
  if (na != nb) {
    throw py::value_error(std::string(what) + ": " + a + " has " + std::to_string(na) + " samples but " + b + " has " +
                          std::to_string(nb));
  }
}

/// A new 1-D array of n elements and its writable data.
template <class T>
py::array_t<T> new_array(std::size_t n, T*& data) {
  py::array_t<T> a(static_cast<py::ssize_t>(n));
  data = a.mutable_data();
  return a;
}

template <class T>
py::array_t<T> to_array(const std::vector<T>& v) {
  T* out = nullptr;
  auto a = new_array<T>(v.size(), out);
  for (std::size_t i = 0; i < v.size(); ++i) out[i] = v[i];
  return a;
}

}  // namespace dnfkit::python
