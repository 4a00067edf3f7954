// `dnfkit robot-experiments`: the thesis' closed-loop experiments in the
// headless world, as tables: reflex only vs each learner at its default
// rate and at two common ones, a depth sweep of CLDL and SaR, a
// learning-rate sweep, and the thesis' chapter-5 comparison of FCL and CLDL
// (time to success and total error over the rates, 2 and 10 hidden layers).
// Trials run on every core; each is deterministic for its seed.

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

std::vector<closed_loop::TrialResult> run_all(const std::vector<closed_loop::TrialConfig>& trials, unsigned jobs) {
  std::vector<closed_loop::TrialResult> results(trials.size());
  std::atomic<std::size_t> next{0};
  const auto worker = [&] {
    for (std::size_t i; (i = next++) < trials.size();) results[i] = closed_loop::run_trial(trials[i]);
  };
  std::vector<std::thread> pool;
  const unsigned n = jobs ? jobs : std::max(1u, std::thread::hardware_concurrency());
  for (unsigned j = 0; j < n; ++j) pool.emplace_back(worker);
  for (auto& t : pool) t.join();
  return results;
}

// "median [q1, q3]" of the steps to success; a trial that never succeeds
// counts as later than any that does ("never" where the quantile is one).
std::string steps_summary(const std::vector<closed_loop::TrialResult>& r) {
  std::vector<double> s;
  for (const auto& t : r) s.push_back(t.success_step && !t.lost ? static_cast<double>(*t.success_step) : 1e12);
  // A quantile between a success and a "never" is "never" too.
  const auto show = [&](double v) { return v >= 1e11 ? std::string("never") : std::to_string(static_cast<long>(std::lround(v))); };
  return show(dsp::quantile(s, 0.5)) + " [" + show(dsp::quantile(s, 0.25)) + ", " + show(dsp::quantile(s, 0.75)) + "]";
}

// A lost trial ended early: its integral is not comparable, and counts as
// worse than any other.
std::string integral_summary(const std::vector<closed_loop::TrialResult>& r, bool final_only) {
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

std::size_t successes(const std::vector<closed_loop::TrialResult>& r) {
  return static_cast<std::size_t>(std::count_if(r.begin(), r.end(), [](const auto& t) { return t.success_step && !t.lost; }));
}

std::size_t lost(const std::vector<closed_loop::TrialResult>& r) {
  return static_cast<std::size_t>(std::count_if(r.begin(), r.end(), [](const auto& t) { return t.lost; }));
}

struct Cell {
  std::string label;
  RobotTrialOptions options;
};

void table(const char* title, const std::vector<Cell>& cells, const ExperimentOptions& o) {
  std::vector<closed_loop::TrialConfig> trials;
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
    const std::vector<closed_loop::TrialResult> r(results.begin() + static_cast<std::ptrdiff_t>(c * o.seeds),
                                               results.begin() + static_cast<std::ptrdiff_t>((c + 1) * o.seeds));
    std::printf("  %-30s %4zu/%-2u %5zu  %-26s %-26s %s\n", cells[c].label.c_str(), successes(r), o.seeds, lost(r),
                steps_summary(r).c_str(), integral_summary(r, false).c_str(), integral_summary(r, true).c_str());
  }
  std::fflush(stdout);
}

std::string eta_label(int exponent) { return "eta e^" + std::to_string(exponent); }

const char* const kLearners[] = {"cldl", "sar", "pam", "fcl", "echo", "ico"};

// One trial and its error integral up to the step at which the success
// condition was first met (the whole trial's when it never was).
struct TimedResult {
  closed_loop::TrialResult result;
  double error_to_success = 0;
};

std::vector<TimedResult> run_all_timed(const std::vector<closed_loop::TrialConfig>& trials, unsigned jobs) {
  std::vector<TimedResult> results(trials.size());
  std::atomic<std::size_t> next{0};
  const auto worker = [&] {
    for (std::size_t i; (i = next++) < trials.size();) {
      closed_loop::SuccessDetector success;  // the run's own, fed the same errors
      double sum = 0.0;
      results[i].result = closed_loop::run_trial(trials[i], [&](const closed_loop::TrialStep& s) {
        if (!success.success_step()) sum += std::abs(s.error);
        (void)success.update(s.error);
      });
      results[i].error_to_success = sum;
    }
  };
  std::vector<std::thread> pool;
  const unsigned n = jobs ? jobs : std::max(1u, std::thread::hardware_concurrency());
  for (unsigned j = 0; j < n; ++j) pool.emplace_back(worker);
  for (auto& t : pool) t.join();
  return results;
}

std::string median_iqr(std::vector<double> v, double never, int decimals) {
  const auto show = [&](double x) {
    if (x >= never) return std::string("never");
    char text[32];
    std::snprintf(text, sizeof text, "%.*f", decimals, x);
    return std::string(text);
  };
  return show(dsp::quantile(v, 0.5)) + " [" + show(dsp::quantile(v, 0.25)) + ", " + show(dsp::quantile(v, 0.75)) + "]";
}

// The thesis' chapter 5 (its figure 5.6): FCL against CLDL over eta =
// e^-3 .. e^2, time to the success condition and the total error, with the
// default two hidden layers and with the thesis' ten (of 10 neurons each);
// FCL also below e^-3, where it works in this world. Time is steps x 30 ms;
// "sum|E| to success" stops at the first success (the whole trial's for a
// trial that never succeeds, which counts as never in the time column).
void thesis_comparison(const ExperimentOptions& o) {
  struct Row {
    std::string label;
    RobotTrialOptions options;
  };
  std::vector<Row> rows;
  const std::string ten = "10,10,10,10,10,10,10,10,10,10";
  for (const auto& [depth, layers] : {std::pair{"2 hidden (11,11)", std::string("11,11")}, std::pair{"10 hidden (10 each)", ten}}) {
    for (const char* learner : {"fcl", "cldl"}) {
      const int lowest = std::string(learner) == "fcl" ? -16 : -6;  // half steps
      for (int h = lowest; h <= 4; ++h) {
        char label[80];
        std::snprintf(label, sizeof label, "%s, %s, eta e^%g", learner, depth, h / 2.0);
        rows.push_back({label, {.learner = learner, .layers = layers, .eta = std::exp(h / 2.0)}});
      }
    }
  }
  std::vector<closed_loop::TrialConfig> trials;
  for (const auto& r : rows) {
    for (unsigned s = 1; s <= o.seeds; ++s) {
      auto opt = r.options;
      opt.seed = s;
      opt.steps = o.steps;
      opt.noise = o.noise;
      trials.push_back(trial_config(opt));
    }
  }
  const auto results = run_all_timed(trials, o.jobs);
  const double step_seconds = datasets::LineWorldConfig{}.step_seconds;
  std::printf("\nThesis chapter 5: FCL vs CLDL (time to success in s, median [IQR]; never = not met or lost)\n"
              "  %-36s %7s %5s  %-24s %-24s %-24s %s\n",
              "", "success", "lost", "time to success / s", "sum|E| to success", "sum|E| whole trial",
              "sum|E| last 1000 steps");
  for (std::size_t r = 0; r < rows.size(); ++r) {
    std::vector<double> time, to_success, whole, last;
    std::size_t ok = 0, lost_count = 0;
    for (std::size_t k = r * o.seeds; k < (r + 1) * o.seeds; ++k) {
      const auto& t = results[k];
      const bool success = t.result.success_step && !t.result.lost;
      ok += success ? 1 : 0;
      lost_count += t.result.lost ? 1 : 0;
      time.push_back(success ? static_cast<double>(*t.result.success_step) * step_seconds : 1e12);
      // A lost trial ended early: its integrals count as worse than any.
      to_success.push_back(t.result.lost ? 1e300 : t.error_to_success);
      whole.push_back(t.result.lost ? 1e300 : t.result.error_integral);
      last.push_back(t.result.lost ? 1e300 : t.result.final_error_integral);
    }
    std::printf("  %-36s %4zu/%-2u %5zu  %-24s %-24s %-24s %s\n", rows[r].label.c_str(), ok, o.seeds, lost_count,
                median_iqr(time, 1e11, 1).c_str(), median_iqr(to_success, 1e299, 0).c_str(),
                median_iqr(whole, 1e299, 0).c_str(), median_iqr(last, 1e299, 0).c_str());
  }
  std::fflush(stdout);
}

int run_experiments(const ExperimentOptions& o) {
  std::printf("dnfkit robot experiments: C-loop world, %u seeds (weights and +-%g %% motor noise), %zu steps of 30 ms "
              "(about %.1f laps), hidden layers 11,11 unless swept, 3 outputs, gain 10\n",
              o.seeds, 100 * o.noise, o.steps, static_cast<double>(o.steps) / 850.0);
  const bool all = o.which == "all";
  if (all || o.which == "learners") {
    std::vector<Cell> cells{{"reflex only", {.learner = "none"}}};
    for (const char* l : kLearners) {
      const double eta = closed_loop::default_learning_rate(closed_loop::parse_learner(l));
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
  if (o.which == "thesis-fcl") thesis_comparison(o);  // 640 trials: not part of all
  return 0;
}

}  // namespace

Action add_robot_experiments_command(CLI::App& app) {
  auto o = std::make_shared<ExperimentOptions>();
  auto* cmd = app.add_subcommand("robot-experiments", "The thesis' closed-loop experiments in the headless world, as tables");
  cmd->add_option("--seeds", o->seeds, "Trials per cell (default 10)")->check(CLI::Range(1u, 1000u));
  cmd->add_option("--steps", o->steps, "Steps per trial (default 5000)")->check(CLI::Range(std::size_t{200}, std::size_t{1000000}));
  cmd->add_option("--noise", o->noise, "Motor noise (default 0.05: +-5 %)")->check(CLI::Range(0.0, 0.5));
  cmd->add_option("--which", o->which, "learners, depth, rates, all (these three) or thesis-fcl (FCL vs CLDL as in the thesis' chapter 5, about 3 min on two cores)")
      ->check(CLI::IsMember({"learners", "depth", "rates", "thesis-fcl", "all"}));
  cmd->add_option("-j,--jobs", o->jobs, "Threads (default: every core)");
  return [o] { return run_experiments(*o); };
}

}  // namespace dnfkit::tools
