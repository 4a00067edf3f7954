#pragma once
// Sub-commands of the dnfkit tool. Each registers its options on the app and
// returns the action to run when it was chosen.

#include <CLI/CLI.hpp>

#include <functional>

namespace dnfkit::tools {

using Action = std::function<int()>;

/// Where the commands that read the shared recordings look by default: the
/// project's sibling folder, relative to where dnfkit runs (the project root).
inline constexpr const char* kSharedDatasets = "../shared/datasets";

Action add_demo_command(CLI::App& app);
Action add_clean_command(CLI::App& app);
Action add_bids_command(CLI::App& app);
Action add_sim_command(CLI::App& app);
Action add_quality_command(CLI::App& app);
Action add_psd_command(CLI::App& app);
Action add_p300_command(CLI::App& app);
Action add_snr_command(CLI::App& app);
Action add_report_command(CLI::App& app);
Action add_p300_benchmark_command(CLI::App& app);
Action add_robot_command(CLI::App& app);
Action add_robot_experiments_command(CLI::App& app);
Action add_lsl_command(CLI::App& app);

}  // namespace dnfkit::tools
