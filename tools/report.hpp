#pragma once
// The report folder: PNG and SVG figures (PLplot) and an index.html that
// shows them with the numbers, for one or more cleaned recordings.

#include <filesystem>
#include <string>
#include <vector>

#include "dnfkit/pipeline/chain.hpp"

namespace dnfkit::tools {

struct ReportRecording {
  std::string name;
  io::Recording output;  ///< columns as CleanedRecording::output (signal, reference, remover, dnf, lms, laplace, trigger)
  std::vector<double> distance_times;          ///< empty: no weight-distance figure
  std::vector<std::vector<double>> distances;  ///< [layer][time]
};

struct ReportOptions {
  std::string title = "dnfkit report";
  double start = 0.0;  ///< s skipped by the SNR, PSD and P300 (learning)
  double band_low = 5.0, band_high = 125.0;
  std::string extra_html;  ///< a section placed after the SNR table (already HTML)
};

/// Renders into a fresh folder beside `folder` and renames it into place:
/// an existing `folder` must be empty or an earlier dnfkit report.
void write_report(const std::filesystem::path& folder, const std::vector<ReportRecording>& recordings,
                  const ReportOptions& options);

}  // namespace dnfkit::tools
