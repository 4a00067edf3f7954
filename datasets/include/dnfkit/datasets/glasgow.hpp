#pragma once
// The public Glasgow data set of the DNF paper, one folder per participant:
//   rawp300.tsv      P300 session at 250 Hz: inner, outer, trigger
//                    (columns 1, 2, 3)
//   <task>.tsv       e.g. jawclench.tsv, at 500 Hz in the Attys-scope layout:
//                    inner and outer electrode in columns 8 and 9
// This loader reads them (through io/table.hpp) into one shape; the writer
// produces files in the same layout from simulations, for tests and demos.

#include <filesystem>
#include <string>
#include <vector>

#include "dnfkit/datasets/simulator.hpp"

namespace dnfkit::datasets {

struct GlasgowRecording {
  double fs = 0;
  std::vector<double> inner, outer, trigger;  ///< trigger all 0 for tasks without one
};

/// task "p300" reads rawp300.tsv; any other name reads <task>.tsv.
GlasgowRecording load_glasgow(const std::filesystem::path& participant, const std::string& task);

/// The tasks present in a participant folder ("p300" for rawp300.tsv).
std::vector<std::string> glasgow_tasks(const std::filesystem::path& participant);

/// Writes `recording` as <task>.tsv (or rawp300.tsv for "p300") in the
/// layout above. The sampling rate must match the task's (250 / 500 Hz).
void write_glasgow(const std::filesystem::path& participant, const std::string& task, const SimRecording& recording);

}  // namespace dnfkit::datasets
