#pragma once
// One trial of the line follower: the reflex E = (L - R) * gain steers,
// a closed-loop controller fed by the look-ahead predictors adds its
// learned action, and learns from E every step:
//   wheel speeds = base +- (E + k * predictive action).
//
// An experiment runner, so not in datasets/ (which simulates and loads
// data and uses no dnf).

#include <cstddef>
#include <functional>
#include <optional>
#include <vector>

#include "dnfkit/datasets/line_world.hpp"
#include "dnfkit/closed_loop/controller.hpp"

namespace dnfkit::closed_loop {

using datasets::LineWorld;
using datasets::LineWorldConfig;
using datasets::Pose;

struct TrialConfig {
  LineWorldConfig world;
  /// predictors is taken from the world; learner none = reflex only.
  ControllerConfig controller;
  std::size_t steps = 5000;
  double predictive_gain = 10.0;  ///< k
  double lost_distance = 20.0;    ///< cm from the path: the trial ends, lost
  std::size_t final_steps = 1000; ///< the window of final_error_integral
  bool stop_at_success = false;
  /// PaM's cue as the published code: |difference of the darkest sensors'
  /// indices in the first two rows| + 1, instead of |atan(h / d)|.
  bool published_pam_cue = false;
};

struct TrialStep {
  std::size_t step = 0;
  double error = 0, action = 0, reflex = 0, predictive = 0;
  Pose pose;
  std::vector<double> distances;  ///< per-layer weight distance (empty for reflex only)
};

struct TrialResult {
  std::optional<std::size_t> success_step;
  double error_integral = 0;  ///< sum over steps of |E|
  double final_error_integral = 0;  ///< the same over the last `final_steps` steps (what learning left)
  double max_error = 0;
  double laps = 0;
  std::size_t steps = 0;
  bool lost = false;
};

/// PaM's modulating factor for the line follower: |exp(e de) atan(h / d)|,
/// with e and de the error and its change per step in units of the
/// largest possible reflex error (so that the exponent stays within +-2,
/// whatever the reflex gain), h and d from the look-ahead row.
double line_follower_modulation(const LineWorld& world, double error, double previous_error, bool published_cue = false);

using TrialLog = std::function<void(const TrialStep&)>;
/// With a log, distances are filled every step (costs a pass over the weights).
TrialResult run_trial(const TrialConfig& config, const TrialLog& log = {});

/// The learning rate at which `learner` meets the success condition in the
/// default trial (C-loop, hidden layers 11,11, 3 outputs, gain 10), on
/// every seed tried, and keeps the error near zero afterwards, with and
/// without +-5 % motor noise; the measurements are in docs/design/closed-loop.md. The
/// rules differ by orders of magnitude (SaR, PaM and Echo change the weights
/// far more per unit error than CLDL), so one rate cannot serve them all.
/// none: 0 (nothing learns).
double default_learning_rate(Learner learner);

/// The controller configuration for a world: predictors from the world.
ControllerConfig controller_for(const LineWorld& world, ControllerConfig controller);

}  // namespace dnfkit::closed_loop
