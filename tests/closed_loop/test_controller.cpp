#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <sstream>
#include <string>
#include <vector>

#include "dnfkit/closed_loop/controller.hpp"
#include "dnfkit/dsp/filter_bank.hpp"

using namespace dnfkit;

TEST(FilterBank, ResonatorsHaveUnityDcGainAndLaterPeaksForLongerPeriods) {
  dsp::FilterBank bank({.filters = 5, .longest_period = 10, .shortest_period = 3});
  std::vector<double> out(5);
  // Step response: settles at 1 (unity DC gain).
  for (int i = 0; i < 400; ++i) bank.filter(1.0, out);
  for (const double v : out) EXPECT_NEAR(v, 1.0, 1e-9);
  // Impulse response: the slower the resonator, the later its centre of
  // mass (its mean delay); q = 0.51 is close to critical damping, so the
  // short ones peak at once and only the mean delay orders them strictly.
  bank.reset();
  std::vector<double> mass(5, 0.0), moment(5, 0.0);
  for (int i = 0; i < 200; ++i) {
    bank.filter(i == 0 ? 1.0 : 0.0, out);
    for (std::size_t k = 0; k < 5; ++k) {
      mass[k] += out[k];
      moment[k] += i * out[k];
    }
  }
  for (std::size_t k = 0; k < 5; ++k) EXPECT_NEAR(mass[k], 1.0, 1e-9);  // unity DC gain again
  for (std::size_t k = 1; k < 5; ++k) EXPECT_LT(moment[k] / mass[k], moment[k - 1] / mass[k - 1]) << "filter " << k;
  EXPECT_GT(moment[0] / mass[0], 1.0);  // period 10: more than a step late
  EXPECT_EQ(bank.config().periods().front(), 10.0);
  EXPECT_EQ(bank.config().periods().back(), 3.0);
  EXPECT_THROW(dsp::FilterBank({.q = 0.5}), std::invalid_argument);
  EXPECT_THROW(dsp::FilterBank({.longest_period = 2, .shortest_period = 3}), std::invalid_argument);
}

TEST(FilterBank, DelaysAndMemoryResumeExactly) {
  dsp::FilterBank delays({.type = dsp::FilterBankType::delay, .filters = 3, .longest_period = 6, .shortest_period = 2});
  std::vector<double> out(3);
  for (int i = 1; i <= 10; ++i) delays.filter(i, out);
  EXPECT_EQ(out[0], 4.0);  // x[n - 6]
  EXPECT_EQ(out[1], 6.0);  // x[n - 4]
  EXPECT_EQ(out[2], 8.0);  // x[n - 2]
  for (const auto type : {dsp::FilterBankType::resonator, dsp::FilterBankType::delay}) {
    dsp::FilterBank a({.type = type}), b({.type = type});
    std::vector<double> oa(5), ob(5);
    for (int i = 0; i < 37; ++i) a.filter(std::sin(0.3 * i), oa);
    b.set_memory(a.memory());
    for (int i = 37; i < 60; ++i) {
      a.filter(std::sin(0.3 * i), oa);
      b.filter(std::sin(0.3 * i), ob);
      EXPECT_EQ(oa, ob);
    }
  }
}

TEST(SuccessDetector, ErrorBelowOnePercentOfItsMaximumForAHundredSteps) {
  closed_loop::SuccessDetector d;
  for (int i = 1; i <= 150; ++i) EXPECT_FALSE(d.update(i % 7 == 0 ? 10.0 : 1.0));
  for (int i = 151; i <= 249; ++i) EXPECT_FALSE(d.update(0.05)) << i;
  EXPECT_TRUE(d.update(-0.05));
  EXPECT_EQ(d.success_step(), 250u);
  // The first 100 steps do not count, and a single large error restarts the count.
  closed_loop::SuccessDetector early;
  early.update(5.0);
  for (int i = 2; i <= 150; ++i) early.update(0.0);
  early.update(5.0);
  for (int i = 152; i <= 251; ++i) early.update(0.0);
  EXPECT_EQ(early.success_step(), 251u);
}

namespace {

closed_loop::ControllerConfig small(closed_loop::Learner learner) {
  return {.predictors = 6, .hidden = {5, 4}, .outputs = 2, .learner = learner, .rule = {.eta = 0.05}, .seed = 3};
}

std::vector<double> predictors_at(int step) {
  std::vector<double> p(6);
  for (std::size_t i = 0; i < p.size(); ++i) p[i] = 0.2 * std::sin(0.05 * step + static_cast<double>(i));
  return p;
}

double error_at(int step) { return std::sin(0.05 * step + 1.3) * (step % 50 < 10 ? 3.0 : 0.2); }

}  // namespace

TEST(ClosedLoopController, SaveAndLoadResumeIdentically) {
  for (const auto learner : {closed_loop::Learner::none, closed_loop::Learner::cldl, closed_loop::Learner::sar, closed_loop::Learner::pam,
                             closed_loop::Learner::fcl, closed_loop::Learner::echo, closed_loop::Learner::ico}) {
    SCOPED_TRACE(closed_loop::to_string(learner));
    closed_loop::ClosedLoopController a(small(learner));
    for (int k = 0; k < 300; ++k) (void)a.step(predictors_at(k), error_at(k), 1.5);
    std::stringstream file;
    a.save(file);
    auto b = closed_loop::ClosedLoopController::load(file);
    EXPECT_EQ(b.steps(), a.steps());
    for (int k = 300; k < 500; ++k) {
      const double x = a.step(predictors_at(k), error_at(k), 1.5), y = b.step(predictors_at(k), error_at(k), 1.5);
      ASSERT_EQ(x, y) << "step " << k;
    }
    EXPECT_EQ(a.weight_distances(), b.weight_distances());
    if (learner == closed_loop::Learner::none) {
      for (const double d : a.weight_distances()) EXPECT_EQ(d, 0.0);
    } else {
      EXPECT_GT(a.weight_distances().front(), 0.0);
    }
  }
}

// FCL's error travels the activities' path through the same weights, so
// each output learns to answer the predictors with the sign of its forward
// gain from the first layer; the controller makes every gain positive by
// starting FCL from the absolute values of the weights the seed draws.
// Then the learned action has the error's sign on every seed: a predictor
// pulse that precedes a positive error raises the action.
TEST(ClosedLoopController, FclLearnsAnActionWithTheErrorsSign) {
  for (const std::uint64_t seed : {1u, 2u, 3u, 4u, 5u, 6u, 7u, 8u}) {
    SCOPED_TRACE("seed " + std::to_string(seed));
    auto config = small(closed_loop::Learner::fcl);
    config.seed = seed;
    config.rule.eta = 0.01;
    closed_loop::ClosedLoopController fcl(config);
    auto other = config;
    other.learner = closed_loop::Learner::cldl;
    const closed_loop::ClosedLoopController cldl(other);
    for (std::size_t l = 0; l < fcl.network()->size(); ++l) {
      const auto& w = fcl.network()->layer(l);
      EXPECT_EQ(w.weights, cldl.network()->layer(l).weights.cwiseAbs()) << "layer " << l;
      EXPECT_EQ(w.initial_weights, w.weights) << "layer " << l;
    }
    // Periods of 60 steps: predictor 0 is 1 for steps 0-4, the error 1 for
    // steps 8-12 (the disturbance the predictor announces), else 0.
    const auto period = [&](bool learn) {
      double action = 0.0;
      for (int t = 0; t < 60; ++t) {
        std::vector<double> p(6, 0.0);
        p[0] = t < 5 ? 1.0 : 0.0;
        action += fcl.step(p, learn && t >= 8 && t < 13 ? 1.0 : 0.0);
      }
      return action;
    };
    const double before = period(false);
    for (int k = 0; k < 20; ++k) (void)period(true);
    EXPECT_GT(period(false), before + 0.01);
  }
}

TEST(ClosedLoopController, NonFiniteErrorDoesNotLearnOrPoison) {
  closed_loop::ClosedLoopController c(small(closed_loop::Learner::cldl));
  for (int k = 0; k < 50; ++k) (void)c.step(predictors_at(k), error_at(k));
  const auto before = c.weight_distances();
  (void)c.step(predictors_at(50), std::nan(""));
  EXPECT_EQ(c.weight_distances(), before);
  auto p = predictors_at(51);
  p[2] = INFINITY;
  EXPECT_TRUE(std::isfinite(c.step(p, 0.5)));
  ASSERT_NE(c.network(), nullptr);
  EXPECT_TRUE(c.network()->finite());
  EXPECT_THROW((void)c.step(std::vector<double>(3), 0.1), std::invalid_argument);
  EXPECT_THROW(closed_loop::ClosedLoopController({.predictors = 6, .outputs = 2, .output_weights = {1, 2, 3}}), std::invalid_argument);
  EXPECT_THROW((void)closed_loop::parse_learner("hebbian"), std::invalid_argument);
}

// ICO by hand: one predictor, one resonator. u = resonator(x), u0 =
// resonator(E) (the reflex pathway, the slowest filter), w += eta (c_t +
// c_{t-1}) / 2 with c = (u0_t - u0_{t-1}) u_t; the action is w u before the update.
TEST(ClosedLoopController, IcoFollowsTheDifferentialHebbianRule) {
  const double eta = 0.3;
  closed_loop::ClosedLoopController ico({.predictors = 1, .filter_bank = {.filters = 1, .longest_period = 5, .shortest_period = 5},
                                 .learner = closed_loop::Learner::ico, .rule = {.eta = eta}});
  dsp::BiquadCascade<double> fx(std::vector{dsp::resonator_section(5, 0.51)}), fe(std::vector{dsp::resonator_section(5, 0.51)});
  double w = 0, last_c = 0, last_u0 = 0;
  for (int k = 0; k < 40; ++k) {
    const double x = k >= 3 && k < 8 ? 1.0 : 0.0;   // the predictor comes first ...
    const double e = k >= 6 && k < 11 ? 2.0 : 0.0;  // ... the reflex later
    const double u = fx.filter(x), u0 = fe.filter(e);
    const double expected_action = w * u;
    const double c = (u0 - last_u0) * u;
    w += eta * 0.5 * (c + last_c);
    last_c = c;
    last_u0 = u0;
    EXPECT_NEAR(ico.step(std::vector{x}, e), expected_action, 1e-15) << k;
  }
  EXPECT_NEAR(ico.weight_distances().front(), std::abs(w), 1e-15);
  EXPECT_GT(w, 0.0);  // a predictor that leads the reflex gains a positive weight
}

namespace {

// A saved controller whose value after `key` (the next token) is `value`.
std::string with_value(const std::string& saved, const std::string& key, const std::string& value) {
  const auto at = saved.find("\n" + key + " ");
  if (at == std::string::npos) {
    ADD_FAILURE() << "no '" << key << "' in the saved text";
    return saved;
  }
  const auto start = at + key.size() + 2, end = saved.find_first_of(" \n", start);
  return saved.substr(0, start) + value + saved.substr(end);
}

std::string load_error(const std::string& text) {
  std::istringstream in(text);
  try {
    (void)closed_loop::ClosedLoopController::load(in);
  } catch (const std::runtime_error& e) {
    return e.what();
  }
  return "";
}

}  // namespace

// A corrupted activation used to become an out-of-range enum value (and a
// net that computes nothing defined); now it, and every other bad value,
// is an error that names the key and what was found.
TEST(ClosedLoopController, CorruptedFileIsAClearError) {
  closed_loop::ClosedLoopController c(small(closed_loop::Learner::cldl));
  for (int k = 0; k < 20; ++k) (void)c.step(predictors_at(k), error_at(k));
  std::stringstream file;
  c.save(file);
  const std::string saved = file.str();
  EXPECT_EQ(load_error(saved), "");
  const std::string activation = load_error(with_value(saved, "activation", "7"));
  EXPECT_NE(activation.find("controller file: expected an activation"), std::string::npos) << activation;
  EXPECT_NE(activation.find("found '7'"), std::string::npos) << activation;
  EXPECT_EQ(load_error(with_value(saved, "rule", "fast")), "controller file: expected eta (a number), found 'fast'");
  EXPECT_EQ(load_error(with_value(saved, "learner", "hebb")),
            "controller file: expected a learner (none, cldl, sar, pam, fcl, echo or ico), found 'hebb'");
  EXPECT_EQ(load_error(with_value(saved, "filter_bank", "comb")),
            "controller file: expected a filter bank type (resonator or delay), found 'comb'");
  EXPECT_EQ(load_error(with_value(saved, "predictors", "-6")),
            "controller file: expected predictors (an integer), found '-6'");
  EXPECT_EQ(load_error(saved.substr(0, saved.find("\nsteps"))),
            "controller file: expected 'steps', found the end of the file");
}

// ICO is a learner of its own behind the same step(): no network, one
// layer of weights; copies of either kind continue identically.
TEST(ClosedLoopController, IcoIsItsOwnLearner) {
  closed_loop::ClosedLoopController ico(small(closed_loop::Learner::ico)), cldl(small(closed_loop::Learner::cldl));
  EXPECT_NE(dynamic_cast<const closed_loop::IcoLearner*>(&ico.learner()), nullptr);
  EXPECT_EQ(ico.network(), nullptr);
  EXPECT_NE(dynamic_cast<const closed_loop::NetworkLearner*>(&cldl.learner()), nullptr);
  ASSERT_NE(cldl.network(), nullptr);
  EXPECT_EQ(cldl.network()->size(), 3u);
  for (auto* c : {&ico, &cldl}) {
    for (int k = 0; k < 100; ++k) (void)c->step(predictors_at(k), error_at(k));
    auto copy = *c;
    for (int k = 100; k < 200; ++k) ASSERT_EQ(copy.step(predictors_at(k), error_at(k)), c->step(predictors_at(k), error_at(k)));
  }
  EXPECT_EQ(ico.weight_distances().size(), 1u);
  EXPECT_EQ(cldl.weight_distances().size(), 3u);
}
