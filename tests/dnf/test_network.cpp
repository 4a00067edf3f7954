#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <limits>
#include <sstream>
#include <string>

#include "dnfkit/dnf/backprop.hpp"
#include "dnfkit/dnf/deep_neuronal_filter.hpp"
#include "dnfkit/dnf/network.hpp"
#include "dnfkit/dnf/text_format.hpp"

using namespace dnfkit::dnf;

namespace {

Network small_net(Activation hidden, Activation out, bool bias = false, std::uint64_t seed = 3) {
  return Network({.inputs = 5, .layers = {{4, hidden}, {3, hidden}, {1, out}}, .bias = bias, .seed = seed});
}

// The message of the std::runtime_error that loading `text` throws ("" if none).
std::string load_error(const std::function<void(std::istream&)>& load, const std::string& text) {
  std::istringstream in(text);
  try {
    load(in);
  } catch (const std::runtime_error& e) {
    return e.what();
  }
  return "";
}

// `text` with the first occurrence of `from` replaced by `to`.
std::string replaced(std::string text, const std::string& from, const std::string& to) {
  const auto at = text.find(from);
  if (at == std::string::npos) ADD_FAILURE() << "'" << from << "' not in the saved text";
  else text.replace(at, from.size(), to);
  return text;
}

}  // namespace

// closed-loop-learners.md: a 3-2-1 shifted-logistic net whose neurons all
// have weights {1,2,3,4} (as many as they have inputs) prints 0.04983399731,
// 0.07419901436, 0.05542061115. Layer 1's value is f(0.2), i.e. its four
// inputs {4,3,2,1} reach it scaled by 1/100 in the authors' test; we feed
// {0.04, 0.03, 0.02, 0.01}. Layers 2 and 3 then follow without any scaling.
TEST(Network, MatchesTheAuthorsReferenceValues) {
  Network net({.inputs = 4,
               .layers = {{3, Activation::shifted_logistic}, {2, Activation::shifted_logistic},
                          {1, Activation::shifted_logistic}}});
  for (std::size_t l = 0; l < net.size(); ++l) {
    auto& w = net.layer(l).weights;
    for (Eigen::Index r = 0; r < w.rows(); ++r) {
      for (Eigen::Index c = 0; c < w.cols(); ++c) w(r, c) = static_cast<double>(c + 1);
    }
  }
  const std::vector<double> input{0.04, 0.03, 0.02, 0.01};
  net.forward(input);
  for (Eigen::Index j = 0; j < 3; ++j) EXPECT_NEAR(net.layer(0).output(j), 0.04983399731, 1e-11);
  for (Eigen::Index j = 0; j < 2; ++j) EXPECT_NEAR(net.layer(1).output(j), 0.07419901436, 1e-11);
  EXPECT_NEAR(net.layer(2).output(0), 0.05542061115, 1e-11);
}

TEST(Network, OutputDeltaIsErrorTimesDerivative) {
  // An error of 0.1 injected where v = 0: 0.1 * f'(0) = 0.1 * 0.25.
  Network net({.inputs = 1, .layers = {{1, Activation::shifted_logistic}}});
  const std::vector<double> zero{0.0};
  net.forward(zero);
  inject_error(net, 0, Vector::Constant(1, 0.1));
  EXPECT_DOUBLE_EQ(net.layer(0).delta(0), 0.025);
}

// Backprop's weight change (eta = 1) equals minus the gradient of the cost
// 0.5 e^2, e = target - y, by central differences. h = 1e-6 keeps the
// truncation error (~h^2) and the rounding error (~1e-16 / h) both near
// 1e-10; the tolerance is 1e-7 relative to the largest gradient entry.
TEST(Backprop, GradientEqualsFiniteDifferences) {
  for (auto [hidden, out, bias] : {std::tuple{Activation::tanh, Activation::linear, false},
                                    std::tuple{Activation::shifted_logistic, Activation::tanh, true},
                                    std::tuple{Activation::relu, Activation::linear, true}}) {
    Network net = small_net(hidden, out, bias);
    const std::vector<double> x{0.3, -0.7, 0.2, 0.9, -0.4};
    const double target = 0.8;
    const auto cost = [&](Network& n) {
      const double e = target - n.forward(x)(0);
      return 0.5 * e * e;
    };
    Network learner = net;
    const double e = target - learner.forward(x)(0);
    backprop(learner, e, 1.0);
    for (std::size_t l = 0; l < net.size(); ++l) {
      const Matrix dw = learner.layer(l).weights - net.layer(l).weights;
      const double scale = std::max(1e-3, dw.cwiseAbs().maxCoeff());
      for (Eigen::Index r = 0; r < dw.rows(); ++r) {
        for (Eigen::Index c = 0; c < dw.cols(); ++c) {
          Network plus = net, minus = net;
          plus.layer(l).weights(r, c) += 1e-6;
          minus.layer(l).weights(r, c) -= 1e-6;
          const double numeric = -(cost(plus) - cost(minus)) / 2e-6;
          EXPECT_NEAR(dw(r, c), numeric, 1e-7 * scale) << "layer " << l << " w(" << r << "," << c << ")";
        }
      }
      if (bias) {
        const Vector db = learner.layer(l).bias - net.layer(l).bias;
        for (Eigen::Index j = 0; j < db.size(); ++j) {
          Network plus = net, minus = net;
          plus.layer(l).bias(j) += 1e-6;
          minus.layer(l).bias(j) -= 1e-6;
          EXPECT_NEAR(db(j), -(cost(plus) - cost(minus)) / 2e-6, 1e-7 * std::max(1e-3, db.cwiseAbs().maxCoeff()));
        }
      }
    }
  }
}

TEST(Network, WeightsAreUniformInHalfOpenIntervalAndDeterministic) {
  const auto a = small_net(Activation::tanh, Activation::linear, false, 42);
  const auto b = small_net(Activation::tanh, Activation::linear, false, 42);
  const auto c = small_net(Activation::tanh, Activation::linear, false, 43);
  EXPECT_EQ(a.layer(0).weights, b.layer(0).weights);
  EXPECT_NE(a.layer(0).weights, c.layer(0).weights);
  Network big({.inputs = 200, .layers = {{200, Activation::tanh}}});
  const auto& w = big.layer(0).weights;
  EXPECT_GE(w.minCoeff(), -0.5);
  EXPECT_LT(w.maxCoeff(), 0.5);
  EXPECT_NEAR(w.mean(), 0.0, 0.01);  // 40000 draws: sd of the mean 0.0014
}

TEST(Network, WeightDistanceAndReset) {
  Network net = small_net(Activation::tanh, Activation::linear);
  EXPECT_EQ(net.weight_distance(0), 0.0);
  net.layer(0).weights(1, 2) += 3.0;
  net.layer(0).weights(0, 0) -= 4.0;
  EXPECT_DOUBLE_EQ(net.weight_distance(0), 5.0);
  EXPECT_EQ(net.weight_distance(1), 0.0);
  net.reset_weights();
  EXPECT_EQ(net.weight_distance(0), 0.0);
}

TEST(Network, SaveAndLoadRoundTrip) {
  Network net = small_net(Activation::shifted_logistic, Activation::linear, true);
  const std::vector<double> x{0.1, 0.2, 0.3, 0.4, 0.5};
  net.forward(x);
  backprop(net, 0.3, 0.5);
  std::stringstream file;
  net.save(file);
  Network loaded = Network::load(file);
  EXPECT_EQ(loaded.layer(1).weights, net.layer(1).weights);
  EXPECT_EQ(loaded.layer(2).bias, net.layer(2).bias);
  EXPECT_EQ(loaded.weight_distance(0), net.weight_distance(0));
  EXPECT_EQ(loaded.forward(x)(0), net.forward(x)(0));
  std::stringstream broken("dnfkit-network 1\ninputs 5\nbias 0\nseed 1\nlayers 1\nlayer 1 tanh\nweights\n0.1 0.2\n");
  EXPECT_THROW(Network::load(broken), std::runtime_error);
}

TEST(Network, RejectsBadShapes) {
  EXPECT_THROW(Network({.inputs = 0, .layers = {{1, Activation::tanh}}}), std::invalid_argument);
  EXPECT_THROW(Network({.inputs = 3, .layers = {}}), std::invalid_argument);
  EXPECT_THROW(Network({.inputs = 3, .layers = {{0, Activation::tanh}}}), std::invalid_argument);
  Network net = small_net(Activation::tanh, Activation::linear);
  EXPECT_THROW(net.forward(std::vector<double>(4, 0.0)), std::invalid_argument);
}

// The layer holds what every rule needs; a rule's own working space (SaR's
// relevance, FCL's mean weights) is not part of it.
template <class L>
concept HasScratch = requires(L layer) { layer.scratch; };
TEST(Network, LayerCarriesNoRuleScratchSpace) { EXPECT_FALSE(HasScratch<Layer>); }

// One key/value format for the network, DNF and controller files: a bad
// file names the file kind, the expected key or value and what was found.
TEST(TextFormat, NetworkAndDnfErrorsNameTheExpectedKeyAndWhatWasFound) {
  std::stringstream net_file;
  small_net(Activation::tanh, Activation::linear).save(net_file);
  const auto net = [](std::istream& in) { (void)Network::load(in); };
  EXPECT_EQ(load_error(net, replaced(net_file.str(), "inputs 5", "inputs five")),
            "network file: expected inputs (an integer), found 'five'");
  EXPECT_EQ(load_error(net, replaced(net_file.str(), "seed", "sead")), "network file: expected 'seed', found 'sead'");
  EXPECT_EQ(load_error(net, replaced(net_file.str(), "layer 4 tanh", "layer 4 tanhh")),
            "network file: expected an activation (shifted_logistic, tanh, linear or relu), found 'tanhh'");
  EXPECT_EQ(load_error(net, net_file.str().substr(0, net_file.str().size() / 2)).rfind("network file: expected ", 0), 0u);
  EXPECT_EQ(load_error(net, replaced(net_file.str(), "dnfkit-network 1", "dnfkit-network 9")),
            "network file: format version 9 is not supported (expected 1)");

  std::stringstream dnf_file;
  DeepNeuronalFilter({.taps = 6}).save(dnf_file);
  const auto dnf = [](std::istream& in) { (void)DeepNeuronalFilter::load(in); };
  EXPECT_EQ(load_error(dnf, replaced(dnf_file.str(), "learning_rate 0.01", "learning_rate fast")),
            "DNF file: expected learning_rate (a number), found 'fast'");
  EXPECT_EQ(load_error(dnf, replaced(dnf_file.str(), "warmup", "warm_up")), "DNF file: expected 'warmup', found 'warm_up'");
  EXPECT_EQ(load_error(dnf, replaced(dnf_file.str(), "normalise 1", "normalise 2")),
            "DNF file: expected normalise (0 or 1), found '2'");
  EXPECT_EQ(load_error(dnf, "dnfkit-dnf 1\ntaps 6\n"), "DNF file: expected 'layers', found the end of the file");
}

TEST(TextFormat, NumbersRoundTripExactlyAndThePrecisionIsRestored) {
  const double third = 1.0 / 3.0, tiny = std::numeric_limits<double>::denorm_min();
  const float f = std::nextafter(0.1f, 1.0f);
  std::stringstream file;
  file.precision(3);
  {
    TextWriter out(file);
    out.line("values", third, tiny, f, -7, std::size_t{42}, true).sequence("list", std::vector<double>{0.1, 0.2});
  }
  EXPECT_EQ(file.precision(), 3);
  TextReader in(file, "test file");
  in.expect("values");
  EXPECT_EQ(in.value<double>("third"), third);
  EXPECT_EQ(in.value<double>("tiny"), tiny);
  EXPECT_EQ(static_cast<float>(in.value<double>("f")), f);
  EXPECT_EQ(in.value<int>("int"), -7);
  EXPECT_EQ(in.value<std::size_t>("size"), 42u);
  EXPECT_TRUE(in.value<bool>("flag"));
  EXPECT_EQ(in.field<double>("list"), 0.1);
  EXPECT_EQ(in.value<double>("second"), 0.2);
  std::stringstream bad("-3 12x inf");
  TextReader b(bad, "test file");
  EXPECT_THROW((void)b.value<std::size_t>("count"), std::runtime_error);  // no wrap-around of -3
  EXPECT_THROW((void)b.value<int>("count"), std::runtime_error);          // trailing characters
  EXPECT_THROW((void)b.finite("weight"), std::runtime_error);
}

// Fuzzing findings (issue 12): sizes in a file are checked before anything
// is allocated, and a float net refuses values beyond single precision.
TEST(Network, LoadRefusesSizesBeyondItsBoundsBeforeAllocating) {
  std::istringstream huge("dnfkit-network 1\ninputs 100000000000\nbias 0\nseed 1\nlayers 1\nlayer 1 linear\n");
  EXPECT_THROW(dnfkit::dnf::Network::load(huge), std::runtime_error);
  const std::string one_weight = "dnfkit-network 1\ninputs 1\nbias 0\nseed 1\nlayers 1\nlayer 1 linear\nweights\n1e39\ninitial\n0.5\n";
  std::istringstream as_double(one_weight), as_float(one_weight);
  EXPECT_EQ(dnfkit::dnf::Network::load(as_double).layer(0).weights(0, 0), 1e39);
  try {
    (void)dnfkit::dnf::BasicNetwork<float>::load(as_float);
    ADD_FAILURE() << "a float net loaded 1e39";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("single precision"), std::string::npos) << e.what();
  }
  dnfkit::dnf::DnfConfig c;
  c.taps = 100000;
  EXPECT_THROW(c.validate(), std::invalid_argument);
}
