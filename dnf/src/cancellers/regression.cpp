// Multi-reference least-squares regression, the streaming form of what MNE
// users know as EOGRegression / regress_artifact: the signal is regressed on
// its K references at the same instant (no taps), and the fitted part is
// subtracted. The fit is exponentially weighted over `regression_seconds`
// (the covariances of references and signal, through the chain's pre-filter
// and delay), and each instant is cleaned with the coefficients fitted on
// the instants before it, so the output never sees its own sample. Before
// the chain's warm-up ends nothing is subtracted.

#include <cmath>
#include <stdexcept>
#include <string>
#include <vector>

#include "dnfkit/dnf/canceller.hpp"
#include "dnfkit/dsp/format.hpp"

namespace dnfkit::dnf {
namespace {

class Regression final : public Canceller {
 public:
  Regression(double seconds, const ChainShape& shape)
      : alpha_(1.0 / (seconds * shape.fs)), warmup_(shape.warmup), k_(shape.references),
        cov_(k_ * k_, 0.0), cross_(k_, 0.0), beta_(k_, 0.0), work_(k_ * k_), x_(k_) {}

  void process(const Instant& in, std::span<double> out) override {
    const auto& x = in.delayed_references;
    bool finite = std::isfinite(in.delayed);
    for (const double v : x) finite = finite && std::isfinite(v);
    if (!finite) {
      // Start the fit again rather than carry a NaN in it forever.
      std::fill(cov_.begin(), cov_.end(), 0.0);
      std::fill(cross_.begin(), cross_.end(), 0.0);
      std::fill(beta_.begin(), beta_.end(), 0.0);
      samples_ = 0;
      out[0] = in.delayed;
      return;
    }
    double fitted = 0.0;
    for (std::size_t i = 0; i < k_; ++i) fitted += beta_[i] * x[i];
    out[0] = samples_ > warmup_ ? in.delayed - fitted : in.delayed;
    ++samples_;
    if (!in.learn) return;
    for (std::size_t i = 0; i < k_; ++i) {
      cross_[i] += alpha_ * (x[i] * in.delayed - cross_[i]);
      for (std::size_t j = 0; j < k_; ++j) cov_[i * k_ + j] += alpha_ * (x[i] * x[j] - cov_[i * k_ + j]);
    }
    solve();
  }

  [[nodiscard]] CancellerState state() const override { return {{"covariance", cov_}, {"cross", cross_}}; }

  void restore(const CancellerState& state) override {
    if (state.size() != 2 || state[0].second.size() != k_ * k_ || state[1].second.size() != k_) {
      throw std::invalid_argument("the saved regression does not fit " + std::to_string(k_) + " references");
    }
    cov_ = state[0].second;
    cross_ = state[1].second;
    solve();
  }

  void archive(dsp::StateArchive& a) override {
    a.value(samples_);
    for (auto* v : {&cov_, &cross_, &beta_}) a.values(std::span<double>(*v));
  }

 private:
  // beta = (C + ridge I)^-1 c by Cholesky; the ridge (1e-9 of the mean
  // variance) keeps references that are nearly collinear or silent solvable.
  void solve() {
    double trace = 0.0;
    for (std::size_t i = 0; i < k_; ++i) trace += cov_[i * k_ + i];
    const double ridge = 1e-9 * trace / static_cast<double>(k_);
    if (!(trace > 0.0)) return;
    work_ = cov_;
    for (std::size_t i = 0; i < k_; ++i) work_[i * k_ + i] += ridge;
    for (std::size_t j = 0; j < k_; ++j) {
      double d = work_[j * k_ + j];
      for (std::size_t m = 0; m < j; ++m) d -= work_[j * k_ + m] * work_[j * k_ + m];
      if (!(d > 0.0)) return;  // not positive definite yet: keep the last coefficients
      d = std::sqrt(d);
      work_[j * k_ + j] = d;
      for (std::size_t i = j + 1; i < k_; ++i) {
        double s = work_[i * k_ + j];
        for (std::size_t m = 0; m < j; ++m) s -= work_[i * k_ + m] * work_[j * k_ + m];
        work_[i * k_ + j] = s / d;
      }
    }
    for (std::size_t i = 0; i < k_; ++i) {  // L y = c
      double s = cross_[i];
      for (std::size_t m = 0; m < i; ++m) s -= work_[i * k_ + m] * x_[m];
      x_[i] = s / work_[i * k_ + i];
    }
    for (std::size_t i = k_; i-- > 0;) {  // L^T beta = y
      double s = x_[i];
      for (std::size_t m = i + 1; m < k_; ++m) s -= work_[m * k_ + i] * beta_[m];
      beta_[i] = s / work_[i * k_ + i];
    }
  }

  double alpha_;
  std::size_t warmup_, k_, samples_ = 0;
  std::vector<double> cov_, cross_, beta_, work_, x_;
};

constexpr std::string_view kColumns[] = {"regression"};
const SettingSpec kSettings[] = {
    {"baselines", "regression", SettingType::boolean, 0,
     "compute the least-squares regression on the references (MNE's regress_artifact, online)", false},
    {"baselines", "regression_seconds", SettingType::number, 0, "memory of the regression's fit (default 10 s)", 10.0},
};

}  // namespace

const CancellerType& regression_type() {
  static const CancellerType type{
      "regression", kColumns, kSettings, "baselines.regression",
      [](const CancellerSettings& s, const ChainShape& shape) {
        const double seconds = number_setting(s, kSettings, "baselines.regression_seconds");
        if (!std::isfinite(seconds) || !(seconds * shape.fs >= 1.0)) {
          throw std::invalid_argument("baselines.regression_seconds " + dsp::format_number(seconds) +
                                      " must be at least one sample");
        }
      },
      [](const CancellerSettings& s, const ChainShape& shape) -> std::unique_ptr<Canceller> {
        return std::make_unique<Regression>(number_setting(s, kSettings, "baselines.regression_seconds"), shape);
      },
      [](const ChainShape& s) { return static_cast<double>(s.references * s.references * s.references); },
      "regression", true, false};  // not reported: a fit of the FIR family LMS already shows
  return type;
}

}  // namespace dnfkit::dnf
