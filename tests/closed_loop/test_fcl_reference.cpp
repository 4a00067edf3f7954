// dnfkit's FCL against the authors' implementation
// (glasgowneuro/feedforward_closedloop_learning), step by step: the golden
// vectors of tests/reference/fcl.json were made by generate_fcl.sh, which
// builds two commits of the reference (the thesis' mean-weight form and
// today's previous-layer form), sets the weights, feeds inputs and errors
// and records every weighted sum, output, derivative, forward-travelling
// error and weight after each step; and the outputs of its resonators.

#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <vector>

#include "dnfkit/closed_loop/learning_rules.hpp"
#include "dnfkit/dsp/filter_bank.hpp"
#include "support/reference.hpp"

using namespace dnfkit;

namespace {

// dnfkit's kernels sum in another order than the reference's loops (and
// may fuse multiply-adds); over six steps of nets this small the results
// agree to within 2e-12 relative (the worst: values that are small
// differences of larger terms). 1e-10 leaves room for that and still
// fails for every change of the rule tried, down to a rate 0.1 % off.
constexpr double kRelative = 1e-10, kFloor = 1e-13;

dnf::Network reference_net(const nlohmann::json& c) {
  dnf::NetworkConfig config{.inputs = c["inputs"].get<std::size_t>()};
  const auto activation = dnf::parse_activation(c["activation"].get<std::string>());
  for (const auto& n : c["layers"]) config.layers.push_back({n.get<std::size_t>(), activation});
  dnf::Network net(config);
  const auto& w = c["initial_weights"];
  for (std::size_t l = 0; l < net.size(); ++l) {
    auto& layer = net.layer(l);
    for (Eigen::Index j = 0; j < layer.weights.rows(); ++j) {
      for (Eigen::Index i = 0; i < layer.weights.cols(); ++i) {
        layer.weights(j, i) = w[l][static_cast<std::size_t>(j)][static_cast<std::size_t>(i)].get<double>();
      }
    }
  }
  return net;
}

void expect_values(const std::string& where, const char* what, const dnf::Vector& actual,
                   const nlohmann::json& expected) {
  ASSERT_EQ(static_cast<std::size_t>(actual.size()), expected.size()) << where << ' ' << what;
  for (std::size_t i = 0; i < expected.size(); ++i) {
    const double e = expected[i].get<double>(), a = actual(static_cast<Eigen::Index>(i));
    EXPECT_TRUE(test::near_relative(a, e, kRelative, kFloor))
        << where << ' ' << what << '[' << i << "]: dnfkit " << a << ", reference " << e;
  }
}

}  // namespace

TEST(FclReference, EveryStepMatchesTheAuthorsImplementation) {
  const auto ref = test::load_reference("fcl.json");
  ASSERT_EQ(ref["forms"].size(), 2u);
  std::size_t steps_checked = 0;
  for (const auto& form : ref["forms"]) {
    const auto normalisation = closed_loop::parse_forward_normalisation(form["normalisation"].get<std::string>());
    for (const auto& c : form["cases"]) {
      auto net = reference_net(c);
      const closed_loop::RuleConfig rule{
          .rule = closed_loop::LearningRule::fcl, .eta = c["eta"].get<double>(), .fcl_normalisation = normalisation};
      std::size_t t = 0;
      for (const auto& step : c["steps"]) {
        const auto input = step["input"].get<std::vector<double>>();
        (void)net.forward(input);
        (void)closed_loop::learn(net, rule, step["error"].get<double>());
        for (std::size_t l = 0; l < net.size(); ++l) {
          const auto& layer = net.layer(l);
          const auto& expected = step["layers"][l];
          const std::string where = form["normalisation"].get<std::string>() + ", " + c["name"].get<std::string>() +
                                    ", step " + std::to_string(t) + ", layer " + std::to_string(l) + ":";
          expect_values(where, "sum", layer.sum, expected["sum"]);
          expect_values(where, "output", layer.output, expected["output"]);
          dnf::Vector derivative = dnf::Vector::Ones(layer.sum.size());
          dnf::scale_by_derivative(layer.activation, layer.sum, layer.output, derivative);
          expect_values(where, "derivative", derivative, expected["derivative"]);
          expect_values(where, "error", layer.delta, expected["error"]);
          for (Eigen::Index j = 0; j < layer.weights.rows(); ++j) {
            expect_values(where + " neuron " + std::to_string(j), "weight", layer.weights.row(j).transpose(),
                          expected["weights_after"][static_cast<std::size_t>(j)]);
          }
        }
        ++t;
        ++steps_checked;
      }
    }
  }
  EXPECT_GE(steps_checked, 80u);  // 2 forms x 7 cases x 6 steps
}

// The filter bank in front of the net. The reference's resonator (f = 1/T,
// damping 0.51) has dnfkit's poles; only its gain differs: it divides by
// the largest value of its step response over its first 2T samples (the
// step starting at sample 2), dnfkit by its DC gain. So the reference's
// output is dnfkit's divided by the peak of dnfkit's own step response
// over that window. (The two banks also space their filters differently:
// the reference evenly in frequency, dnfkit evenly in period; the ends
// agree. docs/design/closed-loop.md has what that changes.)
TEST(FclReference, ResonatorsMatchUpToTheReferencesGain) {
  const auto ref = test::load_reference("fcl.json");
  ASSERT_GE(ref["resonators"].size(), 5u);
  for (const auto& r : ref["resonators"]) {
    const double period = r["period"].get<double>();
    const dsp::FilterBankConfig config{.type = dsp::FilterBankType::resonator,
                                       .filters = 1,
                                       .longest_period = period,
                                       .shortest_period = period,
                                       .q = r["q"].get<double>()};
    dsp::FilterBank step_response(config);
    double peak = 0.0, y = 0.0;
    const double f = 1.0 / period;
    for (int i = 0; i < 2.0 / f; ++i) {  // the reference's window, compared as it does
      step_response.filter(i > 1 ? 1.0 : 0.0, std::span(&y, 1));
      peak = std::max(peak, std::abs(y));
    }
    dsp::FilterBank bank(config);
    const auto input = r["input"].get<std::vector<double>>();
    const auto output = r["output"].get<std::vector<double>>();
    ASSERT_EQ(input.size(), output.size());
    for (std::size_t n = 0; n < input.size(); ++n) {
      bank.filter(input[n], std::span(&y, 1));
      EXPECT_TRUE(test::near_relative(y / peak, output[n], 1e-12, 1e-15))
          << "period " << period << ", sample " << n << ": dnfkit " << y / peak << ", reference " << output[n];
    }
  }
}
