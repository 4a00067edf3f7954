// dnfkit.dsp bindings: Butterworth designs as scipy `sos` arrays, the
// biquad cascade (sosfilt with state), LMS/NLMS, Welch, epoch averaging and
// the SNR measures. Every call releases the GIL while C++ runs.

#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <algorithm>
#include <cstdint>
#include <mutex>
#include <optional>
#include <string>
#include <variant>
#include <vector>

#include "arrays.hpp"
#include "bindings.hpp"
#include "dnfkit/dsp/beat_snr.hpp"
#include "dnfkit/dsp/biquad.hpp"
#include "dnfkit/dsp/butterworth.hpp"
#include "dnfkit/dsp/epochs.hpp"
#include "dnfkit/dsp/evoked.hpp"
#include "dnfkit/dsp/lms.hpp"
#include "dnfkit/dsp/quality.hpp"
#include "dnfkit/dsp/welch.hpp"
#include "dnfkit/dsp/zero_phase.hpp"

namespace dnfkit::python {
namespace {

using namespace pybind11::literals;

// sos arrays ---------------------------------------------------------------

std::vector<dsp::SecondOrderSection> sections_of(const py::handle& obj) {
  if (!py::isinstance<py::array>(obj) && !py::isinstance<py::sequence>(obj)) {
    throw py::type_error("sos: expected an array of shape (n_sections, 6)");
  }
  py::module_ np = py::module_::import("numpy");
  py::array arr = np.attr("asarray")(obj);
  const char kind = arr.dtype().kind();
  if (kind != 'f' && kind != 'i' && kind != 'u') {
    throw py::type_error("sos: expected a float64 array of shape (n_sections, 6), got " + dtype_name(arr.dtype()));
  }
  auto a = py::array_t<double, py::array::c_style | py::array::forcecast>::ensure(arr);
  if (a.ndim() != 2 || a.shape(1) != 6) {
    std::string shape = "(";
    for (py::ssize_t i = 0; i < a.ndim(); ++i) shape += (i ? ", " : "") + std::to_string(a.shape(i));
    throw py::value_error("sos: expected shape (n_sections, 6), got " + shape + (a.ndim() == 1 ? ",)" : ")"));
  }
  std::vector<dsp::SecondOrderSection> s(static_cast<std::size_t>(a.shape(0)));
  const double* d = a.data();
  for (std::size_t i = 0; i < s.size(); ++i, d += 6) s[i] = {d[0], d[1], d[2], d[3], d[4], d[5]};
  return s;
}

py::array_t<double> sos_array(std::span<const dsp::SecondOrderSection> s) {
  py::array_t<double> a({static_cast<py::ssize_t>(s.size()), py::ssize_t{6}});
  double* d = a.mutable_data();
  for (const auto& c : s) {
    *d++ = c.b0, *d++ = c.b1, *d++ = c.b2, *d++ = c.a0, *d++ = c.a1, *d++ = c.a2;
  }
  return a;
}

dsp::BandType band_type(const std::string& name) {
  if (name == "lowpass" || name == "low") return dsp::BandType::lowpass;
  if (name == "highpass" || name == "high") return dsp::BandType::highpass;
  if (name == "bandpass" || name == "band") return dsp::BandType::bandpass;
  if (name == "bandstop" || name == "stop") return dsp::BandType::bandstop;
  throw py::value_error("butter: btype '" + name + "': expected lowpass, highpass, bandpass or bandstop");
}

py::array_t<double> butter(int order, const py::object& cutoff, const std::string& btype, double fs) {
  const auto type = band_type(btype);
  const bool band = type == dsp::BandType::bandpass || type == dsp::BandType::bandstop;
  double low = 0, high = 0;
  if (band) {
    const auto edges = cutoff.cast<std::vector<double>>();
    if (edges.size() != 2) throw py::value_error("butter: a " + btype + " filter needs two edges [low, high]");
    low = edges[0], high = edges[1];
  } else {
    if (py::isinstance<py::sequence>(cutoff)) {
      throw py::value_error("butter: a " + btype + " filter needs one cutoff frequency");
    }
    low = cutoff.cast<double>();
  }
  std::vector<dsp::SecondOrderSection> s;
  {
    py::gil_scoped_release nogil;
    s = dsp::butterworth(order, type, fs, low, high);
  }
  return sos_array(s);
}

// The biquad cascade, in double or float -----------------------------------

class SosFilter {
 public:
  SosFilter(const py::handle& sos, const py::object& dtype) {
    const auto s = sections_of(sos);
    if (is_float32(dtype)) {
      f_.emplace<dsp::BiquadCascade<float>>(s);
    } else {
      f_.emplace<dsp::BiquadCascade<double>>(s);
    }
  }

  py::array filter(const py::handle& x) {
    return std::visit([&](auto& f) -> py::array { return run(f, x); }, f_);
  }

  void reset() {
    std::lock_guard lock(mutex_);
    std::visit([](auto& f) { f.reset(); }, f_);
  }

  [[nodiscard]] py::array_t<double> sos() const {
    return std::visit([](const auto& f) { return sos_array(f.sections()); }, f_);
  }
  [[nodiscard]] py::object dtype() const {
    return py::dtype(f_.index() == 0 ? "float64" : "float32");
  }
  [[nodiscard]] std::size_t nonfinite_events() const {
    std::lock_guard lock(mutex_);
    return std::visit([](const auto& f) { return f.nonfinite_events(); }, f_);
  }

  /// scipy's zi layout: (n_sections, 2), z1 and z2 of each section.
  [[nodiscard]] py::array state() const {
    return std::visit(
        [this](const auto& f) -> py::array {
          using T = typename std::decay_t<decltype(f.memory())>::value_type;
          py::array_t<T> a({static_cast<py::ssize_t>(f.sections().size()), py::ssize_t{2}});
          std::lock_guard lock(mutex_);
          const auto m = f.memory();
          std::copy(m.begin(), m.end(), a.mutable_data());
          return a;
        },
        f_);
  }
  void set_state(const py::handle& zi) {
    std::visit(
        [&](auto& f) {
          using T = typename std::decay_t<decltype(f.memory())>::value_type;
          py::module_ np = py::module_::import("numpy");
          const py::array given = np.attr("asarray")(zi);
          const auto rows = static_cast<py::ssize_t>(f.sections().size());
          if (given.ndim() != 2 || given.shape(0) != rows || given.shape(1) != 2) {
            throw py::value_error("state: expected shape (" + std::to_string(rows) + ", 2)");
          }
          const auto flat = samples<T>(np.attr("ravel")(given), "state");
          std::lock_guard lock(mutex_);
          f.set_memory(flat.span);
        },
        f_);
  }

  static bool is_float32(const py::object& dtype) {
    if (dtype.is_none()) return false;
    const py::dtype d = py::dtype::from_args(dtype);
    if (d.kind() == 'f' && d.itemsize() == 4) return true;
    if (d.kind() == 'f' && d.itemsize() == 8) return false;
    throw py::type_error("dtype: expected float64 or float32, got " + dtype_name(d));
  }

 private:
  template <class T>
  py::array run(dsp::BiquadCascade<T>& f, const py::handle& x) {
    const auto in = samples<T>(x, "x");
    T* out = nullptr;
    auto result = new_array<T>(in.size(), out);
    {
      py::gil_scoped_release nogil;
      std::lock_guard lock(mutex_);
      f.filter(in.span, std::span<T>(out, in.size()));
    }
    return result;
  }

  std::variant<dsp::BiquadCascade<double>, dsp::BiquadCascade<float>> f_{std::in_place_index<0>,
                                                                         std::vector<dsp::SecondOrderSection>{{}}};
  mutable std::mutex mutex_;  // filter() runs without the GIL: every access to the state takes it
};

// LMS / NLMS --------------------------------------------------------------

class Lms {
 public:
  Lms(std::size_t taps, double step, bool normalised, double regulariser, const py::object& dtype) {
    const dsp::LmsConfig c{.taps = taps, .step = step, .normalised = normalised, .regulariser = regulariser};
    if (SosFilter::is_float32(dtype)) {
      f_.emplace<dsp::LmsFilter<float>>(c);
    } else {
      f_.emplace<dsp::LmsFilter<double>>(c);
    }
  }

  py::array filter(const py::handle& x) {
    return std::visit(
        [&](auto& f) -> py::array {
          using T = std::decay_t<decltype(f.weights()[0])>;
          const auto in = samples<T>(x, "x");
          T* out = nullptr;
          auto result = new_array<T>(in.size(), out);
          {
            py::gil_scoped_release nogil;
            std::lock_guard lock(mutex_);
            for (std::size_t i = 0; i < in.size(); ++i) out[i] = f.filter(in.span[i]);
          }
          return result;
        },
        f_);
  }

  void update(double error) {
    std::lock_guard lock(mutex_);
    std::visit([&](auto& f) { f.update(static_cast<std::decay_t<decltype(f.weights()[0])>>(error)); }, f_);
  }

  // The adaptive noise canceller: y = filter(x[n]), e = d[n] - y, update(e).
  py::array adapt(const py::handle& x, const py::handle& desired) {
    return std::visit(
        [&](auto& f) -> py::array {
          using T = std::decay_t<decltype(f.weights()[0])>;
          const auto in = samples<T>(x, "x");
          const auto d = samples<T>(desired, "desired");
          same_length("LmsFilter.adapt", "x", in.size(), "desired", d.size());
          T* out = nullptr;
          auto result = new_array<T>(in.size(), out);
          {
            py::gil_scoped_release nogil;
            std::lock_guard lock(mutex_);
            for (std::size_t i = 0; i < in.size(); ++i) {
              const T e = d.span[i] - f.filter(in.span[i]);
              f.update(e);
              out[i] = e;
            }
          }
          return result;
        },
        f_);
  }

  [[nodiscard]] py::array weights() const {
    return std::visit(
        [this](const auto& f) -> py::array {
          std::unique_lock lock(mutex_);
          const auto w = f.weights();
          std::vector<std::decay_t<decltype(w[0])>> copy(w.begin(), w.end());
          lock.unlock();
          return to_array(copy);
        },
        f_);
  }
  void set_weights(const py::handle& w) {
    std::visit(
        [&](auto& f) {
          using T = std::decay_t<decltype(f.weights()[0])>;
          const auto given = samples<T>(w, "weights");
          std::lock_guard lock(mutex_);
          f.set_weights(given.span);
        },
        f_);
  }
  void reset() {
    std::lock_guard lock(mutex_);
    std::visit([](auto& f) { f.reset(); }, f_);
  }
  void reset_weights() {
    std::lock_guard lock(mutex_);
    std::visit([](auto& f) { f.reset_weights(); }, f_);
  }
  [[nodiscard]] std::size_t nonfinite_events() const {
    std::lock_guard lock(mutex_);
    return std::visit([](const auto& f) { return f.nonfinite_events(); }, f_);
  }
  [[nodiscard]] const dsp::LmsConfig& config() const {
    return std::visit([](const auto& f) -> const dsp::LmsConfig& { return f.config(); }, f_);
  }
  [[nodiscard]] py::object dtype() const { return py::dtype(f_.index() == 0 ? "float64" : "float32"); }

 private:
  std::variant<dsp::LmsFilter<double>, dsp::LmsFilter<float>> f_{std::in_place_index<0>, dsp::LmsConfig{}};
  mutable std::mutex mutex_;  // filter()/adapt() run without the GIL: every access to the state takes it
};

// Welch -------------------------------------------------------------------

dsp::Window window_of(const py::object& w) {
  if (py::isinstance<py::str>(w)) {
    const auto name = w.cast<std::string>();
    if (name == "kaiser") throw py::value_error("welch: the kaiser window needs its beta: window=('kaiser', beta)");
    return {dsp::parse_window_type(name), 0.0};
  }
  if (py::isinstance<py::tuple>(w)) {
    const auto t = w.cast<py::tuple>();
    if (t.size() == 2 && t[0].cast<std::string>() == "kaiser") return dsp::Window::kaiser(t[1].cast<double>());
  }
  throw py::type_error("welch: window: expected a name ('hann', 'hamming', 'boxcar', 'blackman') or ('kaiser', beta)");
}

py::tuple welch(const py::handle& x_obj, double fs, const py::object& window, std::optional<std::size_t> nperseg,
                std::optional<std::size_t> noverlap, std::optional<std::size_t> nfft, const py::object& detrend,
                bool return_onesided, const std::string& scaling, const std::string& average) {
  if (!return_onesided) throw py::value_error("welch: only one-sided spectra of real signals (return_onesided=True)");
  const auto x = samples<double>(x_obj, "x");
  dsp::Detrend d = dsp::Detrend::constant;
  if (py::isinstance<py::bool_>(detrend) && !detrend.cast<bool>()) {
    d = dsp::Detrend::none;
  } else if (py::isinstance<py::str>(detrend)) {
    const auto name = detrend.cast<std::string>();
    if (name == "none") d = dsp::Detrend::none;
    else if (name != "constant") throw py::value_error("welch: detrend '" + name + "': expected 'constant', 'none' or False");
  } else {
    throw py::type_error("welch: detrend: expected 'constant', 'none' or False");
  }
  // scipy: nperseg defaults to 256, clipped to the signal's length.
  const dsp::WelchConfig c{.fs = fs,
                           .window = window_of(window),
                           .nperseg = nperseg.value_or(std::min<std::size_t>(256, std::max<std::size_t>(1, x.size()))),
                           .noverlap = noverlap,
                           .nfft = nfft,
                           .detrend = d,
                           .scaling = dsp::parse_scaling(scaling),
                           .average = dsp::parse_average(average)};
  dsp::PowerSpectrum s;
  {
    py::gil_scoped_release nogil;
    dsp::Welch w(c);
    s = w.estimate(x.span);
  }
  return py::make_tuple(to_array(s.frequencies), to_array(s.power));
}

// Epochs and the paper's analysis ----------------------------------------

std::optional<double> optional_number(const py::handle& h) {
  if (h.is_none()) return std::nullopt;
  return h.cast<double>();
}

py::dict average_epochs(const py::handle& data, const py::handle& events_obj, double fs, double tmin, double tmax,
                        const py::object& baseline, std::optional<double> reject) {
  py::module_ np = py::module_::import("numpy");
  py::array arr = py::isinstance<py::array>(data) ? py::reinterpret_borrow<py::array>(data) : py::array(np.attr("asarray")(data));
  const bool single = arr.ndim() == 1;
  if (arr.ndim() != 1 && arr.ndim() != 2) {
    throw py::value_error("average_epochs: data: expected (samples,) or (channels, samples), got " +
                          std::to_string(arr.ndim()) + " dimensions");
  }
  std::vector<Samples<double>> rows;
  if (single) {
    rows.push_back(samples<double>(arr, "data"));
  } else {
    for (py::ssize_t c = 0; c < arr.shape(0); ++c) rows.push_back(samples<double>(arr[py::int_(c)], "data"));
  }
  std::vector<std::span<const double>> channels;
  for (const auto& r : rows) channels.push_back(r.span);
  py::array ev = np.attr("asarray")(events_obj);
  if (ev.size() > 0 && ev.dtype().kind() != 'i' && ev.dtype().kind() != 'u') {
    throw py::type_error("average_epochs: events: expected integer sample indices, got " + dtype_name(ev.dtype()));
  }
  if (ev.ndim() != 1) throw py::value_error("average_epochs: events: expected a 1-D array of sample indices");
  const auto events = py::array_t<std::int64_t, py::array::c_style | py::array::forcecast>::ensure(ev);
  const std::span<const std::int64_t> e(events.data(), static_cast<std::size_t>(events.size()));
  std::optional<dsp::Baseline> b;
  if (!baseline.is_none()) {
    const auto t = baseline.cast<py::tuple>();
    if (t.size() != 2) throw py::value_error("average_epochs: baseline: expected (start, end) or None");
    b = dsp::Baseline{optional_number(t[0]), optional_number(t[1])};
  }
  const dsp::EpochConfig c{.fs = fs, .tmin = tmin, .tmax = tmax, .baseline = b, .reject_peak_to_peak = reject};
  dsp::EventAverage a;
  {
    py::gil_scoped_release nogil;
    a = dsp::average_epochs(channels, e, c);
  }
  py::array_t<double> avg({static_cast<py::ssize_t>(a.average.size()),
                           static_cast<py::ssize_t>(a.average.empty() ? 0 : a.average.front().size())});
  double* out = avg.mutable_data();
  for (const auto& ch : a.average) out = std::copy(ch.begin(), ch.end(), out);
  py::object average = single ? py::object(avg[py::int_(0)]) : py::object(avg);
  return py::dict("times"_a = to_array(a.times), "average"_a = average, "used"_a = a.used, "rejected"_a = a.rejected,
                  "out_of_range"_a = a.out_of_range, "nonfinite"_a = a.nonfinite);
}

dsp::PaperEvokedConfig evoked_config(double fs, double start, double window, double threshold, bool drop_incomplete) {
  return {.fs = fs, .start = start, .window = window, .threshold = threshold, .drop_incomplete = drop_incomplete};
}

py::dict paper_evoked(const py::handle& x_obj, const py::handle& trigger_obj, double fs, double start, double window,
                      double threshold, bool drop_incomplete) {
  const auto x = samples<double>(x_obj, "x");
  const auto t = samples<double>(trigger_obj, "trigger");
  same_length("paper_evoked", "x", x.size(), "trigger", t.size());
  dsp::PaperEvoked e;
  {
    py::gil_scoped_release nogil;
    e = dsp::paper_evoked(x.span, t.span, evoked_config(fs, start, window, threshold, drop_incomplete));
  }
  return py::dict("times"_a = to_array(e.times), "average"_a = to_array(e.average), "used"_a = e.used,
                  "incomplete"_a = e.incomplete);
}

py::dict paper_snr(const py::handle& x_obj, const py::handle& trigger_obj, double fs, std::pair<double, double> band,
                   double start, double window, double threshold, bool drop_incomplete,
                   std::pair<double, double> signal_window) {
  const auto x = samples<double>(x_obj, "x");
  const auto t = samples<double>(trigger_obj, "trigger");
  same_length("paper_snr", "x", x.size(), "trigger", t.size());
  const dsp::PaperSnrConfig c{.evoked = evoked_config(fs, start, window, threshold, drop_incomplete),
                              .band_low = band.first,
                              .band_high = band.second,
                              .signal_from = signal_window.first,
                              .signal_to = signal_window.second};
  dsp::PaperSnr s;
  {
    py::gil_scoped_release nogil;
    s = dsp::paper_snr(x.span, t.span, c);
  }
  return py::dict("snr_db"_a = s.snr_db, "signal_power"_a = s.signal_power, "noise_power"_a = s.noise_power,
                  "band"_a = py::make_tuple(s.band_low, s.band_high), "epochs"_a = s.epochs,
                  "incomplete"_a = s.incomplete, "times"_a = to_array(s.evoked.times),
                  "average"_a = to_array(s.evoked.average));
}

// Beat-locked SNR ---------------------------------------------------------

dsp::BeatSnrConfig beat_config(double fs, const py::kwargs& kw) {
  dsp::BeatSnrConfig c{.fs = fs};
  for (const auto& [k, v] : kw) {
    const auto key = k.cast<std::string>();
    double* field = key == "detect_low"        ? &c.detect_low
                    : key == "detect_high"     ? &c.detect_high
                    : key == "height_fraction" ? &c.height_fraction
                    : key == "min_interval"    ? &c.min_interval
                    : key == "band_low"        ? &c.band_low
                    : key == "band_high"       ? &c.band_high
                    : key == "before"          ? &c.before
                    : key == "after"           ? &c.after
                    : key == "skip"            ? &c.skip
                                               : nullptr;
    if (!field) {
      throw py::type_error("unexpected keyword argument '" + key +
                           "' (the beat settings are detect_low, detect_high, height_fraction, min_interval, "
                           "band_low, band_high, before, after, skip)");
    }
    *field = v.cast<double>();
  }
  c.validate();
  return c;
}

py::array_t<std::int64_t> find_r_peaks(const py::handle& x_obj, double fs, const py::kwargs& kw) {
  const auto x = samples<double>(x_obj, "x");
  const auto c = beat_config(fs, kw);
  std::vector<std::size_t> peaks;
  {
    py::gil_scoped_release nogil;
    peaks = dsp::find_r_peaks(x.span, c);
  }
  std::vector<std::int64_t> p(peaks.begin(), peaks.end());
  return to_array(p);
}

py::dict beat_locked_snr(const py::handle& column_obj, const py::handle& input_obj, const py::handle& peaks_obj,
                         double fs, const py::kwargs& kw) {
  const auto column = samples<double>(column_obj, "column");
  const auto input = samples<double>(input_obj, "input");
  same_length("beat_locked_snr", "column", column.size(), "input", input.size());
  const auto c = beat_config(fs, kw);
  py::module_ np = py::module_::import("numpy");
  py::array pk = np.attr("asarray")(peaks_obj);
  if (pk.size() > 0 && pk.dtype().kind() != 'i' && pk.dtype().kind() != 'u') {
    throw py::type_error("beat_locked_snr: peaks: expected integer sample indices, got " + dtype_name(pk.dtype()));
  }
  const auto p64 = py::array_t<std::int64_t, py::array::c_style | py::array::forcecast>::ensure(pk);
  std::vector<std::size_t> peaks;
  for (py::ssize_t i = 0; i < p64.size(); ++i) {
    const auto v = p64.data()[i];
    if (v < 0) throw py::value_error("beat_locked_snr: peaks: negative sample index " + std::to_string(v));
    peaks.push_back(static_cast<std::size_t>(v));
  }
  dsp::BeatScore s;
  {
    py::gil_scoped_release nogil;
    s = dsp::beat_locked_snr(column.span, input.span, peaks, c);
  }
  return py::dict("snr_db"_a = s.snr_db, "beat_kept"_a = s.beat_kept, "beats"_a = s.beats);
}

// Figures of merit against a known clean signal.
template <double (*F)(std::span<const double>, std::span<const double>)>
double against_clean(const py::handle& output_obj, const py::handle& clean_obj, const char* name) {
  const auto out = samples<double>(output_obj, "output");
  const auto clean = samples<double>(clean_obj, "clean");
  same_length(name, "output", out.size(), "clean", clean.size());
  py::gil_scoped_release nogil;
  return F(out.span, clean.span);
}

}  // namespace

void bind_dsp(py::module_& m) {
  m.def("butter", &butter, "order"_a, "cutoff"_a, "btype"_a = "lowpass", "fs"_a = 2.0,
        R"doc(Butterworth design as second-order sections, ``scipy.signal.butter(order, cutoff, btype, fs=fs, output='sos')``.

order: 1..16 (band-pass/band-stop: the prototype's order, giving ``order`` sections).
cutoff: Hz (a number; ``[low, high]`` for bandpass/bandstop), strictly between 0 and fs/2.
btype: 'lowpass', 'highpass', 'bandpass' or 'bandstop'.
fs: sampling rate in Hz (default 2.0: frequencies relative to Nyquist, as scipy without fs).

Returns a float64 array of shape (n_sections, 6), rows b0 b1 b2 a0 a1 a2.)doc");

  m.def(
      "sosfilt",
      [](const py::handle& sos, const py::handle& x) {
        dsp::BiquadCascade<double> f(sections_of(sos));
        const auto in = samples<double>(x, "x");
        double* out = nullptr;
        auto result = new_array<double>(in.size(), out);
        {
          py::gil_scoped_release nogil;
          f.filter(in.span, std::span<double>(out, in.size()));
        }
        return result;
      },
      "sos"_a, "x"_a,
      R"doc(Filters ``x`` through the sections from rest: ``scipy.signal.sosfilt(sos, x)`` (transposed direct form II).
For filtering in chunks with state, use :class:`SosFilter`.)doc");

  m.def(
      "sosfiltfilt",
      [](const py::handle& sos, const py::handle& x) {
        const auto s = sections_of(sos);
        const auto in = samples<double>(x, "x");
        std::vector<double> y;
        {
          py::gil_scoped_release nogil;
          y = dsp::sosfiltfilt(s, in.span);
        }
        return to_array(y);
      },
      "sos"_a, "x"_a,
      "Zero-phase filtering, ``scipy.signal.sosfiltfilt(sos, x)`` with its defaults (odd padding). Refuses NaN.");

  m.def(
      "sosfilt_zi",
      [](const py::handle& sos) {
        const auto s = sections_of(sos);
        const auto zi = dsp::sosfilt_zi(s);
        py::array_t<double> a({static_cast<py::ssize_t>(zi.size() / 2), py::ssize_t{2}});
        std::copy(zi.begin(), zi.end(), a.mutable_data());
        return a;
      },
      "sos"_a, "``scipy.signal.sosfilt_zi(sos)``: the state at rest after a unit step, shape (n_sections, 2).");

  py::class_<SosFilter>(m, "SosFilter", R"doc(A cascade of second-order sections that keeps its state between calls.

``SosFilter(sos, dtype=numpy.float64)``; ``filter(x)`` continues where the last call ended, so filtering
a signal in chunks of any size gives exactly the result of one call (and of ``scipy.signal.sosfilt``
to rounding). ``dtype=numpy.float32`` computes in single precision and takes and returns float32.
A NaN or infinite sample gives NaN, restarts the filter from rest and is counted (``nonfinite_events``).)doc")
      .def(py::init<const py::handle&, const py::object&>(), "sos"_a, "dtype"_a = py::none())
      .def("filter", &SosFilter::filter, "x"_a, "Filters the samples ``x`` (1-D) and returns the output, same dtype.")
      .def("reset", &SosFilter::reset, "Clears the filter memory (back to rest); coefficients and counters stay.")
      .def_property_readonly("sos", &SosFilter::sos, "The sections, normalised to a0 = 1, shape (n_sections, 6).")
      .def_property_readonly("dtype", &SosFilter::dtype, "float64 or float32.")
      .def_property_readonly("nonfinite_events", &SosFilter::nonfinite_events, "Non-finite samples seen so far.")
      .def_property("state", &SosFilter::state, &SosFilter::set_state,
                    "The memory (z1, z2) of each section, shape (n_sections, 2): scipy's ``zi``/``zf`` layout.");

  py::class_<Lms>(m, "LmsFilter", R"doc(LMS (or NLMS with ``normalised=True``) adaptive FIR filter that keeps its state.

``LmsFilter(taps=32, step=0.01, normalised=False, regulariser=1e-15, dtype=numpy.float64)``.
``filter(x)`` pushes each sample and returns ``y[n] = sum_k w[k] x[n-k]`` (no adaptation);
``update(e)`` adapts to the error of the last sample; ``adapt(x, desired)`` runs the noise canceller
``e[n] = desired[n] - filter(x[n])``, ``update(e[n])`` over whole arrays and returns ``e``.
NLMS divides the step by ``regulariser + sum_k x[n-k]^2`` (stable for 0 < step < 2).)doc")
      .def(py::init<std::size_t, double, bool, double, const py::object&>(), "taps"_a = 32, "step"_a = 0.01,
           "normalised"_a = false, "regulariser"_a = 1e-15, "dtype"_a = py::none())
      .def("filter", &Lms::filter, "x"_a, "Pushes the samples and returns the filter outputs (weights unchanged).")
      .def("update", &Lms::update, "error"_a, "Adapts the weights to the error of the last filtered sample.")
      .def("adapt", &Lms::adapt, "x"_a, "desired"_a,
           "For each sample: y = filter(x[n]), e = desired[n] - y, update(e). Returns the errors e (the cleaned signal).")
      .def("reset", &Lms::reset, "Clears the input history; the weights stay.")
      .def("reset_weights", &Lms::reset_weights, "Sets every weight to 0.")
      .def_property("weights", &Lms::weights, &Lms::set_weights, "The weights, newest tap first.")
      .def_property_readonly("taps", [](const Lms& l) { return l.config().taps; }, "Number of taps.")
      .def_property_readonly("step", [](const Lms& l) { return l.config().step; }, "The step size.")
      .def_property_readonly("normalised", [](const Lms& l) { return l.config().normalised; }, "True for NLMS.")
      .def_property_readonly("regulariser", [](const Lms& l) { return l.config().regulariser; }, "NLMS regulariser.")
      .def_property_readonly("dtype", &Lms::dtype, "float64 or float32.")
      .def_property_readonly("nonfinite_events", &Lms::nonfinite_events, "Non-finite samples and errors seen.");

  m.def("welch", &welch, "x"_a, "fs"_a = 1.0, "window"_a = "hann", "nperseg"_a = py::none(), "noverlap"_a = py::none(),
        "nfft"_a = py::none(), "detrend"_a = "constant", "return_onesided"_a = true, "scaling"_a = "density",
        "average"_a = "mean",
        R"doc(Welch power spectral density, the numbers of ``scipy.signal.welch`` with the same arguments.

Returns ``(f, Pxx)``. window: 'hann', 'hamming', 'boxcar', 'blackman' or ('kaiser', beta) (periodic);
nperseg defaults to 256 clipped to len(x); an explicit nperseg longer than x is an error (scipy shrinks it);
detrend 'constant' or 'none'/False; scaling 'density' (V^2/Hz) or 'spectrum' (V^2); average 'mean' or 'median'.
A NaN or infinite sample is a ValueError naming its index.)doc");

  m.def(
      "noise_band_power",
      [](const py::handle& x_obj, double fs, double low, double high) {
        const auto x = samples<double>(x_obj, "x");
        py::gil_scoped_release nogil;
        return dsp::noise_band_power(x.span, fs, low, high);
      },
      "x"_a, "fs"_a, "low"_a = 5.0, "high"_a = 125.0,
      "The DNF paper's noise power: Welch 'spectrum' bins (nperseg = fs, 1 Hz) summed over [low, min(high, fs/2)] Hz; "
      "NaN for less than one second.");

  m.def("average_epochs", &average_epochs, "data"_a, "events"_a, "fs"_a, "tmin"_a = -0.2, "tmax"_a = 0.5,
        "baseline"_a = py::make_tuple(py::none(), 0.0), "reject"_a = py::none(),
        R"doc(Event-locked average with MNE's ``Epochs(...).average()`` conventions.

data: (samples,) or (channels, samples) float64; events: sample indices (int).
Epochs are samples round(tmin fs) .. round(tmax fs) around each event, inclusive; baseline (start, end) in s
(None = the epoch's edge; ``baseline=None``: no correction); reject: peak-to-peak threshold (any channel).
Returns a dict: times, average (same layout as data), used, rejected, out_of_range, nonfinite.)doc");

  m.def("paper_evoked", &paper_evoked, "x"_a, "trigger"_a, "fs"_a, "start"_a = 0.0, "window"_a = 1.0,
        "threshold"_a = 0.5, "drop_incomplete"_a = false,
        R"doc(The DNF paper's evoked potential (``dnfkit p300 --mode paper``): the mean of ``window``-second
windows starting at every sample whose trigger exceeds ``threshold`` (after ``start`` s), no baseline,
no rejection. A window past the end is an error unless ``drop_incomplete``.
Returns a dict: times, average, used, incomplete.)doc");

  m.def("paper_snr", &paper_snr, "x"_a, "trigger"_a, "fs"_a, "band"_a = std::pair<double, double>{5.0, 125.0},
        "start"_a = 0.0, "window"_a = 1.0, "threshold"_a = 0.5, "drop_incomplete"_a = false,
        "signal_window"_a = std::pair<double, double>{0.3, 0.5},
        R"doc(The DNF paper's SNR (thesis eq. 7.19, ``dnfkit snr``): signal power = median of the squared paper-mode
average over ``signal_window`` s; noise power = Welch 'spectrum' 1 Hz bins summed over ``band`` Hz, on the
data after ``start``. Returns a dict: snr_db, signal_power, noise_power, band (as used), epochs,
incomplete, times, average.)doc");

  m.def("evoked_signal_power",
        [](const py::handle& vep_obj, double fs, double from, double to) {
          const auto vep = samples<double>(vep_obj, "vep");
          return dsp::evoked_signal_power(vep.span, fs, from, to);
        },
        "vep"_a, "fs"_a, "start"_a = 0.3, "end"_a = 0.5,
        "median(vep[int(start fs):int(end fs)]^2), the paper's signal power of an evoked potential.");

  m.def("find_r_peaks", &find_r_peaks, "x"_a, "fs"_a,
        R"doc(R-peak sample indices of an ECG trace (dsp/beat_snr.hpp): zero-phase 5-20 Hz band-pass, polarity from
the 99.5th percentiles, peaks >= 40 % of the 99th percentile and 0.33 s apart. Keyword arguments change the
beat settings: detect_low, detect_high, height_fraction, min_interval, band_low, band_high, before, after, skip.)doc");

  m.def("beat_locked_snr", &beat_locked_snr, "column"_a, "input"_a, "peaks"_a, "fs"_a,
        R"doc(The ECG beat-locked ensemble SNR of ``column`` on the beats ``peaks`` (found on ``input``): both
band-passed 0.5-45 Hz, epochs -0.25..+0.45 s after the first 30 s; SNR = 10 log10(var(mean beat) / mean
residual power), beat_kept = the column's mean beat's least-squares gain on the input's.
Returns a dict: snr_db, beat_kept, beats. Same keyword settings as :func:`find_r_peaks`.)doc");

  m.def(
      "snr_db",
      [](const py::handle& o, const py::handle& c) { return against_clean<&dsp::snr_db>(o, c, "snr_db"); },
      "output"_a, "clean"_a, "10 log10(|clean|^2 / |output - clean|^2) against a known clean signal.");
  m.def(
      "scale_invariant_snr_db",
      [](const py::handle& o, const py::handle& c) {
        return against_clean<&dsp::scale_invariant_snr_db>(o, c, "scale_invariant_snr_db");
      },
      "output"_a, "clean"_a, "SI-SNR: the clean signal scaled by best_fit_gain first.");
  m.def(
      "best_fit_gain",
      [](const py::handle& o, const py::handle& c) { return against_clean<&dsp::best_fit_gain>(o, c, "best_fit_gain"); },
      "output"_a, "clean"_a, "The gain g minimising |output - g clean|^2: how much of the clean signal survives.");
}

}  // namespace dnfkit::python
