#pragma once
// What `dnfkit robot` and `dnfkit robot-experiments` share.

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "dnfkit/closed_loop/robot_trial.hpp"

namespace dnfkit::tools {

struct RobotTrialOptions {
  std::string learner = "cldl", track = "c-loop", layers = "11,11";
  /// Unset: the learner's own default (closed_loop::default_learning_rate).
  std::optional<double> eta;
  double noise = 0.0, gain = 10.0;
  std::uint64_t seed = 1;
  std::size_t steps = 5000, outputs = 3;
  bool published = false;
};

/// "11,11" -> {11, 11}; "none" or "" -> no hidden layer.
std::vector<std::size_t> parse_layers(const std::string& text);
closed_loop::TrialConfig trial_config(const RobotTrialOptions& options);
/// "cldl e^-1, sar e^-2, ...": the default rates, for help texts.
std::string default_rates_text();

}  // namespace dnfkit::tools
