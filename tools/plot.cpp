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

std::pair<double, double> padded(double lo, double hi) {
  if (!(lo < hi)) {
    const double d = std::abs(lo) > 0 ? 0.1 * std::abs(lo) : 1.0;
    return {lo - d, hi + d};
  }
  const double pad = 0.05 * (hi - lo);
  return {lo - pad, hi + pad};
}

// Colour map 0: white background, black axes, then the series colours.
constexpr PLINT kRed[] = {255, 0, 31, 214, 44, 148, 255, 23, 140};
constexpr PLINT kGreen[] = {255, 0, 119, 39, 160, 103, 127, 190, 86};
constexpr PLINT kBlue[] = {255, 0, 180, 40, 44, 189, 14, 207, 75};
constexpr PLINT kColours = 9;

void draw_panel(const PlotPanel& panel) {
  std::vector<PlotLine> lines;
  double xlo = std::numeric_limits<double>::infinity(), xhi = -xlo, ylo = xlo, yhi = -xlo;
  for (const auto& l : panel.lines) {
    // Cut to the x range first, so that a zoom keeps every sample.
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
    for (std::size_t i = 0; i < e.x.size(); ++i) {
      if (!std::isfinite(e.y[i]) || !std::isfinite(e.x[i])) continue;
      xlo = std::min(xlo, e.x[i]);
      xhi = std::max(xhi, e.x[i]);
      ylo = std::min(ylo, e.y[i]);
      yhi = std::max(yhi, e.y[i]);
    }
    lines.push_back(std::move(e));
  }
  if (!std::isfinite(xlo)) throw std::runtime_error("plot '" + panel.title + "': no finite point to draw");
  auto [x0, x1] = panel.x_range ? *panel.x_range : std::pair{xlo, xhi};
  if (!(x0 < x1)) std::tie(x0, x1) = padded(x0, x1);
  auto [y0, y1] = panel.y_range ? *panel.y_range : padded(ylo, yhi);
  if (panel.log_y && panel.y_range) {
    y0 = std::log10(panel.y_range->first);
    y1 = std::log10(panel.y_range->second);
  }
  pladv(0);
  plvpor(0.12, 0.96, 0.18, 0.86);
  plwind(x0, x1, y0, y1);
  plcol0(1);
  plbox("bcnst", 0.0, 0, panel.log_y ? "bcnstvl" : "bcnstv", 0.0, 0);
  pllab(panel.x_label.c_str(), panel.y_label.c_str(), panel.title.c_str());
  std::vector<PLINT> opts, colours, styles;
  std::vector<PLFLT> widths, scales;
  std::vector<PLINT> numbers;
  std::vector<const char*> texts, symbols;
  for (std::size_t k = 0; k < lines.size(); ++k) {
    const auto& l = lines[k];
    const PLINT colour = 2 + static_cast<PLINT>(k) % (kColours - 2);
    plcol0(colour);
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
    if (!l.label.empty()) {
      opts.push_back(l.markers ? PL_LEGEND_SYMBOL : PL_LEGEND_LINE);
      colours.push_back(colour);
      styles.push_back(1);
      widths.push_back(1.5);
      scales.push_back(1.0);
      numbers.push_back(1);
      texts.push_back(l.label.c_str());
      symbols.push_back("#(850)");
    }
  }
  if (!texts.empty()) {
    PLFLT legend_width = 0, legend_height = 0;
    const auto n = static_cast<PLINT>(texts.size());
    std::vector<PLINT> text_colours(texts.size(), 1);
    plcol0(1);
    pllegend(&legend_width, &legend_height, PL_LEGEND_BACKGROUND | PL_LEGEND_BOUNDING_BOX,
             PL_POSITION_TOP | PL_POSITION_RIGHT | PL_POSITION_INSIDE, 0.01, 0.01, 0.06, 0, 1, 1, 0, 0, n,
             opts.data(), 0.6, 0.7, 1.6, 0.0, text_colours.data(), texts.data(), nullptr, nullptr, nullptr, nullptr,
             colours.data(), styles.data(), widths.data(), colours.data(), scales.data(), numbers.data(),
             symbols.data());
  }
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

void render_one(const std::string& device, const std::filesystem::path& file, const std::vector<PlotPanel>& panels,
                const FigureLayout& layout) {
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
  plschr(0.0, rows > 2 || columns > 2 ? 0.75 : 0.9);
  plwidth(1.2);
  for (const auto& p : panels) draw_panel(p);
  plend1();
}

}  // namespace

std::vector<std::string> render_figure(const std::filesystem::path& stem, const std::vector<PlotPanel>& panels,
                                       const FigureLayout& layout) {
  static std::mutex plplot;
  std::lock_guard lock(plplot);
  if (panels.empty()) throw std::invalid_argument("plot " + stem.string() + ": no panels");
  std::vector<std::string> written;
  for (const auto& [device, extension] : {std::pair{"pngcairo", ".png"}, std::pair{"svgcairo", ".svg"}}) {
    auto file = stem;
    file += extension;
    render_one(device, file, panels, layout);
    if (!std::filesystem::exists(file) || std::filesystem::file_size(file) == 0) {
      throw std::runtime_error(file.string() + ": PLplot wrote nothing (is the " + std::string(device) +
                               " driver installed? Debian: plplot-driver-cairo)");
    }
    written.push_back(file.filename().string());
  }
  return written;
}

}  // namespace dnfkit::tools
