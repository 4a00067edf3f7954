#include "plot.hpp"

#include <plplot/plplot.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <mutex>
#include <stdexcept>

namespace dnfkit::tools {
namespace {

// Long traces are reduced to a min/max envelope per bucket: the picture is
// the same at figure resolution and the SVG stays small.
PlotLine envelope(const PlotLine& line, std::size_t buckets) {
  if (line.markers || line.x.size() <= 2 * buckets) return line;
  PlotLine out{{}, {}, line.label, false};
  const std::size_t n = line.x.size();
  for (std::size_t b = 0; b < buckets; ++b) {
    const std::size_t begin = b * n / buckets, end = (b + 1) * n / buckets;
    if (begin >= end) continue;
    const auto [lo, hi] = std::minmax_element(line.y.begin() + static_cast<std::ptrdiff_t>(begin),
                                              line.y.begin() + static_cast<std::ptrdiff_t>(end));
    const bool low_first = lo < hi;
    out.x.push_back(line.x[begin]);
    out.y.push_back(low_first ? *lo : *hi);
    out.x.push_back(line.x[end - 1]);
    out.y.push_back(low_first ? *hi : *lo);
  }
  return out;
}

// Colour map 0: white background, black axes, the series colours, then the
// grey of shaded intervals.
constexpr PLINT kRed[] = {255, 0, 31, 214, 44, 148, 255, 23, 140, 225};
constexpr PLINT kGreen[] = {255, 0, 119, 39, 160, 103, 127, 190, 86, 225};
constexpr PLINT kBlue[] = {255, 0, 180, 40, 44, 189, 14, 207, 75, 225};
constexpr PLINT kColours = 10, kFirstSeries = 2, kSeriesColours = 7, kShadeColour = 9;

// Margins around the axes box in character heights, so that tick labels,
// axis labels and the title fit in narrow panels as in wide ones (pllab
// puts the y label 5 heights left of the box, the x label 3.2 below).
constexpr double kMarginLeft = 7.0, kMarginRight = 1.5, kMarginBottom = 4.5, kMarginTop = 3.6;

struct Viewport {
  double width_mm = 0, height_mm = 0, char_mm = 0;
};

Viewport set_viewport() {
  PLFLT x0 = 0, x1 = 0, y0 = 0, y1 = 0, default_height = 0, char_height = 0;
  plgspa(&x0, &x1, &y0, &y1);
  plgchr(&default_height, &char_height);
  const double width = x1 - x0, height = y1 - y0;
  const auto fraction = [](double margin, double size) { return std::min(0.4, margin / size); };
  const double left = fraction(kMarginLeft * char_height, width), right = fraction(kMarginRight * char_height, width);
  const double bottom = fraction(kMarginBottom * char_height, height), top = fraction(kMarginTop * char_height, height);
  plvpor(left, 1.0 - right, bottom, 1.0 - top);
  return {width * (1.0 - left - right), height * (1.0 - bottom - top), char_height};
}

// The lines cut to the x range (so that a zoom keeps every sample), reduced
// to envelopes and, for log_y, taken to log10.
std::vector<PlotLine> visible_lines(const PlotPanel& panel) {
  std::vector<PlotLine> lines;
  for (const auto& l : panel.lines) {
    PlotLine visible{{}, {}, l.label, l.markers};
    for (std::size_t i = 0; i < l.x.size(); ++i) {
      if (panel.x_range && (l.x[i] < panel.x_range->first || l.x[i] > panel.x_range->second)) continue;
      visible.x.push_back(l.x[i]);
      visible.y.push_back(l.y[i]);
    }
    auto e = envelope(visible, 1500);
    if (panel.log_y) {
      for (double& v : e.y) v = v > 0 ? std::log10(v) : std::nan("");
    }
    lines.push_back(std::move(e));
  }
  return lines;
}

struct Window {
  double x0, x1, y0, y1;
};

// The panel's ranges where given, else the data's (y padded).
Window window_of(const PlotPanel& panel, const std::vector<PlotLine>& lines) {
  double xlo = std::numeric_limits<double>::infinity(), xhi = -xlo, ylo = xlo, yhi = -xlo;
  for (const auto& l : lines) {
    for (std::size_t i = 0; i < l.x.size(); ++i) {
      if (!std::isfinite(l.y[i]) || !std::isfinite(l.x[i])) continue;
      xlo = std::min(xlo, l.x[i]);
      xhi = std::max(xhi, l.x[i]);
      ylo = std::min(ylo, l.y[i]);
      yhi = std::max(yhi, l.y[i]);
    }
  }
  if (!std::isfinite(xlo)) throw std::runtime_error("plot '" + panel.title + "': no finite point to draw");
  auto [x0, x1] = panel.x_range ? *panel.x_range : std::pair{xlo, xhi};
  if (!(x0 < x1)) std::tie(x0, x1) = padded({x0, x1});
  auto [y0, y1] = panel.y_range ? *panel.y_range : padded({ylo, yhi});
  if (panel.log_y && panel.y_range) {
    y0 = std::log10(panel.y_range->first);
    y1 = std::log10(panel.y_range->second);
  }
  return {x0, x1, y0, y1};
}

std::optional<std::pair<double, double>> draw_shade(const PlotShade& shade, const Window& w) {
  const double from = std::clamp(shade.from, w.x0, w.x1), to = std::clamp(shade.to, w.x0, w.x1);
  if (!(from < to)) return std::nullopt;
  PLFLT xs[] = {from, to, to, from}, ys[] = {w.y0, w.y0, w.y1, w.y1};
  plcol0(kShadeColour);
  plfill(4, xs, ys);
  plcol0(1);
  // Above the box, where it covers no data.
  plmtex("t", 0.5, (from - w.x0) / (w.x1 - w.x0), 0.0, shade.label.c_str());
  return std::pair{from, to};
}

void draw_line(const PlotLine& l) {
  // Draw the finite runs only: a NaN must not become a line to nowhere.
  std::vector<PLFLT> xs, ys;
  const auto flush = [&] {
    if (l.markers) {
      if (!xs.empty()) plstring(static_cast<PLINT>(xs.size()), xs.data(), ys.data(), "#(850)");
    } else if (xs.size() > 1) {
      plline(static_cast<PLINT>(xs.size()), xs.data(), ys.data());
    }
    xs.clear();
    ys.clear();
  };
  for (std::size_t i = 0; i < l.x.size(); ++i) {
    if (!std::isfinite(l.y[i])) {
      flush();
      continue;
    }
    xs.push_back(l.x[i]);
    ys.push_back(l.y[i]);
  }
  flush();
}

// The corner of the box whose legend-sized area covers the fewest points
// of the lines (segments sampled, so that a line crossing it counts).
PLINT legend_corner(const std::vector<PlotLine>& lines, const Window& w, const Viewport& v, std::size_t entries,
                    std::size_t longest_label) {
  // Generous estimates of the legend's size: a point just outside it
  // still crowds it.
  const double width = std::min(0.6, 0.1 + (3.0 + 0.7 * static_cast<double>(longest_label)) * v.char_mm / v.width_mm);
  const double height = std::min(0.8, (1.8 * static_cast<double>(entries) + 2.0) * v.char_mm / v.height_mm);
  constexpr PLINT kCorners[] = {PL_POSITION_TOP | PL_POSITION_RIGHT, PL_POSITION_TOP | PL_POSITION_LEFT,
                                PL_POSITION_BOTTOM | PL_POSITION_RIGHT, PL_POSITION_BOTTOM | PL_POSITION_LEFT};
  std::size_t counts[4] = {};
  const auto count = [&](double x, double y) {
    const double u = (x - w.x0) / (w.x1 - w.x0), t = (y - w.y0) / (w.y1 - w.y0);
    const bool right = u > 1.0 - width, left = u < width, top = t > 1.0 - height, bottom = t < height;
    counts[0] += top && right;
    counts[1] += top && left;
    counts[2] += bottom && right;
    counts[3] += bottom && left;
  };
  for (const auto& l : lines) {
    for (std::size_t i = 0; i < l.x.size(); ++i) {
      if (!std::isfinite(l.y[i])) continue;
      count(l.x[i], l.y[i]);
      if (l.markers || i + 1 == l.x.size() || !std::isfinite(l.y[i + 1])) continue;
      for (int k = 1; k < 8; ++k) {
        const double f = k / 8.0;
        count(l.x[i] + f * (l.x[i + 1] - l.x[i]), l.y[i] + f * (l.y[i + 1] - l.y[i]));
      }
    }
  }
  return kCorners[std::min_element(std::begin(counts), std::end(counts)) - std::begin(counts)];
}

void draw_legend(const std::vector<PlotLine>& lines, const Window& w, const Viewport& v) {
  std::vector<PLINT> opts, colours, styles, numbers;
  std::vector<PLFLT> widths, scales;
  std::vector<const char*> texts, symbols;
  std::size_t longest = 0;
  for (std::size_t k = 0; k < lines.size(); ++k) {
    if (lines[k].label.empty()) continue;
    opts.push_back(lines[k].markers ? PL_LEGEND_SYMBOL : PL_LEGEND_LINE);
    colours.push_back(kFirstSeries + static_cast<PLINT>(k) % kSeriesColours);
    styles.push_back(1);
    widths.push_back(1.5);
    scales.push_back(1.0);
    numbers.push_back(1);
    texts.push_back(lines[k].label.c_str());
    symbols.push_back("#(850)");
    longest = std::max(longest, lines[k].label.size());
  }
  if (texts.empty()) return;
  PLFLT legend_width = 0, legend_height = 0;
  const auto n = static_cast<PLINT>(texts.size());
  std::vector<PLINT> text_colours(texts.size(), 1);
  plcol0(1);
  pllegend(&legend_width, &legend_height, PL_LEGEND_BACKGROUND | PL_LEGEND_BOUNDING_BOX,
           legend_corner(lines, w, v, texts.size(), longest) | PL_POSITION_INSIDE, 0.01, 0.01, 0.06, 0, 1, 1, 0, 0, n,
           opts.data(), 0.6, 0.7, 1.6, 0.0, text_colours.data(), texts.data(), nullptr, nullptr, nullptr, nullptr,
           colours.data(), styles.data(), widths.data(), colours.data(), scales.data(), numbers.data(),
           symbols.data());
}

PanelAxes draw_panel(const PlotPanel& panel) {
  const auto lines = visible_lines(panel);
  const Window w = window_of(panel, lines);
  pladv(0);
  const Viewport viewport = set_viewport();
  plwind(w.x0, w.x1, w.y0, w.y1);
  const auto shaded = panel.shade ? draw_shade(*panel.shade, w) : std::nullopt;
  plcol0(1);
  plbox(panel.x_tick > 0 ? "bcnt" : "bcnst", panel.x_tick, 0, panel.log_y ? "bcnstvl" : "bcnstv", 0.0, 0);
  pllab(panel.x_label.c_str(), panel.y_label.c_str(), panel.title.c_str());
  for (std::size_t k = 0; k < lines.size(); ++k) {
    plcol0(kFirstSeries + static_cast<PLINT>(k) % kSeriesColours);
    draw_line(lines[k]);
  }
  draw_legend(lines, w, viewport);
  const auto data_y = [&](double y) { return panel.log_y ? std::pow(10.0, y) : y; };
  return {panel.title, panel.x_label, panel.y_label, {w.x0, w.x1}, {data_y(w.y0), data_y(w.y1)}, panel.log_y, shaded};
}

// PLplot asks on the terminal for a device it does not know; refuse first.
void require_device(const std::string& device) {
  const char** menu = nullptr;
  const char** names = nullptr;
  int count = 64;
  std::vector<const char*> menu_storage(64), name_storage(64);
  menu = menu_storage.data();
  names = name_storage.data();
  plgFileDevs(&menu, &names, &count);
  for (int i = 0; i < count; ++i) {
    if (names[i] && device == names[i]) return;
  }
  throw std::runtime_error("PLplot has no '" + device + "' output driver (Debian: plplot-driver-cairo for PNG)");
}

std::vector<PanelAxes> render_one(const std::string& device, const std::filesystem::path& file,
                                  const std::vector<PlotPanel>& panels, const FigureLayout& layout) {
  require_device(device);
  PLINT stream = 0;
  plmkstrm(&stream);
  if (stream < 0) throw std::runtime_error("PLplot: no free plot stream");
  plsdev(device.c_str());
  plsfnam(file.c_str());
  plscmap0(kRed, kGreen, kBlue, kColours);
  const std::string geometry = std::to_string(layout.width) + "x" + std::to_string(layout.height);
  plsetopt("geometry", geometry.c_str());
  const int columns = std::max(1, layout.columns);
  const int rows = (static_cast<int>(panels.size()) + columns - 1) / columns;
  plssub(columns, rows);
  plinit();
  plschr(0.0, columns > 2 ? 0.75 : 0.9);
  plwidth(1.2);
  std::vector<PanelAxes> axes;
  for (const auto& p : panels) axes.push_back(draw_panel(p));
  plend1();
  return axes;
}

}  // namespace

RenderedFigure render_figure(const std::filesystem::path& stem, const std::vector<PlotPanel>& panels,
                             const FigureLayout& layout) {
  static std::mutex plplot;
  std::lock_guard lock(plplot);
  if (panels.empty()) throw std::invalid_argument("plot " + stem.string() + ": no panels");
  RenderedFigure written;
  for (const auto& [device, extension] : {std::pair{"pngcairo", ".png"}, std::pair{"svgcairo", ".svg"}}) {
    auto file = stem;
    file += extension;
    written.axes = render_one(device, file, panels, layout);
    if (!std::filesystem::exists(file) || std::filesystem::file_size(file) == 0) {
      throw std::runtime_error(file.string() + ": PLplot wrote nothing (is the " + std::string(device) +
                               " driver installed? Debian: plplot-driver-cairo)");
    }
    written.files.push_back(file.filename().string());
  }
  return written;
}

std::pair<double, double> quantile_range(std::span<const double> values, double tail) {
  std::vector<double> finite;
  finite.reserve(values.size());
  for (const double v : values) {
    if (std::isfinite(v)) finite.push_back(v);
  }
  if (finite.empty()) throw std::invalid_argument("quantile_range: no finite value");
  const auto at = [&](double q) {
    const auto k = static_cast<std::size_t>(std::lround(q * static_cast<double>(finite.size() - 1)));
    std::nth_element(finite.begin(), finite.begin() + static_cast<std::ptrdiff_t>(k), finite.end());
    return finite[k];
  };
  const double lo = at(tail);
  return {lo, at(1.0 - tail)};
}

std::pair<double, double> padded(std::pair<double, double> range) {
  const auto [lo, hi] = range;
  if (!(lo < hi)) {
    const double d = std::abs(lo) > 0 ? 0.1 * std::abs(lo) : 1.0;
    return {lo - d, hi + d};
  }
  const double pad = 0.05 * (hi - lo);
  return {lo - pad, hi + pad};
}

}  // namespace dnfkit::tools
