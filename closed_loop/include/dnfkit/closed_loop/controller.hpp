#pragma once
// A closed-loop controller: a fixed reflex reacts to an error E late; this
// block, fed by early predictive signals, learns from E every step until
// the disturbance never reaches the reflex. Per step:
//   action = step(predictors, reflex_error)
// Each predictor goes through a filter bank; the filtered signals go to a
// PredictiveLearner, which returns the action (the predictive part: the
// caller adds its reflex) and learns from E. Two kinds:
// - NetworkLearner: a feed-forward net; after the forward pass the chosen
//   rule learns from E; the output neurons, weighted, make the action.
// - IcoLearner: the single-layer differential-Hebbian learner on the same
//   filtered inputs; its reflex pathway u0 is E through the bank's slowest
//   resonator, so that a predictor that leads the reflex leads u0 too (with
//   u0 = E unfiltered, the smeared predictors lag it and the rule learns
//   the wrong sign).

#include <cstddef>
#include <iosfwd>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "dnfkit/closed_loop/learning_rules.hpp"
#include "dnfkit/dnf/network.hpp"
#include "dnfkit/dsp/biquad.hpp"
#include "dnfkit/dsp/filter_bank.hpp"

namespace dnfkit::dnf {
class TextReader;
class TextWriter;
}  // namespace dnfkit::dnf

namespace dnfkit::closed_loop {

using dnf::Activation;
using dnf::NetworkConfig;

enum class Learner { none, cldl, sar, pam, fcl, echo, ico };
Learner parse_learner(const std::string& name);
std::string to_string(Learner learner);

struct ControllerConfig {
  std::size_t predictors = 48;
  dsp::FilterBankConfig filter_bank;
  std::vector<std::size_t> hidden{11, 11};  ///< hidden layer sizes (may be empty)
  std::size_t outputs = 3;
  Activation activation = Activation::shifted_logistic;  ///< every layer
  Learner learner = Learner::cldl;
  RuleConfig rule;  ///< eta and the rule variants; rule.rule follows `learner`
  /// Weighting of the output neurons into one action; empty = 1 each.
  std::vector<double> output_weights;
  double input_gain = 1.0;  ///< multiplies the filtered predictors
  std::uint64_t seed = 1;
  void validate() const;
  [[nodiscard]] std::size_t inputs() const noexcept { return predictors * filter_bank.filters; }
};

using dnf::TextReader;
using dnf::TextWriter;

/// What learns behind the filter banks: from the filtered predictors to the
/// predictive action, learning from E. The controller calls it through
/// step() whatever the kind.
class PredictiveLearner {
 public:
  virtual ~PredictiveLearner() = default;
  /// inputs: the filtered predictors (ControllerConfig::inputs() values);
  /// error_valid: false when E or the modulation is not finite, and then the
  /// step must not learn. Returns the action. Allocates nothing.
  virtual double step(std::span<const double> inputs, double reflex_error, double modulation, bool error_valid) = 0;
  /// Per-layer distance of the weights from their initial values.
  [[nodiscard]] virtual std::vector<double> weight_distances() const = 0;
  /// The net of a network learner; null for a learner without one.
  [[nodiscard]] virtual const Network* network() const noexcept { return nullptr; }
  /// Its state in the controller file; load reads it into a learner made
  /// from the same configuration.
  virtual void save(TextWriter& out) const = 0;
  virtual void load(TextReader& in) = 0;
  [[nodiscard]] virtual std::unique_ptr<PredictiveLearner> clone() const = 0;

 protected:
  PredictiveLearner() = default;
  PredictiveLearner(const PredictiveLearner&) = default;
  PredictiveLearner& operator=(const PredictiveLearner&) = default;
};

/// Learner none (the untrained net), cldl, sar, pam, fcl or echo. FCL's net
/// starts from the absolute values of the seed's weights: its learned
/// action takes the sign of the net's forward gain, which must be positive.
class NetworkLearner final : public PredictiveLearner {
 public:
  explicit NetworkLearner(const ControllerConfig& config);
  double step(std::span<const double> inputs, double reflex_error, double modulation, bool error_valid) override;
  [[nodiscard]] std::vector<double> weight_distances() const override;
  [[nodiscard]] const Network* network() const noexcept override { return &net_; }
  void save(TextWriter& out) const override;
  void load(TextReader& in) override;
  [[nodiscard]] std::unique_ptr<PredictiveLearner> clone() const override;

 private:
  Network net_;
  RuleConfig rule_;
  std::vector<double> output_weights_;
  bool learning_;
};

/// ICO: action = sum_i w_i u_i; w_i += eta (c_t + c_{t-1}) / 2 with
/// c = (u0_t - u0_{t-1}) u_i, the weights starting at 0.
class IcoLearner final : public PredictiveLearner {
 public:
  explicit IcoLearner(const ControllerConfig& config);
  double step(std::span<const double> inputs, double reflex_error, double modulation, bool error_valid) override;
  /// One layer.
  [[nodiscard]] std::vector<double> weight_distances() const override;
  void save(TextWriter& out) const override;
  void load(TextReader& in) override;
  [[nodiscard]] std::unique_ptr<PredictiveLearner> clone() const override;

 private:
  double eta_;
  std::vector<double> weights_, initial_, last_correlation_;
  dsp::BiquadCascade<double> reflex_;  ///< the reflex pathway u0
  double last_u0_ = 0.0;
};

class ClosedLoopController {
 public:
  explicit ClosedLoopController(const ControllerConfig& config);
  ClosedLoopController(const ClosedLoopController& other);
  ClosedLoopController& operator=(const ClosedLoopController& other);
  ClosedLoopController(ClosedLoopController&&) noexcept = default;
  ClosedLoopController& operator=(ClosedLoopController&&) noexcept = default;

  /// predictors: config.predictors values; reflex_error: E now; modulation:
  /// PaM's global factor (see pam_modulation). Returns the predictive
  /// action. Allocates nothing.
  double step(std::span<const double> predictors, double reflex_error, double modulation = 1.0);

  /// Per-layer distance of the weights from their initial values (ICO: one layer).
  [[nodiscard]] std::vector<double> weight_distances() const { return learner_->weight_distances(); }
  /// The net of the network learners; null for ICO, which has none.
  [[nodiscard]] const Network* network() const noexcept { return learner_->network(); }
  [[nodiscard]] const PredictiveLearner& learner() const noexcept { return *learner_; }
  [[nodiscard]] const ControllerConfig& config() const noexcept { return config_; }
  [[nodiscard]] std::size_t steps() const noexcept { return steps_; }

  /// Text: the configuration, the filter memories and the learner's state,
  /// so that a loaded controller continues exactly where the saved one
  /// stopped (format in dnf/README.md).
  void save(std::ostream& out) const;
  static ClosedLoopController load(std::istream& in);

 private:
  ControllerConfig config_;
  std::vector<dsp::FilterBank> banks_;
  std::vector<double> inputs_, filtered_;
  std::unique_ptr<PredictiveLearner> learner_;
  std::size_t steps_ = 0;
};

/// The thesis' success condition: |E| below `fraction` of its running
/// maximum for `hold` consecutive steps, counted only after `after` steps.
class SuccessDetector {
 public:
  explicit SuccessDetector(double fraction = 0.01, std::size_t hold = 100, std::size_t after = 100);
  /// Feeds one step's error; true from the step at which the condition holds.
  bool update(double error);
  /// The (1-based) step at which the condition was first met.
  [[nodiscard]] std::optional<std::size_t> success_step() const noexcept { return success_; }

 private:
  double fraction_;
  std::size_t hold_, after_, step_ = 0, run_ = 0;
  double max_ = 0.0;
  std::optional<std::size_t> success_;
};

}  // namespace dnfkit::closed_loop
