// `dnfkit robot`: one trial of the headless line follower with a chosen
// learner; a CSV log, steps to success and the error integral, optional
// plots.

#include "robot.hpp"

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "analysis.hpp"
#include "commands.hpp"
#include "dnfkit/io/atomic_file.hpp"
#include "plot.hpp"

namespace dnfkit::tools {
namespace {

namespace fs = std::filesystem;

struct RobotOptions {
  RobotTrialOptions trial;
  std::string log, plot;
  bool json = false;
};

int run_robot(const RobotOptions& options) {
  const auto& o = options.trial;
  const auto config = trial_config(o);
  std::ostringstream csv;
  std::vector<double> xs, ys, steps, errors;
  bool header = false;
  const bool want_log = !options.log.empty() || !options.plot.empty();
  const auto result = closed_loop::run_trial(config, !want_log ? closed_loop::TrialLog{} : [&](const closed_loop::TrialStep& s) {
    if (!header) {
      csv << "step,error,action,reflex_action,predictive_action";
      for (std::size_t l = 0; l < s.distances.size(); ++l) csv << ",distance_layer" << l + 1;
      csv << ",x,y,heading\n";
      header = true;
    }
    char line[256];
    std::snprintf(line, sizeof line, "%zu,%.9g,%.9g,%.9g,%.9g", s.step, s.error, s.action, s.reflex, s.predictive);
    csv << line;
    for (const double d : s.distances) csv << ',' << d;
    std::snprintf(line, sizeof line, ",%.6f,%.6f,%.6f\n", s.pose.x, s.pose.y, s.pose.heading);
    csv << line;
    xs.push_back(s.pose.x);
    ys.push_back(s.pose.y);
    steps.push_back(static_cast<double>(s.step));
    errors.push_back(s.error);
  });
  if (!options.log.empty()) write_text(options.log, csv.str());
  if (!options.plot.empty()) {
    fs::create_directories(options.plot);
    const datasets::LineWorld world(config.world);
    PlotLine path{{}, {}, "path", false};
    for (const auto& [x, y] : world.path()) {
      path.x.push_back(x);
      path.y.push_back(y);
    }
    path.x.push_back(world.path().front().first);
    path.y.push_back(world.path().front().second);
    render_figure(fs::path(options.plot) / "trajectory",
                  {{"trajectory (" + o.learner + ", seed " + std::to_string(o.seed) + ")", "x / cm", "y / cm",
                    {path, {xs, ys, "robot", false}}, false, std::pair{0.0, 250.0}, std::pair{0.0, 250.0}}},
                  {.columns = 1, .width = 800, .height = 800});
    render_figure(fs::path(options.plot) / "error", {{"reflex error", "step", "E", {{steps, errors, "", false}}, false,
                                                std::nullopt, std::nullopt}},
                  {.columns = 1, .width = 1100, .height = 450});
  }
  const auto success = result.success_step ? nlohmann::json(*result.success_step) : nlohmann::json(nullptr);
  const double eta = config.controller.rule.eta;
  if (options.json) {
    const nlohmann::json j{{"learner", o.learner},
                           {"seed", o.seed},
                           {"eta", eta},
                           {"steps", result.steps},
                           {"success_step", success},
                           {"error_integral", result.error_integral},
                           {"final_error_integral", result.final_error_integral},
                           {"max_error", result.max_error},
                           {"laps", result.laps},
                           {"lost", result.lost}};
    std::printf("%s\n", j.dump().c_str());
  } else {
    std::printf("learner %s, seed %llu, eta %g: %zu steps, %.2f laps%s; success %s; error integral %.1f (max |E| %.2f)\n",
                o.learner.c_str(), static_cast<unsigned long long>(o.seed), eta, result.steps, result.laps,
                result.lost ? ", LOST the path" : "",
                result.success_step ? ("at step " + std::to_string(*result.success_step)).c_str() : "never",
                result.error_integral, result.max_error);
  }
  return 0;
}

}  // namespace

std::vector<std::size_t> parse_layers(const std::string& text) {
  std::vector<std::size_t> layers;
  if (text.empty() || text == "none") return layers;
  std::size_t start = 0;
  while (start <= text.size()) {
    const auto comma = text.find(',', start);
    const auto item = text.substr(start, comma == std::string::npos ? std::string::npos : comma - start);
    std::size_t used = 0;
    unsigned long v = 0;
    try {
      v = std::stoul(item, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    if (used != item.size() || item.empty() || v == 0) {
      throw std::runtime_error("--layers '" + text + "': expected hidden layer sizes like 11,11 (or none)");
    }
    layers.push_back(v);
    if (comma == std::string::npos) break;
    start = comma + 1;
  }
  return layers;
}

closed_loop::TrialConfig trial_config(const RobotTrialOptions& o) {
  closed_loop::TrialConfig c;
  c.world.track = datasets::parse_track(o.track);
  c.world.motor_noise = o.noise;
  c.world.seed = o.seed;
  c.controller.learner = closed_loop::parse_learner(o.learner);
  c.controller.hidden = parse_layers(o.layers);
  c.controller.outputs = o.outputs;
  c.controller.rule.eta = o.eta.value_or(closed_loop::default_learning_rate(c.controller.learner));
  c.controller.rule.sar_sign_at_update = o.published;
  if (o.published) c.controller.rule.fcl_normalisation = closed_loop::ForwardNormalisation::previous_layer;
  c.published_pam_cue = o.published;
  c.controller.seed = o.seed;
  c.steps = o.steps;
  c.predictive_gain = o.gain;
  return c;
}

std::string default_rates_text() {
  std::string text;
  for (const auto learner : {closed_loop::Learner::cldl, closed_loop::Learner::sar, closed_loop::Learner::pam, closed_loop::Learner::fcl,
                             closed_loop::Learner::echo, closed_loop::Learner::ico}) {
    // The defaults are powers of e, as the thesis quotes its rates.
    char exponent[16];
    std::snprintf(exponent, sizeof exponent, "%g", std::log(closed_loop::default_learning_rate(learner)));
    text += (text.empty() ? "" : ", ") + closed_loop::to_string(learner) + " e^" + exponent;
  }
  return text;
}

Action add_robot_command(CLI::App& app) {
  auto o = std::make_shared<RobotOptions>();
  auto* cmd = app.add_subcommand("robot", "One trial of the headless line-following robot with a closed-loop learner");
  cmd->add_option("--learner", o->trial.learner, "cldl, sar, pam, fcl, echo, ico or none (reflex only)")
      ->check(CLI::IsMember({"cldl", "sar", "pam", "fcl", "echo", "ico", "none"}));
  cmd->add_option("--eta", o->trial.eta, "Learning rate (default: the learner's own, " + default_rates_text() + ")")
      ->check(CLI::NonNegativeNumber);
  cmd->add_option("--seed", o->trial.seed, "Seed of the weights and the motor noise");
  cmd->add_option("--steps", o->trial.steps, "Steps of 30 ms (default 5000)")->check(CLI::Range(std::size_t{1}, std::size_t{10000000}));
  cmd->add_option("--layers", o->trial.layers, "Hidden layer sizes, e.g. 11,11 (default) or none");
  cmd->add_option("--outputs", o->trial.outputs, "Output neurons (default 3)")->check(CLI::Range(std::size_t{1}, std::size_t{100}));
  cmd->add_option("--track", o->trial.track, "c-loop (default), figure-eight or circle")
      ->check(CLI::IsMember({"c-loop", "figure-eight", "circle"}));
  cmd->add_option("--noise", o->trial.noise, "Motor noise, relative (e.g. 0.05 for +-5 %)")->check(CLI::Range(0.0, 0.5));
  cmd->add_option("--gain", o->trial.gain, "Gain k of the learned action (default 10)");
  cmd->add_flag("--published", o->trial.published, "Published-code variants of SaR, FCL and PaM's cue");
  cmd->add_option("--log", o->log, "CSV log: step, error, actions, per-layer weight distance, x, y, heading");
  cmd->add_option("--plot", o->plot, "Folder for trajectory and error plots (PNG and SVG)");
  cmd->add_flag("--json", o->json, "Print the result as JSON");
  return [o] { return run_robot(*o); };
}

}  // namespace dnfkit::tools
