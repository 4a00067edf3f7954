#pragma once
// Figures with PLplot: each figure is written twice, STEM.png (cairo) and
// STEM.svg, from panels of lines or markers. PLplot keeps global state, so
// figures are drawn one at a time (a lock inside).

#include <filesystem>
#include <optional>
#include <string>
#include <utility>
#include <vector>

namespace dnfkit::tools {

struct PlotLine {
  std::vector<double> x, y;
  std::string label;
  bool markers = false;  ///< points instead of a line
};

struct PlotPanel {
  std::string title, x_label, y_label;
  std::vector<PlotLine> lines;
  bool log_y = false;  ///< y is drawn as log10 with 10^n labels (values must be > 0)
  std::optional<std::pair<double, double>> x_range, y_range;
};

struct FigureLayout {
  int columns = 1;  ///< panels side by side; rows follow
  int width = 1100, height = 800;
};

/// Writes stem.png and stem.svg; returns their file names (no folder).
std::vector<std::string> render_figure(const std::filesystem::path& stem, const std::vector<PlotPanel>& panels,
                                       const FigureLayout& layout = {});

}  // namespace dnfkit::tools
