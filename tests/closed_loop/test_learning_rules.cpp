#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "dnfkit/closed_loop/learning_rules.hpp"

using namespace dnfkit::dnf;
using namespace dnfkit::closed_loop;

namespace {

Network fixed_net(std::size_t inputs, std::vector<std::vector<std::vector<double>>> weights, Activation a) {
  NetworkConfig c{.inputs = inputs};
  for (const auto& w : weights) c.layers.push_back({w.size(), a});
  Network net(c);
  for (std::size_t l = 0; l < weights.size(); ++l) {
    for (std::size_t j = 0; j < weights[l].size(); ++j) {
      for (std::size_t i = 0; i < weights[l][j].size(); ++i) {
        net.layer(l).weights(static_cast<Eigen::Index>(j), static_cast<Eigen::Index>(i)) = weights[l][j][i];
      }
    }
  }
  return net;
}

// The hand example: inputs (1, 2), W0 = [[0.5, -1], [0.25, 0.5]],
// W1 = [[2, -3], [1, 1]], linear neurons, so h = (-1.5, 1.25); E = 0.5 at
// both outputs, eta = 0.1. Linear neurons keep the numbers exact; f' is
// covered by the finite-difference and reference-value tests.
Network hand_net() { return fixed_net(2, {{{0.5, -1}, {0.25, 0.5}}, {{2, -3}, {1, 1}}}, Activation::linear); }
const std::vector<double> kHandInput{1, 2};

void expect_change(const Network& before, const Network& after, std::size_t l, std::vector<std::vector<double>> change) {
  for (std::size_t j = 0; j < change.size(); ++j) {
    for (std::size_t i = 0; i < change[j].size(); ++i) {
      const auto r = static_cast<Eigen::Index>(j), c = static_cast<Eigen::Index>(i);
      EXPECT_NEAR(after.layer(l).weights(r, c) - before.layer(l).weights(r, c), change[j][i], 1e-12)
          << "layer " << l << " w(" << j << "," << i << ")";
    }
  }
}

Network step(LearningRule rule, double modulation = 1.0, ForwardNormalisation n = ForwardNormalisation::mean_weight) {
  auto net = hand_net();
  (void)net.forward(kHandInput);
  (void)learn(net, {.rule = rule, .eta = 0.1, .fcl_normalisation = n}, 0.5, modulation);
  return net;
}

}  // namespace

// The authors' 3-2-1 check: every neuron's weights are 1, 2, 3, 4 (as many
// as it has inputs). The notes' figures come out with the inputs 4, 3, 2, 1
// scaled by 1/100 (v = 0.2 in the first layer); unscaled, v = 20 saturates
// every neuron at 0.5. Tolerance: the 10 printed digits.
TEST(LearningRules, AuthorsReferenceValues) {
  auto net = fixed_net(4, {{{1, 2, 3, 4}, {1, 2, 3, 4}, {1, 2, 3, 4}}, {{1, 2, 3}, {1, 2, 3}}, {{1, 2}}},
                       Activation::shifted_logistic);
  const std::vector<double> x{0.04, 0.03, 0.02, 0.01};
  (void)net.forward(x);
  EXPECT_NEAR(net.layer(0).output(0), 0.04983399731, 1e-11);
  EXPECT_NEAR(net.layer(1).output(0), 0.07419901436, 1e-11);
  EXPECT_NEAR(net.layer(2).output(0), 0.05542061115, 1e-11);
  // An error of 0.1 injected at v = 0: delta = 0.1 f'(0) = 0.025.
  auto zero = fixed_net(1, {{{0.0}}}, Activation::shifted_logistic);
  (void)zero.forward(std::vector<double>{1.0});
  const Vector e = Vector::Constant(1, 0.1);
  inject_error(zero, 0, e);
  EXPECT_DOUBLE_EQ(zero.layer(0).delta(0), 0.025);
}

TEST(LearningRules, CldlHandExample) {
  const auto before = hand_net();
  const auto after = step(LearningRule::cldl);
  // delta_out = (0.5, 0.5); delta_h = W1^T delta_out = (1.5, -1).
  EXPECT_DOUBLE_EQ(after.layer(1).weights(0, 0) - before.layer(1).weights(0, 0), 0.1 * 0.5 * -1.5);
  expect_change(before, after, 1, {{-0.075, 0.0625}, {-0.075, 0.0625}});
  expect_change(before, after, 0, {{0.15, 0.3}, {-0.1, -0.2}});
}

TEST(LearningRules, PamHandExample) {
  const auto before = hand_net();
  const auto after = step(LearningRule::pam, 2.0);
  // Priming sign(delta): (1, 1) and (1, -1), times F_M = 2.
  expect_change(before, after, 1, {{-0.3, 0.25}, {-0.3, 0.25}});
  expect_change(before, after, 0, {{0.2, 0.4}, {-0.2, -0.4}});
  EXPECT_NEAR(pam_modulation(0.5, -2.0, 0.3), std::exp(-1.0) * 0.3, 1e-15);
}

TEST(LearningRules, FclHandExample) {
  const auto before = hand_net();
  const auto after = step(LearningRule::fcl);
  // delta0 = (E, E) = (0.5, 0.5), injected as it is (the authors'
  // implementation: no weights, no f', no normalisation at layer 0);
  // delta1 = W1 delta0 / mean|w| per row = (-0.5 / 2.5, 1 / 1).
  expect_change(before, after, 0, {{0.05, 0.1}, {0.05, 0.1}});
  const double d10 = -0.2, d11 = 1.0;
  expect_change(before, after, 1, {{0.1 * d10 * -1.5, 0.1 * d10 * 1.25}, {0.1 * d11 * -1.5, 0.1 * d11 * 1.25}});
  // The published variant multiplies by the previous layer's size (2)
  // instead: delta1 = (-1, 2); layer 0 is the same.
  const auto published = step(LearningRule::fcl, 1.0, ForwardNormalisation::previous_layer);
  expect_change(before, published, 0, {{0.05, 0.1}, {0.05, 0.1}});
  expect_change(before, published, 1, {{0.1 * -1.0 * -1.5, 0.1 * -1.0 * 1.25}, {0.1 * 2.0 * -1.5, 0.1 * 2.0 * 1.25}});
  // The building block alone: the first layer's errors as given, then forward.
  auto net = hand_net();
  (void)net.forward(kHandInput);
  propagate_forward(net, Vector::Constant(2, 0.5), 1, ForwardNormalisation::mean_weight);
  EXPECT_NEAR(net.layer(1).delta(0), d10, 1e-15);
  EXPECT_NEAR(net.layer(1).delta(1), d11, 1e-15);
  EXPECT_THROW(propagate_forward(net, Vector::Constant(3, 0.5), 1, ForwardNormalisation::mean_weight),
               std::invalid_argument);
}

// SaR on a tanh net, against the equations written out by hand in scalars.
TEST(LearningRules, SarMatchesTheEquations) {
  const double w0[2][3] = {{0.3, -0.8, 0.5}, {-0.6, 0.2, 0.9}}, w1[2][2] = {{1.1, -0.7}, {-0.4, 0.9}};
  const double x[3] = {0.5, -1.0, 0.25};
  const double E = 0.8, eta = 0.2;
  for (const bool published : {false, true}) {
    auto net = fixed_net(3, {{{0.3, -0.8, 0.5}, {-0.6, 0.2, 0.9}}, {{1.1, -0.7}, {-0.4, 0.9}}}, Activation::tanh);
    const auto before = net;
    (void)net.forward(std::vector<double>(x, x + 3));
    (void)learn(net, {.rule = LearningRule::sar, .eta = eta, .sar_sign_at_update = published}, E);
    double h[2], y[2], dout[2], S1[2], R1[2];
    for (int j = 0; j < 2; ++j) h[j] = std::tanh(w0[j][0] * x[0] + w0[j][1] * x[1] + w0[j][2] * x[2]);
    for (int k = 0; k < 2; ++k) y[k] = std::tanh(w1[k][0] * h[0] + w1[k][1] * h[1]);
    for (int k = 0; k < 2; ++k) {
      dout[k] = E * (1 - y[k] * y[k]);
      S1[k] = dout[k] > 0 ? 1 : -1;
      R1[k] = std::abs(dout[k]);
      for (int j = 0; j < 2; ++j) {
        EXPECT_NEAR(net.layer(1).weights(k, j) - before.layer(1).weights(k, j), eta * S1[k] * R1[k] * h[j], 1e-14);
      }
    }
    for (int j = 0; j < 2; ++j) {
      const double fp = 1 - h[j] * h[j];
      const double travel = published ? w1[0][j] * dout[0] + w1[1][j] * dout[1] : w1[0][j] * S1[0] + w1[1][j] * S1[1];
      const double S = fp * travel > 0 ? 1 : -1;
      const double R = std::abs(fp * (w1[0][j] + w1[1][j]) * E);
      for (int i = 0; i < 3; ++i) {
        EXPECT_NEAR(net.layer(0).weights(j, i) - before.layer(0).weights(j, i), eta * S * R * x[i], 1e-14)
            << (published ? "published" : "thesis") << " w0(" << j << "," << i << ")";
      }
    }
  }
}

// CLDL on a linear plant: E = r - y, cost 1/2 E^2. The update divided by
// eta must equal -dC/dw = E dy/dw, here from central differences (h = 1e-6:
// truncation ~h^2 |y'''| ~ 1e-12, rounding ~1e-16 / h = 1e-10).
TEST(LearningRules, CldlGradientEqualsFiniteDifferences) {
  NetworkConfig c{.inputs = 3, .layers = {{4, Activation::tanh}, {3, Activation::shifted_logistic}, {1, Activation::linear}}, .seed = 9};
  const std::vector<double> x{0.7, -0.2, 0.4};
  const double r = 0.9;
  Network net(c);
  const double y = net.forward(x)(0), E = r - y;
  auto learned = net;
  (void)learned.forward(x);
  (void)learn(learned, {.rule = LearningRule::cldl, .eta = 1.0}, E);
  for (std::size_t l = 0; l < net.size(); ++l) {
    for (Eigen::Index j = 0; j < net.layer(l).weights.rows(); ++j) {
      for (Eigen::Index i = 0; i < net.layer(l).weights.cols(); ++i) {
        auto plus = net, minus = net;
        const double h = 1e-6;
        plus.layer(l).weights(j, i) += h;
        minus.layer(l).weights(j, i) -= h;
        const double dy = (plus.forward(x)(0) - minus.forward(x)(0)) / (2 * h);
        EXPECT_NEAR(learned.layer(l).weights(j, i) - net.layer(l).weights(j, i), E * dy, 1e-9)
            << "layer " << l << " w(" << j << "," << i << ")";
      }
    }
  }
}

TEST(LearningRules, EchoRepeatsUntilTheChangeIsSmall) {
  auto net = hand_net();
  (void)net.forward(kHandInput);
  // A tiny rate: the first pass already changes less than epsilon.
  EXPECT_EQ(learn(net, {.rule = LearningRule::echo, .eta = 1e-9}, 0.5), 1u);
  // A large one runs to the cap (2 passes per round).
  auto busy = hand_net();
  (void)busy.forward(kHandInput);
  EXPECT_EQ(learn(busy, {.rule = LearningRule::echo, .eta = 0.1, .echo_max_passes = 3}, 0.5), 6u);
  // The first pass is CLDL's.
  auto once = hand_net();
  const auto before = once;
  (void)once.forward(kHandInput);
  (void)learn(once, {.rule = LearningRule::echo, .eta = 0.1, .echo_epsilon = 1e9}, 0.5);
  expect_change(before, once, 0, {{0.15, 0.3}, {-0.1, -0.2}});
  EXPECT_THROW(parse_learning_rule("hebb"), std::invalid_argument);
  EXPECT_EQ(parse_learning_rule("echo"), LearningRule::echo);
}
