// `dnfkit robot-experiments`: the thesis' closed-loop experiments in the
// headless world, as tables: reflex only vs each learner at its default
// rate and at two common ones, a depth sweep of CLDL and SaR, and a
// learning-rate sweep. Trials run on every core; each is deterministic for
// its seed.

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdio>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include "commands.hpp"
#include "dnfkit/dsp/stats.hpp"
#include "robot.hpp"

namespace dnfkit::tools {
namespace {

struct ExperimentOptions {
  unsigned seeds = 10, jobs = 0;
  std::size_t steps = 5000;
  double noise = 0.05;
  std::string which = "all";
};

std::vector<datasets::TrialResult> run_all(const std::vector<datasets::TrialConfig>& trials, unsigned jobs) {
  std::vector<datasets::TrialResult> results(trials.size());
  std::atomic<std::size_t> next{0};
  const auto worker = [&] {
    for (std::size_t i; (i = next++) < trials.size();) results[i] = datasets::run_trial(trials[i]);
  };
  std::vector<std::thread> pool;
  const unsigned n = jobs ? jobs : std::max(1u, std::thread::hardware_concurrency());
  for (unsigned j = 0; j < n; ++j) pool.emplace_back(worker);
  for (auto& t : pool) t.join();
  return results;
}

// "median [q1, q3]" of the steps to success; a trial that never succeeds
// counts as later than any that does ("never" where the quantile is one).
std::string steps_summary(const std::vector<datasets::TrialResult>& r) {
  std::vector<double> s;
  for (const auto& t : r) s.push_back(t.success_step && !t.lost ? static_cast<double>(*t.success_step) : 1e12);
  // A quantile between a success and a "never" is "never" too.
  const auto show = [&](double v) { return v >= 1e11 ? std::string("never") : std::to_string(static_cast<long>(std::lround(v))); };
  return show(dsp::quantile(s, 0.5)) + " [" + show(dsp::quantile(s, 0.25)) + ", " + show(dsp::quantile(s, 0.75)) + "]";
}

// A lost trial ended early: its integral is not comparable, and counts as
// worse than any other.
std::string integral_summary(const std::vector<datasets::TrialResult>& r, bool final_only) {
  std::vector<double> s;
  for (const auto& t : r) s.push_back(t.lost ? 1e300 : final_only ? t.final_error_integral : t.error_integral);
  const auto show = [](double v) {
    if (v >= 1e299) return std::string("lost");  // a quantile that touches a lost trial
    char text[32];
    std::snprintf(text, sizeof text, "%.0f", v);
    return std::string(text);
  };
  return show(dsp::quantile(s, 0.5)) + " [" + show(dsp::quantile(s, 0.25)) + ", " + show(dsp::quantile(s, 0.75)) + "]";
}

std::size_t successes(const std::vector<datasets::TrialResult>& r) {
  return static_cast<std::size_t>(std::count_if(r.begin(), r.end(), [](const auto& t) { return t.success_step && !t.lost; }));
}

std::size_t lost(const std::vector<datasets::TrialResult>& r) {
  return static_cast<std::size_t>(std::count_if(r.begin(), r.end(), [](const auto& t) { return t.lost; }));
}

struct Cell {
  std::string label;
  RobotTrialOptions options;
};

void table(const char* title, const std::vector<Cell>& cells, const ExperimentOptions& o) {
  std::vector<datasets::TrialConfig> trials;
  for (const auto& c : cells) {
    for (unsigned s = 1; s <= o.seeds; ++s) {
      auto opt = c.options;
      opt.seed = s;
      opt.steps = o.steps;
      opt.noise = o.noise;
      trials.push_back(trial_config(opt));
    }
  }
  const auto results = run_all(trials, o.jobs);
  std::printf("\n%s\n  %-30s %7s %5s  %-26s %-26s %s\n", title, "", "success", "lost", "steps to success [IQR]",
              "sum|E| whole trial [IQR]", "sum|E| last 1000 steps [IQR]");
  for (std::size_t c = 0; c < cells.size(); ++c) {
    const std::vector<datasets::TrialResult> r(results.begin() + static_cast<std::ptrdiff_t>(c * o.seeds),
                                               results.begin() + static_cast<std::ptrdiff_t>((c + 1) * o.seeds));
    std::printf("  %-30s %4zu/%-2u %5zu  %-26s %-26s %s\n", cells[c].label.c_str(), successes(r), o.seeds, lost(r),
                steps_summary(r).c_str(), integral_summary(r, false).c_str(), integral_summary(r, true).c_str());
  }
  std::fflush(stdout);
}

std::string eta_label(int exponent) { return "eta e^" + std::to_string(exponent); }

const char* const kLearners[] = {"cldl", "sar", "pam", "fcl", "echo", "ico"};

int run_experiments(const ExperimentOptions& o) {
  std::printf("dnfkit robot experiments: C-loop world, %u seeds (weights and +-%g %% motor noise), %zu steps of 30 ms "
              "(about %.1f laps), hidden layers 11,11 unless swept, 3 outputs, gain 10\n",
              o.seeds, 100 * o.noise, o.steps, static_cast<double>(o.steps) / 850.0);
  const bool all = o.which == "all";
  if (all || o.which == "learners") {
    std::vector<Cell> cells{{"reflex only", {.learner = "none"}}};
    for (const char* l : kLearners) {
      const double eta = datasets::default_learning_rate(dnf::parse_learner(l));
      char label[64];
      std::snprintf(label, sizeof label, "%s, default eta e^%g", l, std::log(eta));
      cells.push_back({label, {.learner = l}});
    }
    for (const int e : {-1, -5}) {
      for (const char* l : kLearners) cells.push_back({std::string(l) + ", " + eta_label(e), {.learner = l, .eta = std::exp(e)}});
    }
    table("Reflex only vs each learner (thesis forms) at its default rate, e^-1 and e^-5", cells, o);
  }
  if (all || o.which == "depth") {
    std::vector<Cell> cells;
    for (const char* l : {"cldl", "sar"}) {
      for (const bool funnel : {false, true}) {
        for (const int depth : {0, 1, 2, 4, 6, 8, 10, 12, 14, 16, 18, 20}) {
          std::string layers = depth == 0 ? "none" : "";
          for (int d = 0; d < depth; ++d) {
            // Funnel: from 24 neurons down to 4, linearly; square: 11 each.
            const int n = funnel ? (depth == 1 ? 11 : 24 - (20 * d) / (depth - 1)) : 11;
            layers += (d ? "," : "") + std::to_string(n);
          }
          cells.push_back({std::string(l) + (funnel ? " funnel " : " square ") + std::to_string(depth) + " hidden",
                           {.learner = l, .layers = layers, .eta = std::exp(-3.0)}});
        }
      }
    }
    table("Depth sweep, eta e^-3 (square: 11 per layer; funnel: 24 down to 4)", cells, o);
  }
  if (all || o.which == "rates") {
    std::vector<Cell> cells;
    for (const char* l : kLearners) {
      for (int e = -5; e <= 2; ++e) cells.push_back({std::string(l) + ", " + eta_label(e), {.learner = l, .eta = std::exp(e)}});
    }
    table("Learning-rate sweep", cells, o);
  }
  return 0;
}

}  // namespace

Action add_robot_experiments_command(CLI::App& app) {
  auto o = std::make_shared<ExperimentOptions>();
  auto* cmd = app.add_subcommand("robot-experiments", "The thesis' closed-loop experiments in the headless world, as tables");
  cmd->add_option("--seeds", o->seeds, "Trials per cell (default 10)")->check(CLI::Range(1u, 1000u));
  cmd->add_option("--steps", o->steps, "Steps per trial (default 5000)")->check(CLI::Range(std::size_t{200}, std::size_t{1000000}));
  cmd->add_option("--noise", o->noise, "Motor noise (default 0.05: +-5 %)")->check(CLI::Range(0.0, 0.5));
  cmd->add_option("--which", o->which, "learners, depth, rates or all")->check(CLI::IsMember({"learners", "depth", "rates", "all"}));
  cmd->add_option("-j,--jobs", o->jobs, "Threads (default: every core)");
  return [o] { return run_experiments(*o); };
}

}  // namespace dnfkit::tools
