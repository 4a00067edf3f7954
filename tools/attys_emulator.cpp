// attys-emulator: an Attys amplifier on a pseudo-terminal, for running and
// testing dnfkitd without hardware. Plays a simulated recording (ring model)
// or a recording file at real-time pace; injects faults on request.

#include <signal.h>
#include <time.h>

#include <CLI/CLI.hpp>
#include <atomic>
#include <cstdio>
#include <iostream>
#include <thread>

#include "dnfkit/datasets/simulator.hpp"
#include "dnfkit/io/attys_emulator.hpp"
#include "dnfkit/io/recording.hpp"

namespace {
std::atomic<bool> stop_requested{false};
void on_signal(int) { stop_requested = true; }
}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"attys-emulator: the device side of the Attys protocol on a pty"};
  std::string link, file, emit_log;
  double fs = 250, seconds = 120, duration = 0;
  std::size_t signal_column = 2, reference_column = 3, trigger_column = 4;
  std::uint64_t seed = 1;
  bool fresh_timestamp = false;
  dnfkit::io::AttysFaults faults;
  double stall_at = -1, disconnect_at = -1, late_at = -1;
  app.add_option("--link", link, "Symlink to keep pointing at the pty (give the daemon this path)")->required();
  app.add_option("--file", file, "Play this recording (volts) instead of a simulation")->check(CLI::ExistingFile);
  app.add_option("--signal-column", signal_column, "1-based signal column of --file (default 2)");
  app.add_option("--reference-column", reference_column, "1-based reference column of --file (default 3)");
  app.add_option("--trigger-column", trigger_column, "1-based trigger column of --file, played on DIN0 (default 4; 0 none)");
  app.add_option("--fs", fs, "Rate of the simulated signal in Hz (set the daemon to the same)");
  app.add_option("--seconds", seconds, "Length of the simulated signal (it repeats)");
  app.add_option("--seed", seed, "Seed of the simulation and of the faults");
  app.add_option("--duration", duration, "Stop after this many seconds (default: run until SIGINT/SIGTERM)");
  app.add_option("--drop", faults.drop, "Probability of dropping a line");
  app.add_option("--truncate", faults.truncate, "Probability of truncating a line");
  app.add_option("--lf-only", faults.lf_only, "Probability of ending a line with LF only");
  app.add_option("--garbage", faults.garbage, "Probability of garbage bytes before a line");
  app.add_option("--stall-at", stall_at, "Stop sending at this time (s) ...");
  app.add_option("--stall-seconds", faults.stall_seconds, "... for this long (default 3)");
  app.add_option("--disconnect-at", disconnect_at, "Close the pty at this time (s), reopen a new one");
  app.add_option("--late-at", late_at, "Hold lines back from this time (s) ...");
  app.add_option("--late-seconds", faults.late_seconds, "... for this long, then send them at once (default 1.5)");
  app.add_option("--emit-log", emit_log, "Write 'sample<TAB>CLOCK_MONOTONIC ns' for each line that sets DIN0 (latency)");
  app.add_flag("--fresh-500hz-timestamp", fresh_timestamp, "Update the 500 Hz timestamp byte (the firmware does not)");
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  }
  try {
    faults.seed = seed;
    if (stall_at >= 0) faults.stall_at = stall_at;
    if (disconnect_at >= 0) faults.disconnect_at = disconnect_at;
    if (late_at >= 0) faults.late_at = late_at;
    std::vector<double> ch1, ch2, din;
    if (!file.empty()) {
      const auto r = dnfkit::io::read_recording(file);
      const auto column = [&](std::size_t c) -> const std::vector<double>& {
        if (c < 1 || c > r.channels.size()) throw std::runtime_error(file + ": no column " + std::to_string(c));
        return r.channels[c - 1];
      };
      ch1 = column(signal_column);
      ch2 = column(reference_column);
      if (trigger_column > 0) din = column(trigger_column);
    } else {
      const auto sim = dnfkit::datasets::simulate({.fs = fs, .seconds = seconds, .seed = seed});
      ch1 = sim.inner;
      ch2 = sim.outer;
      din = sim.trigger;
    }
    const std::size_t n = ch1.size();
    std::FILE* emits = emit_log.empty() ? nullptr : std::fopen(emit_log.c_str(), "w");
    if (!emit_log.empty() && !emits) throw std::runtime_error(emit_log + ": cannot create");
    dnfkit::io::AttysEmulator emulator({
        .signal = [&](std::uint64_t k) { return std::pair{ch1[k % n], ch2[k % n]}; },
        .din = [&](std::uint64_t k) { return din.empty() ? 0 : (din[k % n] > 0.5 ? 1 : 0); },
        .link = link,
        .stale_500hz_timestamp = !fresh_timestamp,
        .faults = faults,
        .on_emit = [&](std::uint64_t k) {
          if (!emits || din.empty() || !(din[k % n] > 0.5)) return;
          timespec t{};
          ::clock_gettime(CLOCK_MONOTONIC, &t);
          std::fprintf(emits, "%llu\t%lld\n", static_cast<unsigned long long>(k),
                       static_cast<long long>(t.tv_sec) * 1000000000LL + t.tv_nsec);
          std::fflush(emits);
        }});
    const auto pty = emulator.open();
    std::printf("attys-emulator: %s -> %s, playing %s (%zu samples)\n", link.c_str(), pty.c_str(),
                file.empty() ? "a simulation" : file.c_str(), n);
    std::fflush(stdout);
    ::signal(SIGINT, on_signal);
    ::signal(SIGTERM, on_signal);
    std::jthread device([&](std::stop_token s) { emulator.run(s); });
    const auto start = std::chrono::steady_clock::now();
    while (!stop_requested) {
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
      if (duration > 0 && std::chrono::steady_clock::now() - start > std::chrono::duration<double>(duration)) break;
    }
    device.request_stop();
    device.join();
    if (emits) std::fclose(emits);
    const auto& c = emulator.counters();
    std::printf("attys-emulator: %llu lines, %llu dropped, %llu truncated, %llu LF only, %llu garbage, %llu commands\n",
                static_cast<unsigned long long>(c.lines), static_cast<unsigned long long>(c.dropped),
                static_cast<unsigned long long>(c.truncated), static_cast<unsigned long long>(c.lf_only),
                static_cast<unsigned long long>(c.garbage), static_cast<unsigned long long>(c.commands));
    return 0;
  } catch (const std::exception& e) {
    std::cerr << "attys-emulator: error: " << e.what() << '\n';
    return 1;
  }
}
