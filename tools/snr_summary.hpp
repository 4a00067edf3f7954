#pragma once
// The DNF paper's SNR table over several recordings: per recording the
// SNR (thesis eq. 7.19) of each output column and its improvement over the
// first column (the unfiltered signal); over recordings the mean +- sd of
// the improvements and paired tests (Wilcoxon signed-rank, paired t).

#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "dnfkit/dsp/evoked.hpp"
#include "dnfkit/dsp/stats.hpp"

namespace dnfkit::tools {

struct SnrRecording {
  std::string name;
  std::vector<dsp::PaperSnr> columns;  ///< one per column name, same order
};

struct SnrComparison {
  std::string a, b;  ///< SNR of a vs SNR of b, paired over recordings
  std::optional<dsp::PairedTest> wilcoxon, t;  ///< empty with fewer than two recordings
  std::string why_not;                         ///< when a test could not be done
};

struct SnrSummary {
  std::vector<std::string> columns;  ///< columns[0] is the baseline ("inner")
  std::vector<SnrRecording> recordings;
  dsp::PaperSnrConfig config;
  /// improvement[c][r] = SNR(column c) - SNR(column 0) of recording r.
  std::vector<std::vector<double>> improvement;
  std::vector<SnrComparison> comparisons;
};

/// Each later column against the first, then each pair of later columns.
SnrSummary summarise_snr(std::vector<std::string> columns, std::vector<SnrRecording> recordings,
                         const dsp::PaperSnrConfig& config);

std::string snr_text(const SnrSummary& s);
nlohmann::json snr_json(const SnrSummary& s);

}  // namespace dnfkit::tools
