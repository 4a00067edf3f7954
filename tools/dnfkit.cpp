// dnfkit: command-line front end. Parses arguments, runs one sub-command,
// and turns errors into a message "dnfkit: error: ..." and an exit code: 2
// for bad usage (a flag, its value), 1 for everything else (bad data).

#include <exception>
#include <iostream>
#include <vector>

#include "commands.hpp"
#include "dnfkit/dnf/kernels.hpp"

namespace {

constexpr int kUsageError = 2;

// Every sub-command's values: CLI11 reads an empty value as 0 (--delay ""
// as --delay 0) or as nothing given (report --channel ""), and a negative
// one for a whole number modulo 2^64 (--warmup -1 as 2^64 - 1).
void refuse_empty_and_negative_values(CLI::App& command) {
  const CLI::Validator not_empty([](std::string& v) { return v.empty() ? std::string("an empty value") : std::string(); }, "");
  const CLI::Validator not_negative(
      [](std::string& v) { return v.starts_with('-') ? v + ": expected a whole number >= 0" : std::string(); }, "");
  for (auto* option : command.get_options()) {
    if (option->get_type_size() == 0) continue;  // a flag
    option->check(not_empty);
    if (option->get_type_name().starts_with("UINT")) option->check(not_negative);
  }
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"dnfkit: streaming noise cancellation for EEG (Deep Neuronal Filter, LMS, Laplace)"};
  app.require_subcommand(1);
  app.set_version_flag("--version", "dnfkit " DNFKIT_VERSION);
  // Set before the sub-commands are added: they copy it.
  app.failure_message([](const CLI::App* a, const CLI::Error& e) { return "dnfkit: error: " + CLI::FailureMessage::simple(a, e); });
  std::vector<std::pair<CLI::App*, dnfkit::tools::Action>> commands;
  const auto register_command = [&](auto add) {
    const auto before = app.get_subcommands({}).size();
    auto action = add(app);
    auto* command = app.get_subcommands({}).at(before);
    refuse_empty_and_negative_values(*command);
    commands.emplace_back(command, std::move(action));
  };
  register_command(dnfkit::tools::add_clean_command);
  register_command(dnfkit::tools::add_bids_command);
  register_command(dnfkit::tools::add_sim_command);
  register_command(dnfkit::tools::add_quality_command);
  register_command(dnfkit::tools::add_demo_command);
  register_command(dnfkit::tools::add_psd_command);
  register_command(dnfkit::tools::add_p300_command);
  register_command(dnfkit::tools::add_snr_command);
  register_command(dnfkit::tools::add_report_command);
  register_command(dnfkit::tools::add_p300_benchmark_command);
  register_command(dnfkit::tools::add_robot_command);
  register_command(dnfkit::tools::add_robot_experiments_command);
  register_command(dnfkit::tools::add_lsl_command);

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int code = app.exit(e);  // 0: --help, --version, --list-keys
    return code == 0 ? 0 : kUsageError;
  } catch (const std::exception& e) {
    // A flag's own check (a chain setting's schema) throws as it is parsed.
    std::cerr << "dnfkit: error: " << e.what() << '\n';
    return kUsageError;
  }
  try {
    (void)dnfkit::dnf::kernels::active_isa();  // a bad DNFKIT_ISA is an error before any work
    for (auto& [sub, action] : commands) {
      if (sub->parsed()) return action();
    }
  } catch (const CLI::Error& e) {  // bad usage a command finds after parsing
    std::cerr << "dnfkit: error: " << e.what() << '\n';
    return kUsageError;
  } catch (const std::exception& e) {
    std::cerr << "dnfkit: error: " << e.what() << '\n';
    return 1;
  }
  return 1;
}
