// The Deep Neuronal Filter, the whole cleaning chain (pipeline::Chain, with
// the settings schema of its TOML keys), recordings (io) and the simulator.

#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <cstdint>
#include <filesystem>
#include <fstream>
#include <limits>
#include <memory>
#include <mutex>
#include <set>
#include <sstream>
#include <string>
#include <variant>
#include <vector>

#include "arrays.hpp"
#include "bindings.hpp"
#include "dnfkit/datasets/simulator.hpp"
#include "dnfkit/dnf/deep_neuronal_filter.hpp"
#include "dnfkit/io/atomic_file.hpp"
#include "dnfkit/io/recording.hpp"
#include "dnfkit/pipeline/chain.hpp"
#include "dnfkit/pipeline/chain_settings.hpp"
#include "dnfkit/pipeline/channels.hpp"

namespace dnfkit::python {
namespace {

using namespace pybind11::literals;
namespace fs = std::filesystem;

/// A vector handed to numpy without a copy (the array owns it).
py::array_t<double> take(std::vector<double>&& v) {
  auto* owned = new std::vector<double>(std::move(v));
  py::capsule free_it(owned, [](void* p) { delete static_cast<std::vector<double>*>(p); });
  return py::array_t<double>(static_cast<py::ssize_t>(owned->size()), owned->data(), free_it);
}

std::string path_of(const py::handle& p) { return py::str(py::module_::import("os").attr("fspath")(p)).cast<std::string>(); }

/// A setting's value as its Python object (bool, int, float, str).
py::object python_value(const pipeline::SettingValue& v) {
  return std::visit([](const auto& x) -> py::object { return py::cast(x); }, v);
}

// The Deep Neuronal Filter --------------------------------------------------

// The chain's DNF (dnf::PrecisionAwareDnf) at a sampling rate: its settings
// are the chain's [dnf] keys, in their units (the time constants in seconds).
class Dnf {
 public:
  Dnf(dnf::PrecisionAwareDnf f, double fs) : f_(std::move(f)), fs_(fs) {}

  py::array_t<double> filter(const py::handle& signal_obj, const py::handle& reference_obj, bool learn) {
    const auto signal = samples<double>(signal_obj, "signal");
    const auto reference = samples<double>(reference_obj, "reference");
    same_length("DeepNeuronalFilter.filter", "signal", signal.size(), "reference", reference.size());
    const std::size_t n = signal.size();
    double* out = nullptr;
    auto result = new_array<double>(n, out);
    {
      py::gil_scoped_release nogil;
      std::lock_guard lock(mutex_);
      remover_.resize(n);
      delayed_.resize(n);
      std::visit(
          [&](auto& f) {
            for (std::size_t i = 0; i < n; ++i) {
              out[i] = f.filter(signal.span[i], reference.span[i], learn);
              remover_[i] = f.remover();
              delayed_[i] = f.delayed_signal();
            }
          },
          f_.typed());
    }
    return result;
  }

  /// f(the typed filter), serialised with filter() calls of other threads.
  template <class F>
  auto with(F&& f) const {
    std::lock_guard lock(mutex_);
    return std::visit([&](const auto& d) { return f(d); }, f_.typed());
  }

  [[nodiscard]] py::array_t<double> remover() const {
    std::lock_guard lock(mutex_);
    return to_array(remover_);
  }
  [[nodiscard]] py::array_t<double> delayed_signal() const {
    std::lock_guard lock(mutex_);
    return to_array(delayed_);
  }

  [[nodiscard]] py::array_t<double> weight_distances() const {
    return with([](const auto& d) {
      std::vector<double> w;
      for (std::size_t l = 0; l < d.network().size(); ++l) w.push_back(d.network().weight_distance(l));
      return to_array(w);
    });
  }
  [[nodiscard]] bool single() const noexcept { return f_.single_precision(); }
  [[nodiscard]] double fs() const noexcept { return fs_; }
  /// The [dnf] keys of the chain this filter belongs to, in the chain's units.
  [[nodiscard]] py::dict config() const {
    pipeline::ChainConfig chain;
    chain.canceller.fs = fs_;
    chain.single_precision = single();
    chain.canceller.dnf = with([](const auto& d) { return d.config(); });
    py::dict d;
    for (const auto& s : pipeline::chain_schema()) {
      if (s.section == "dnf") d[py::str(std::string(s.key))] = python_value(s.value_in(chain));
    }
    return d;
  }

  void reset() {
    std::lock_guard lock(mutex_);
    std::visit([](auto& d) { d.reset(); }, f_.typed());
  }
  void restart() {
    std::lock_guard lock(mutex_);
    f_.restart();
  }

  [[nodiscard]] std::string text() const {
    std::ostringstream out;
    with([&](const auto& d) {
      d.save(out);
      return 0;
    });
    return out.str();
  }
  static std::unique_ptr<Dnf> from_text(const std::string& text, double fs, bool single) {
    std::istringstream in(text);
    return std::make_unique<Dnf>(dnf::PrecisionAwareDnf::load(in, single), fs);
  }

  void save(const std::string& path) const {
    const auto text_now = text();
    py::gil_scoped_release nogil;
    io::AtomicFile out(path);
    out.stream() << text_now;
    out.commit();
  }
  static std::unique_ptr<Dnf> load(const std::string& path, double fs, bool single) {
    std::ifstream in(path);
    if (!in) file_not_found(path);
    std::string text((std::istreambuf_iterator<char>(in)), {});
    try {
      return from_text(text, fs, single);
    } catch (const std::exception& e) {
      throw py::value_error(path + ": " + e.what());
    }
  }

 private:
  dnf::PrecisionAwareDnf f_;
  double fs_;
  std::vector<double> remover_, delayed_;
  mutable std::mutex mutex_;
};

// Chain settings from keyword arguments -------------------------------------

bool is_section(const std::string& name) {
  for (const auto s : pipeline::chain_sections) {
    if (s == name) return true;
  }
  return false;
}

const pipeline::Setting* find_setting(std::string_view section, std::string_view key) {
  for (const auto& s : pipeline::chain_schema()) {
    if ((section.empty() || s.section == section) && s.key == key) return &s;
  }
  return nullptr;
}

std::string dotted(const pipeline::Setting& s) { return std::string(s.section) + "." + std::string(s.key); }

std::string all_keys() {
  std::string keys;
  for (const auto& s : pipeline::chain_schema()) keys += (keys.empty() ? "" : ", ") + std::string(s.key);
  return keys;
}

/// The Python value as a setting value, and whether its Python type is one
/// the setting takes (a wrong type is a TypeError, a wrong value a ValueError).
std::pair<pipeline::SettingValue, bool> setting_value(const pipeline::Setting& s, const py::handle& v,
                                                      const std::string& origin) {
  py::module_ np = py::module_::import("numpy");
  using pipeline::SettingType;
  if (PyBool_Check(v.ptr()) || py::isinstance(v, np.attr("bool_"))) {
    return {pipeline::SettingValue(v.cast<bool>()), s.type == SettingType::boolean};
  }
  if (PyIndex_Check(v.ptr())) {
    const py::int_ i = py::reinterpret_steal<py::int_>(PyNumber_Index(v.ptr()));
    const long long value = i.cast<long long>();
    const bool ok = s.type == SettingType::count || s.type == SettingType::number;
    if (value < 0) return {pipeline::SettingValue(static_cast<double>(value)), ok};
    return {pipeline::SettingValue(static_cast<std::uint64_t>(value)), ok};
  }
  if (PyFloat_Check(v.ptr()) || py::isinstance(v, np.attr("floating"))) {
    return {pipeline::SettingValue(v.cast<double>()), s.type == SettingType::number};
  }
  if (py::isinstance<py::str>(v)) return {pipeline::SettingValue(v.cast<std::string>()), s.type == SettingType::activation};
  throw py::type_error(origin + ": " + dotted(s) + ": got an object of type " +
                       py::str(py::type::of(v).attr("__name__")).cast<std::string>());
}

pipeline::ChainSettings settings_from(const py::dict& kwargs) {
  pipeline::ChainSettings settings;
  std::set<const pipeline::Setting*> given;
  const auto add = [&](const pipeline::Setting& s, const py::handle& value, const std::string& origin) {
    if (!given.insert(&s).second) throw py::value_error(dotted(s) + " is given twice (last as " + origin + ")");
    const auto [v, right_type] = setting_value(s, value, origin);
    try {
      settings.set(dotted(s), v, origin);
    } catch (const std::invalid_argument& e) {
      if (right_type) throw py::value_error(e.what());
      throw py::type_error(e.what());
    }
  };
  for (const auto& [k, v] : kwargs) {
    const auto name = k.cast<std::string>();
    if (is_section(name) && py::isinstance<py::dict>(v)) {
      for (const auto& [k2, v2] : v.cast<py::dict>()) {
        const auto key = k2.cast<std::string>();
        const auto* s = find_setting(name, key);
        if (!s) throw py::type_error(name + "[" + key + "]: unknown key of [" + name + "]");
        add(*s, v2, name + "[\"" + key + "\"]");
      }
      continue;
    }
    const auto dot = name.find('.');
    const auto* s = dot == std::string::npos ? find_setting("", name)
                                             : find_setting(std::string_view(name).substr(0, dot),
                                                            std::string_view(name).substr(dot + 1));
    if (!s) {
      throw py::type_error("unexpected keyword argument '" + name + "' (the chain settings are the TOML keys: " +
                           all_keys() + "; or dnf={...}, prefilter={...}, guard={...}, baselines={...})");
    }
    add(*s, v, "keyword " + name);
  }
  return settings;
}

py::dict settings_dict(const pipeline::ChainConfig& c) {
  py::dict d;
  for (const auto& s : pipeline::chain_schema()) d[py::str(dotted(s))] = python_value(s.value_in(c));
  return d;
}

// The cleaning chain ----------------------------------------------------------

/// The references of a run: one array, or K of them (a list or tuple of
/// arrays, or the rows of a 2-D array).
std::vector<Samples<double>> reference_samples(const py::handle& obj) {
  std::vector<Samples<double>> out;
  const auto one_each = [&](const py::sequence& items) {
    for (std::size_t k = 0; k < items.size(); ++k) {
      const std::string name = "reference[" + std::to_string(k) + "]";
      out.push_back(samples<double>(items[k], name.c_str()));
    }
  };
  if (py::isinstance<py::array>(obj) && py::reinterpret_borrow<py::array>(obj).ndim() == 2) {
    one_each(py::reinterpret_borrow<py::sequence>(obj));
  } else if ((py::isinstance<py::list>(obj) || py::isinstance<py::tuple>(obj)) && py::len(obj) > 0 &&
             (py::isinstance<py::array>(obj[py::int_(0)]) || py::isinstance<py::list>(obj[py::int_(0)]) ||
              py::isinstance<py::tuple>(obj[py::int_(0)]))) {
    one_each(py::reinterpret_borrow<py::sequence>(obj));
  } else {
    out.push_back(samples<double>(obj, "reference"));
  }
  return out;
}

class Chain {
 public:
  explicit Chain(pipeline::Chain c) : chain_(std::move(c)) {}

  static std::unique_ptr<Chain> create(double fs, const py::object& config_file, std::size_t references,
                                       const py::kwargs& kwargs) {
    if (references < 1) throw py::value_error("references: a chain takes at least one reference");
    auto settings = settings_from(kwargs);
    if (!config_file.is_none()) {
      const auto file = path_of(config_file);
      if (!fs::exists(file)) file_not_found(file);
      try {
        const auto root = pipeline::TomlReader::parse_file(file);
        settings.read(root, pipeline::TomlReader(file));  // keywords given win, as flags do
      } catch (const std::exception& e) {
        throw py::value_error(e.what());
      }
    }
    return std::make_unique<Chain>(pipeline::Chain(settings.resolve(fs, references)));
  }

  static std::unique_ptr<Chain> load(const py::object& path_obj, const py::kwargs& kwargs) {
    const auto path = path_of(path_obj);
    const auto settings = settings_from(kwargs);
    if (!fs::exists(path)) file_not_found(path);
    try {
      auto c = pipeline::Chain::load(path);
      settings.check_matches(c.config(), path);
      return std::make_unique<Chain>(std::move(c));
    } catch (const std::exception& e) {
      throw py::value_error(e.what());
    }
  }

  py::tuple run(const py::handle& signal_obj, const py::handle& reference_obj, const py::handle& trigger_obj) {
    const auto signal = samples<double>(signal_obj, "signal");
    const auto references = reference_samples(reference_obj);
    if (references.size() != chain_.config().canceller.dnf.references) {
      throw py::value_error("run: " + std::to_string(references.size()) + " reference(s) given to a chain of " +
                            std::to_string(chain_.config().canceller.dnf.references) + " (Chain(fs, references=K))");
    }
    std::optional<Samples<double>> trigger;
    if (!trigger_obj.is_none()) trigger = samples<double>(trigger_obj, "trigger");
    pipeline::CleanedRecording r;
    std::size_t done = 0;
    {
      py::gil_scoped_release nogil;
      std::lock_guard lock(mutex_);
      std::vector<double> zeros;
      std::span<const double> t;
      if (trigger) {
        t = trigger->span;
      } else {
        zeros.assign(signal.size(), 0.0);
        t = zeros;
      }
      std::vector<std::span<const double>> refs;
      for (const auto& r0 : references) refs.push_back(r0.span);
      r = chain_.run(signal.span, refs, t);
      done = chain_.samples();
    }
    py::dict columns;
    for (std::size_t c = 0; c < r.output.labels.size(); ++c) {
      columns[py::str(r.output.labels[c])] = take(std::move(r.output.channels[c]));
    }
    std::vector<std::int64_t> events;
    for (const auto& e : r.output.events) events.push_back(static_cast<std::int64_t>(e.sample));
    const auto layers = static_cast<py::ssize_t>(r.distances.size());
    const auto times = static_cast<py::ssize_t>(r.distance_times.size());
    py::array_t<double> distances({layers, times});
    double* d = distances.mutable_data();
    for (const auto& l : r.distances) d = std::copy(l.begin(), l.end(), d);
    py::object guard = py::none();
    if (r.guard) {
      const auto g = r.guard->overall();
      guard = py::dict("enabled"_a = r.guard->config().enabled, "below_hz"_a = r.guard->reference_highpass(),
                       "applied"_a = g.applied, "signal_band_snr_db"_a = g.snr_db,
                       "signal_band_snr"_a = g.snr_text(), "loss_db"_a = g.loss_db,
                       "added"_a = g.added, "held_back_share"_a = r.guard->held_back_share(), "warning"_a = g.harm(),
                       "summary"_a = dnf::guard_summary(*r.guard));
    }
    py::dict info("fs"_a = r.output.fs, "delay"_a = r.delay, "divergences"_a = r.divergences,
                  "nonfinite"_a = r.nonfinite, "events"_a = to_array(events),
                  "distance_times"_a = take(std::move(r.distance_times)), "distances"_a = distances,
                  "guard"_a = guard, "samples"_a = done);
    return py::make_tuple(columns, info);
  }

  void save(const py::object& path) {
    const auto file = path_of(path);
    py::gil_scoped_release nogil;
    std::lock_guard lock(mutex_);
    chain_.save(file);
  }

  [[nodiscard]] const pipeline::Chain& chain() const noexcept { return chain_; }
  /// Read under the lock: run() changes it without the GIL (config and delay never change).
  [[nodiscard]] std::size_t samples_run() const {
    std::lock_guard lock(mutex_);
    return chain_.samples();
  }

 private:
  pipeline::Chain chain_;
  mutable std::mutex mutex_;
};

// Recordings and the simulator ------------------------------------------------

py::dict read_recording(const py::object& path_obj, const std::string& stream) {
  const auto path = path_of(path_obj);
  if (!fs::exists(path)) file_not_found(path);
  io::Recording r;
  {
    py::gil_scoped_release nogil;
    r = io::read_recording(path, {.stream = stream});
  }
  py::array_t<double> data({static_cast<py::ssize_t>(r.channels.size()), static_cast<py::ssize_t>(r.samples())});
  double* d = data.mutable_data();
  for (const auto& c : r.channels) d = std::copy(c.begin(), c.end(), d);
  py::list events;
  for (const auto& e : r.events) events.append(py::make_tuple(e.sample, e.text));
  std::vector<std::string> units;
  for (std::size_t c = 0; c < r.channels.size(); ++c) units.emplace_back(r.unit(c));
  return py::dict("fs"_a = r.fs, "labels"_a = r.labels, "units"_a = units, "data"_a = data, "events"_a = events);
}

// pipeline::chain_columns_in as {column: index}.
py::dict chain_columns(const std::vector<std::string>& labels, const std::string& channel) {
  std::vector<pipeline::ChainColumn> columns;
  try {
    columns = pipeline::chain_columns_in(labels, channel);
  } catch (const std::runtime_error& e) {
    throw py::value_error(e.what());
  }
  py::dict d;
  for (const auto& c : columns) d[py::str(c.column)] = c.index;
  return d;
}

void write_recording(const py::object& path_obj, const py::dict& channels, double fs, const py::object& events) {
  const auto path = path_of(path_obj);
  io::Recording r;
  r.fs = fs;
  std::vector<Samples<double>> kept;
  for (const auto& [k, v] : channels) {
    r.labels.push_back(k.cast<std::string>());
    kept.push_back(samples<double>(v, "channels"));
    if (kept.size() > 1) same_length("write_recording", r.labels.front().c_str(), kept.front().size(), r.labels.back().c_str(), kept.back().size());
    r.channels.emplace_back(kept.back().span.begin(), kept.back().span.end());
  }
  if (!events.is_none()) {
    for (const auto& e : events) {
      const auto t = e.cast<py::tuple>();
      if (t.size() != 2) throw py::value_error("write_recording: events: expected (sample, text) pairs");
      r.events.push_back({t[0].cast<std::size_t>(), t[1].cast<std::string>()});
    }
  }
  py::gil_scoped_release nogil;
  io::write_recording(path, r);
}

py::dict simulate(double seconds, std::uint64_t seed, double fs, const std::string& model, double crosstalk) {
  datasets::SimConfig c{.fs = fs, .seconds = seconds, .seed = seed, .crosstalk = crosstalk};
  c.model = datasets::parse_sim_model(model);
  datasets::SimRecording r;
  {
    py::gil_scoped_release nogil;
    r = datasets::simulate(c);
  }
  return py::dict("fs"_a = r.fs, "inner"_a = take(std::move(r.inner)), "outer"_a = take(std::move(r.outer)),
                  "trigger"_a = take(std::move(r.trigger)), "clean"_a = take(std::move(r.clean)),
                  "noise"_a = take(std::move(r.noise)));
}

}  // namespace

void bind_dnf(py::module_& m) {
  py::class_<Dnf>(m, "DeepNeuronalFilter", R"doc(The Deep Neuronal Filter: a streaming noise canceller that learns every sample.

A funnel-shaped net fed by a tapped delay line of the reference (ring electrode) predicts the noise in the
signal (inner electrode); ``filter(signal, reference)`` returns ``signal[n - delay] - remover[n]`` for
each sample, and learns from it. The object keeps its state, so filtering a recording in chunks of any
size gives exactly the result of one call on the whole arrays.

``DeepNeuronalFilter(fs, **settings)`` is the DNF of ``dnfkit.Chain(fs, **settings)``: the same
settings (the chain's TOML keys, e.g. ``taps=50``, ``power_seconds=10.0``, ``float=True``, or
``dnf={...}``), in the same units (time constants in seconds) and with the same defaults for fs. With
``enabled=False`` (no pre-filters) it computes the ``dnf`` and ``remover`` columns of that chain from the
raw inputs; ``config`` gives its [dnf] keys back.

A NaN or infinite input sample gives NaN for that sample, clears the delay lines (weights stay) and is
counted in ``nonfinite_events``.)doc")
      .def(py::init([](double fs, const py::kwargs& kwargs) {
             const auto c = settings_from(kwargs).resolve(fs);
             return std::make_unique<Dnf>(dnf::PrecisionAwareDnf(c.canceller.dnf, c.single_precision), fs);
           }),
           "fs"_a)
      .def("filter", &Dnf::filter, "signal"_a, "reference"_a, "learn"_a = true,
           R"doc(Filters equal-length float64 arrays and returns the cleaned output (delayed by ``delay``).
learn=False: the same outputs without learning steps. ``remover`` and ``delayed_signal`` then hold this
call's remover and delayed signal.)doc")
      .def_property_readonly("remover", &Dnf::remover, "The remover (the net's noise prediction) of the last filter() call.")
      .def_property_readonly("delayed_signal", &Dnf::delayed_signal, "The delayed signal of the last filter() call.")
      .def_property_readonly("delay", [](const Dnf& f) { return f.with([](const auto& x) { return x.delay(); }); },
                             "The signal delay D in samples: the output lags the input by D.")
      .def_property_readonly("taps", [](const Dnf& f) { return f.with([](const auto& x) { return x.config().taps; }); },
                             "Delay-line taps of the reference.")
      .def_property_readonly("layer_sizes",
                             [](const Dnf& f) { return f.with([](const auto& x) { return x.config().layer_sizes(); }); },
                             "Neurons per layer, input side first (the last is the output neuron).")
      .def_property_readonly("samples", [](const Dnf& f) { return f.with([](const auto& x) { return x.samples(); }); },
                             "Samples since construction or the last reset().")
      .def_property_readonly("divergence_events",
                             [](const Dnf& f) { return f.with([](const auto& x) { return x.divergence_events(); }); },
                             "How often the net diverged and was reset.")
      .def_property_readonly("nonfinite_events",
                             [](const Dnf& f) { return f.with([](const auto& x) { return x.nonfinite_events(); }); },
                             "Non-finite input samples seen.")
      .def_property_readonly("reference_power",
                             [](const Dnf& f) { return f.with([](const auto& x) { return x.reference_power(); }); },
                             "Running mean square of the reference (normalising only).")
      .def_property_readonly("signal_power",
                             [](const Dnf& f) { return f.with([](const auto& x) { return x.signal_power(); }); },
                             "Running mean square of the signal (normalising only).")
      .def_property_readonly("float", &Dnf::single, "True when the net computes in single precision.")
      .def_property_readonly("fs", &Dnf::fs, "The sampling rate its settings' seconds count in.")
      .def_property_readonly("config", &Dnf::config,
                             "Its [dnf] keys, in the chain's units: DeepNeuronalFilter(f.fs, **f.config) builds the same "
                             "(untrained) filter.")
      .def("weight_distances", &Dnf::weight_distances,
           "Euclidean distance of each layer's weights from their initial values (input side first).")
      .def("reset", &Dnf::reset, "Clears the delay lines, running powers and sample count; keeps the weights.")
      .def("restart", &Dnf::restart,
           "After a long gap: clears the delay lines only and learns again once they hold new samples.")
      .def(
          "save", [](const Dnf& f, const py::object& path) { f.save(path_of(path)); }, "path"_a,
          "Writes settings and weights in the C++ text format (dnf/README.md), atomically.")
      .def_static(
          "load",
          [](const py::object& path, double fs, bool single) { return Dnf::load(path_of(path), fs, single); }, "path"_a,
          "fs"_a, py::kw_only(), "float"_a = false,
          "A filter saved by save() (or the C++ side): its settings and weights, the delay lines from rest; fs: the "
          "rate it runs at (the file counts samples); float=True for a single-precision one.")
      .def(py::pickle([](const Dnf& f) { return py::make_tuple(f.single(), f.text(), f.fs()); },
                      [](const py::tuple& t) {
                        if (t.size() != 3) throw py::value_error("DeepNeuronalFilter: bad pickled state");
                        return Dnf::from_text(t[1].cast<std::string>(), t[2].cast<double>(), t[0].cast<bool>());
                      }));
}

void bind_pipeline(py::module_& m) {
  m.def(
      "chain_schema",
      [] {
        py::list out;
        for (const auto& s : pipeline::chain_schema()) {
          const char* type = s.type == pipeline::SettingType::boolean ? "bool"
                             : s.type == pipeline::SettingType::count ? "int"
                             : s.type == pipeline::SettingType::number ? "float"
                                                                       : "str";
          out.append(py::dict("section"_a = s.section, "key"_a = s.key, "type"_a = type, "minimum"_a = s.minimum,
                              "help"_a = s.help));
        }
        return out;
      },
      "Every chain setting (the TOML keys of [dnf], [prefilter], [baselines]) with its type and help.");

  m.def(
      "baselines",
      [] {
        py::list out;
        for (const auto* t : dnf::baseline_types()) {
          py::list columns;
          for (const auto c : t->columns) columns.append(py::str(std::string(c)));
          out.append(py::dict("name"_a = std::string(t->name), "columns"_a = py::tuple(columns),
                              "enabled_key"_a = std::string(t->enabled_key)));
        }
        return out;
      },
      "The registered baseline cancellers (dnf/canceller.hpp), in column order: name, columns, enabled_key.");

  m.def(
      "resolve_settings",
      [](double fs, const py::kwargs& kwargs) { return settings_dict(settings_from(kwargs).resolve(fs)); }, "fs"_a,
      "The whole chain configuration these settings give at fs, as {'section.key': value}.");

  py::class_<Chain>(m, "Chain", "The C++ cleaning chain (pipeline::Chain); use dnfkit.Chain.")
      .def(py::init([](double fs, const py::object& config, std::size_t references, const py::kwargs& kwargs) {
             return Chain::create(fs, config, references, kwargs);
           }),
           "fs"_a, py::kw_only(), "config"_a = py::none(), "references"_a = 1,
           "A chain for fs Hz of `references` references from the settings (TOML keys) and a config file.")
      .def_static(
          "load", [](const py::object& path, const py::kwargs& kwargs) { return Chain::load(path, kwargs); },
          "path"_a, "The chain saved in path; settings given must agree with it.")
      .def("run", &Chain::run, "signal"_a, "reference"_a, "trigger"_a = py::none(),
           "Runs the chain on; returns ({column: array}, {delay, divergences, ...}).")
      .def("save", &Chain::save, "path"_a, "Writes the whole trained chain (TOML), atomically.")
      .def_property_readonly("fs", [](const Chain& c) { return c.chain().config().canceller.fs; }, "Sampling rate, Hz.")
      .def_property_readonly("delay", [](const Chain& c) { return c.chain().delay(); }, "The DNF's delay, samples.")
      .def_property_readonly("references", [](const Chain& c) { return c.chain().config().canceller.dnf.references; },
                             "How many references the chain takes.")
      .def_property_readonly("samples", &Chain::samples_run, "Samples run so far.")
      .def_property_readonly("settings", [](const Chain& c) { return settings_dict(c.chain().config()); },
                             "Every setting that runs, {'section.key': value}.");

  m.def("read_recording", &read_recording, "path"_a, "stream"_a = "",
        R"doc(Reads a recording as ``dnfkit clean`` does: EDF/BDF (uV and mV in volts, annotations as events),
BrainVision (.vhdr), XDF (``stream``: the stream's name; default the first EEG stream; its marker
streams as events), WAV/FLAC and other audio, or a text table. Returns a dict: fs (0 for text),
labels, units ('V' for volts, else the file's: '' for a trigger), data (channels x samples,
float64), events [(sample, text)].)doc");
  m.def("chain_columns", &chain_columns, "labels"_a, "channel"_a = "",
        R"doc(Where the chain's columns are among the labels of a file ``dnfkit clean`` wrote, which names them by
the signal's label (Cz, Cz_dnf, Cz_remover, Cz_lms ..., the reference by its label or Cz_reference):
{'signal': 1, 'dnf': 2, ...} for the cleaned channel ``channel`` (its signal's label; empty: the only one).
Raises ValueError naming the channels there when it is none of them.)doc");
  m.def("write_recording", &write_recording, "path"_a, "channels"_a, "fs"_a, "events"_a = py::none(),
        R"doc(Writes {label: samples} by the file's extension, as ``dnfkit clean`` writes its outputs: EDF/BDF in uV
with events [(sample, text)] as annotations, WAV (float64), FLAC (24 bit), else a TSV table. Atomic.)doc");
  m.def("simulate", &simulate, py::kw_only(), "seconds"_a = 120.0, "seed"_a = 1, "fs"_a = 250.0, "model"_a = "ring",
        "crosstalk"_a = 0.1,
        R"doc(The simulator of ``dnfkit sim``: a ring-electrode recording with jaw-clench EMG and P300s, with
ground truth. Returns a dict: fs, inner, outer, trigger, clean, noise. model 'ring' or 'published' (500 Hz).)doc");
}

}  // namespace dnfkit::python
