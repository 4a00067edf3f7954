#pragma once
// What `dnfkit robot` and `dnfkit robot-experiments` share.

#include <cstdint>
#include <string>
#include <vector>

#include "dnfkit/datasets/robot_trial.hpp"

namespace dnfkit::tools {

struct RobotTrialOptions {
  std::string learner = "cldl", track = "c-loop", layers = "11,11";
  double eta = 0.36787944117144233, noise = 0.0, gain = 10.0;
  std::uint64_t seed = 1;
  std::size_t steps = 5000, outputs = 3;
  bool published = false;
};

/// "11,11" -> {11, 11}; "none" or "" -> no hidden layer.
std::vector<std::size_t> parse_layers(const std::string& text);
datasets::TrialConfig trial_config(const RobotTrialOptions& options);

}  // namespace dnfkit::tools
