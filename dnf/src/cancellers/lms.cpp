// The LMS and NLMS baselines: an adaptive FIR filter of the K references'
// delay lines (taps each), learning from the same error as its output. The
// references and the signal are seen in units of their running RMS, as the
// DNF sees them, so that one step suits any recording.

#include <cmath>
#include <stdexcept>
#include <string>

#include "dnfkit/dnf/canceller.hpp"
#include "dnfkit/dsp/delay_line.hpp"
#include "dnfkit/dsp/dot.hpp"
#include "dnfkit/dsp/format.hpp"
#include "dnfkit/dsp/running_power.hpp"

namespace dnfkit::dnf {
namespace {

// LMS: w += step e x. NLMS: w += step e x / (regulariser + x.x) over every
// reference's window; with one reference this is dsp::LmsFilter exactly.
class AdaptiveFir final : public Canceller {
 public:
  AdaptiveFir(double step, bool normalised, const ChainShape& shape)
      : step_(step), normalised_(normalised), warmup_(shape.warmup), weights_(shape.references),
        signal_power_(shape.power_time_constant) {
    for (std::size_t k = 0; k < shape.references; ++k) {
      lines_.emplace_back(shape.taps);
      weights_[k].assign(shape.taps, 0.0);
      reference_power_.emplace_back(shape.power_time_constant);
    }
  }

  void process(const Instant& in, std::span<double> out) override {
    bool finite = std::isfinite(in.signal);
    for (const double r : in.references) finite = finite && std::isfinite(r);
    if (!finite) {
      // The DNF has reset itself; the windows and scales start again.
      reset_windows();
      double mean = 0.0;
      for (const double r : in.delayed_references) mean += r;
      out[0] = in.delayed - mean / static_cast<double>(in.delayed_references.size());
      return;
    }
    ++samples_;
    const double out_scale = std::sqrt(signal_power_.push(in.signal));
    const double learn_scale = out_scale > 0.0 ? 1.0 / out_scale : 0.0;
    double y = 0.0, energy = 0.0;
    for (std::size_t k = 0; k < lines_.size(); ++k) {
      // The same unit-RMS scaling as the DNF's.
      lines_[k].push(in.references[k] * dsp::inverse_rms(reference_power_[k].push(in.references[k])));
      const double* window = lines_[k].newest_first().data();
      if (normalised_) energy += dsp::dot(window, window, weights_[k].size());
      y += dsp::dot(weights_[k].data(), window, weights_[k].size());
    }
    have_window_ = true;
    const double e = in.delayed - y * out_scale;
    if (in.learn && samples_ > warmup_) update(e * learn_scale, energy);
    out[0] = e;
  }

  void restart() override {
    for (auto& l : lines_) l.reset();
    have_window_ = false;
  }

  void archive(dsp::StateArchive& a) override {
    a.value(samples_);
    a.value(have_window_);
    for (auto& l : lines_) l.archive(a);
    for (auto& w : weights_) a.values(std::span<double>(w));
    for (auto& p : reference_power_) p.archive(a);
    signal_power_.archive(a);
  }

  [[nodiscard]] CancellerState state() const override {
    std::vector<double> all;
    for (const auto& w : weights_) all.insert(all.end(), w.begin(), w.end());
    return {{"weights", all}};
  }

  void restore(const CancellerState& state) override {
    const auto size = weights_.size() * weights_.front().size();
    if (state.size() != 1 || state[0].first != "weights" || state[0].second.size() != size) {
      throw std::invalid_argument("the saved weights do not fit " + std::to_string(weights_.size()) + " x " +
                                  std::to_string(weights_.front().size()) + " taps");
    }
    for (std::size_t k = 0; k < weights_.size(); ++k) {
      const auto from = state[0].second.begin() + static_cast<std::ptrdiff_t>(k * weights_[k].size());
      weights_[k].assign(from, from + static_cast<std::ptrdiff_t>(weights_[k].size()));
    }
  }

 private:
  // The regulariser keeps a silent window from dividing by zero.
  static constexpr double kRegulariser = 1e-15;

  void update(double error, double energy) {
    if (!have_window_ || !std::isfinite(error)) return;
    double mu = step_;
    if (normalised_) mu /= kRegulariser + energy;
    const double scaled = mu * error;
    bool finite = true;
    for (std::size_t k = 0; k < lines_.size(); ++k) {
      const auto window = lines_[k].newest_first();
      auto& w = weights_[k];
      for (std::size_t i = 0; i < w.size(); ++i) {
        w[i] += scaled * window[i];
        finite = finite && std::isfinite(w[i]);
      }
    }
    if (!finite) {  // diverged: learn again from zero weights
      for (auto& w : weights_) std::fill(w.begin(), w.end(), 0.0);
      for (auto& l : lines_) l.reset();
      have_window_ = false;
    }
  }

  void reset_windows() {
    for (auto& l : lines_) l.reset();
    for (auto& p : reference_power_) p.reset();
    signal_power_.reset();
    have_window_ = false;
    samples_ = 0;
  }

  double step_;
  bool normalised_;
  std::size_t warmup_, samples_ = 0;
  std::vector<dsp::DelayLine<double>> lines_;
  std::vector<std::vector<double>> weights_;
  std::vector<dsp::RunningPower> reference_power_;
  dsp::RunningPower signal_power_;
  bool have_window_ = false;
};

constexpr std::string_view kLmsColumns[] = {"lms"};
constexpr std::string_view kNlmsColumns[] = {"nlms"};
const SettingSpec kLmsSettings[] = {
    {"baselines", "lms", SettingType::boolean, 0, "compute the LMS baseline", true},
    {"baselines", "lms_step", SettingType::number, 0, "LMS step (unit-RMS inputs, default 2e-4)", 2e-4},
};
const SettingSpec kNlmsSettings[] = {
    {"baselines", "nlms", SettingType::boolean, 0, "compute the NLMS baseline", true},
    {"baselines", "nlms_step", SettingType::number, 0, "NLMS step (default 0.05)", 0.05},
};

void check_step(double step, bool normalised, const char* key) {
  if (!std::isfinite(step) || !(step > 0.0) || (normalised && !(step < 2.0))) {
    throw std::invalid_argument(std::string(key) + " " + dsp::format_number(step) +
                                (normalised ? " must lie in (0, 2)" : " must be positive and finite"));
  }
}

double fir_cost(const ChainShape& s) { return static_cast<double>(s.taps * s.references); }

}  // namespace

const CancellerType& lms_type() {
  static const CancellerType type{
      "lms", kLmsColumns, kLmsSettings, "baselines.lms",
      [](const CancellerSettings& s, const ChainShape&) {
        check_step(number_setting(s, kLmsSettings, "baselines.lms_step"), false, "baselines.lms_step");
      },
      [](const CancellerSettings& s, const ChainShape& shape) -> std::unique_ptr<Canceller> {
        return std::make_unique<AdaptiveFir>(number_setting(s, kLmsSettings, "baselines.lms_step"), false, shape);
      },
      fir_cost,
      "LMS", true, true};
  return type;
}

const CancellerType& nlms_type() {
  static const CancellerType type{
      "nlms", kNlmsColumns, kNlmsSettings, "baselines.nlms",
      [](const CancellerSettings& s, const ChainShape&) {
        check_step(number_setting(s, kNlmsSettings, "baselines.nlms_step"), true, "baselines.nlms_step");
      },
      [](const CancellerSettings& s, const ChainShape& shape) -> std::unique_ptr<Canceller> {
        return std::make_unique<AdaptiveFir>(number_setting(s, kNlmsSettings, "baselines.nlms_step"), true, shape);
      },
      fir_cost,
      "NLMS", true, false};  // not reported: LMS's twin: the report compares LMS
  return type;
}

}  // namespace dnfkit::dnf
