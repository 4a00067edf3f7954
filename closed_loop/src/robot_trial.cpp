#include "dnfkit/closed_loop/robot_trial.hpp"

#include <cmath>

namespace dnfkit::closed_loop {

double line_follower_modulation(const LineWorld& world, double error, double previous_error, bool published_cue) {
  const double largest = world.config().reflex_gain * (1.0 / (1.0 + std::exp(-1.0)) - 0.5);
  const double e = error / largest, de = (error - previous_error) / largest;
  double cue = std::atan(world.lookahead_offset() / world.lookahead_distance());
  if (published_cue && world.config().rows.size() >= 2) {
    const auto a = world.darkest_sensor(0), b = world.darkest_sensor(1);
    cue = a && b ? std::abs(static_cast<double>(*a) - static_cast<double>(*b)) + 1.0 : 0.0;
  }
  return pam_modulation(e, de, cue);
}

// Measured (docs/design/closed-loop.md, "Default learning rates"): on a grid of rates
// e^-8 .. e^-0.5 in half steps, 10 seeds with and without motor noise,
// each rate is half a step of e below the lowest at which any trial failed
// (never succeeded, got lost, or diverged after an early success). ICO has
// no such margin anywhere; its rate is the best found.
double default_learning_rate(Learner learner) {
  switch (learner) {
    case Learner::none: return 0.0;
    case Learner::cldl: return std::exp(-1.0);
    case Learner::sar: return std::exp(-2.0);
    case Learner::pam: return std::exp(-6.5);
    case Learner::fcl: return std::exp(-5.5);
    case Learner::echo: return std::exp(-3.5);
    case Learner::ico: return std::exp(-5.0);
  }
  return 0.0;
}

ControllerConfig controller_for(const LineWorld& world, ControllerConfig controller) {
  controller.predictors = world.predictor_count();
  return controller;
}

TrialResult run_trial(const TrialConfig& config, const TrialLog& log) {
  LineWorld world(config.world);
  const bool learning = config.controller.learner != Learner::none;
  std::optional<ClosedLoopController> controller;
  if (learning) controller.emplace(controller_for(world, config.controller));
  std::vector<double> predictors(world.predictor_count());
  SuccessDetector success;
  TrialResult r;
  double previous_error = 0.0;
  TrialStep row;
  for (std::size_t k = 1; k <= config.steps; ++k) {
    const double e = world.reflex_error();
    double predictive = 0.0;
    if (controller) {
      world.predictors(predictors);
      const double modulation = config.controller.learner == Learner::pam
                                    ? line_follower_modulation(world, e, previous_error, config.published_pam_cue)
                                    : 1.0;
      predictive = config.predictive_gain * controller->step(predictors, e, modulation);
    }
    previous_error = e;
    const double action = e + predictive;
    world.step(config.world.base_speed + action, config.world.base_speed - action);
    r.error_integral += std::abs(e);
    if (k + config.final_steps > config.steps) r.final_error_integral += std::abs(e);
    r.max_error = std::max(r.max_error, std::abs(e));
    r.steps = k;
    (void)success.update(e);
    if (log) {
      row.step = k;
      row.error = e;
      row.action = action;
      row.reflex = e;
      row.predictive = predictive;
      row.pose = world.pose();
      if (controller) row.distances = controller->weight_distances();
      log(row);
    }
    if (world.distance_to_path() > config.lost_distance) {
      r.lost = true;
      break;
    }
    if (config.stop_at_success && success.success_step()) break;
  }
  r.success_step = success.success_step();
  r.laps = world.laps();
  return r;
}

}  // namespace dnfkit::closed_loop
