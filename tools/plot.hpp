#pragma once
// Figures with PLplot: each figure is written twice, STEM.png (cairo) and
// STEM.svg, from panels of lines or markers. PLplot keeps global state, so
// figures are drawn one at a time (a lock inside).

#include <filesystem>
#include <optional>
#include <span>
#include <string>
#include <utility>
#include <vector>

namespace dnfkit::tools {

struct PlotLine {
  std::vector<double> x, y;
  std::string label;
  bool markers = false;  ///< points instead of a line
};

/// An x interval drawn as a grey band behind the lines, with a label.
struct PlotShade {
  double from = 0, to = 0;
  std::string label;
};

struct PlotPanel {
  std::string title, x_label, y_label;
  std::vector<PlotLine> lines;
  bool log_y = false;  ///< y is drawn as log10 with 10^n labels (values must be > 0)
  std::optional<std::pair<double, double>> x_range, y_range;
  std::optional<PlotShade> shade;
  double x_tick = 0;  ///< step between labelled x ticks, without minor ticks; 0: PLplot's choice
};

/// The axes a panel was drawn with (y in data units, also when log_y).
struct PanelAxes {
  std::string title, x_label, y_label;
  std::pair<double, double> x, y;
  bool log_y = false;
  std::optional<std::pair<double, double>> shade;  ///< the shaded x interval, as drawn
};

struct FigureLayout {
  int columns = 1;  ///< panels side by side; rows follow
  int width = 1100, height = 800;
};

struct RenderedFigure {
  std::vector<std::string> files;  ///< png, svg (names, no folder)
  std::vector<PanelAxes> axes;     ///< one per panel
};

/// Writes stem.png and stem.svg.
RenderedFigure render_figure(const std::filesystem::path& stem, const std::vector<PlotPanel>& panels,
                             const FigureLayout& layout = {});

/// The interval from the `tail` quantile to the 1 - `tail` quantile of the
/// finite values: an axis range that a few spikes do not stretch. Throws
/// when there is no finite value.
std::pair<double, double> quantile_range(std::span<const double> values, double tail);

/// 5 % of the span added at each end (a span of zero is widened).
std::pair<double, double> padded(std::pair<double, double> range);

}  // namespace dnfkit::tools
