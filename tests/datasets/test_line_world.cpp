#include <gtest/gtest.h>

#include <cmath>

#include "dnfkit/datasets/line_world.hpp"
#include "dnfkit/closed_loop/robot_trial.hpp"

using namespace dnfkit;
using namespace dnfkit::datasets;
using namespace dnfkit::closed_loop;

TEST(LineWorld, SensorsReadHalfOnBlackAndSigmoidOneOnWhite) {
  LineWorld w({});
  EXPECT_NEAR(w.read(0, 0), 0.5, 0.01);                      // on the centre line
  EXPECT_NEAR(w.read(0, 15), 1 / (1 + std::exp(-1.0)), 1e-6);  // between the arcs
  EXPECT_NEAR(w.path_length(), 750, 30);
  EXPECT_EQ(w.predictor_count(), 3u * 24u);
  EXPECT_EQ(LineWorld({.predictors = PredictorMode::raw}).predictor_count(), 3u * 48u);
  EXPECT_THROW(LineWorld({.sensors_per_row = 7}), std::invalid_argument);
  EXPECT_THROW((void)parse_track("square"), std::invalid_argument);
}

// The notes: with the reflex alone the robot follows the loop with max |E|
// about 11.6 and a lap of about 750 steps (our loop: 750 cm at 0.9 cm per
// step, so about 850).
TEST(LineWorld, ReflexAloneFollowsAFullLap) {
  for (const auto track : {Track::c_loop, Track::figure_eight, Track::circle}) {
    LineWorld w({.track = track});
    double worst = 0, max_error = 0;
    std::size_t steps = 0;
    while (w.laps() < 1.0 && steps < 5000) {
      const double e = w.reflex_error();
      max_error = std::max(max_error, std::abs(e));
      w.step(30 + e, 30 - e);
      worst = std::max(worst, w.distance_to_path());
      ++steps;
    }
    EXPECT_GE(w.laps(), 1.0) << static_cast<int>(track);
    // The ground sensors are 5 cm to each side: the path stays between them.
    EXPECT_LT(worst, 6.0) << static_cast<int>(track);
    EXPECT_LT(max_error, 11.6);
    if (track == Track::c_loop) {
      EXPECT_GT(steps, 700u);
      EXPECT_LT(steps, 1000u);
      EXPECT_GT(max_error, 8.0);
    }
  }
}

TEST(LineWorld, DeterministicForASeed) {
  TrialConfig c;
  c.world.motor_noise = 0.05;
  c.controller.learner = closed_loop::Learner::cldl;
  c.controller.rule.eta = 0.05;
  c.steps = 600;
  const auto run = [&](std::uint64_t seed) {
    c.world.seed = c.controller.seed = seed;
    std::vector<double> xs;
    const auto r = run_trial(c, [&](const TrialStep& s) { xs.push_back(s.pose.x); });
    return std::pair{xs, r.error_integral};
  };
  EXPECT_EQ(run(4), run(4));
  EXPECT_NE(run(4).first, run(5).first);
}

// Every learner reaches the thesis' success condition in the default world
// (no motor noise) for seeds 1-3, within the stated number of steps. The
// limits are about 1.3x what this world needs today (a regression guard);
// the rates are those at which each rule works here (see the experiments
// in the README).
TEST(LineWorld, EveryLearnerSucceedsInTheDefaultWorld) {
  struct Case {
    closed_loop::Learner learner;
    double eta;
    std::size_t within;
  };
  const Case cases[] = {{closed_loop::Learner::cldl, std::exp(-1.0), 400}, {closed_loop::Learner::sar, std::exp(-5.0), 1000},
                        {closed_loop::Learner::pam, std::exp(-5.0), 400},  {closed_loop::Learner::fcl, std::exp(-5.5), 900},
                        {closed_loop::Learner::echo, std::exp(-5.0), 1000}, {closed_loop::Learner::ico, std::exp(-5.0), 3000}};
  for (const auto& k : cases) {
    for (const std::uint64_t seed : {1u, 2u, 3u}) {
      TrialConfig c;
      c.controller.learner = k.learner;
      c.controller.rule.eta = k.eta;
      c.controller.seed = seed;
      c.steps = k.within;
      c.stop_at_success = true;
      const auto r = run_trial(c);
      EXPECT_TRUE(r.success_step.has_value()) << closed_loop::to_string(k.learner) << " seed " << seed;
      EXPECT_FALSE(r.lost);
    }
  }
  // The reflex alone never meets it: the error returns on every bend.
  TrialConfig reflex;
  reflex.controller.learner = closed_loop::Learner::none;
  reflex.steps = 3000;
  const auto r = run_trial(reflex);
  EXPECT_FALSE(r.success_step.has_value());
  EXPECT_GT(r.error_integral, 3000.0);
}
