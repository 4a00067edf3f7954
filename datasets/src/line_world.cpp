#include "dnfkit/datasets/line_world.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <stdexcept>

#include "dnfkit/dsp/format.hpp"

namespace dnfkit::datasets {
namespace {

constexpr double kWorld = 250.0;       // cm
constexpr double kCell = 0.25;         // cm per raster cell
constexpr std::size_t kCells = 1000;   // kWorld / kCell
constexpr double kPi = std::numbers::pi;

using Path = std::vector<std::pair<double, double>>;

void arc(Path& p, double cx, double cy, double r, double from, double to) {
  const auto n = static_cast<std::size_t>(std::ceil(std::abs(to - from) * r / 0.5));
  for (std::size_t i = 0; i < n; ++i) {
    const double a = from + (to - from) * static_cast<double>(i) / static_cast<double>(n);
    p.emplace_back(cx + r * std::cos(a), cy + r * std::sin(a));
  }
}

// Closed centre lines, sampled every 0.5 cm, counter-clockwise where it
// applies; the first point is where the robot starts.
Path make_track(Track t) {
  Path p;
  const double c = kWorld / 2;
  switch (t) {
    case Track::c_loop: {
      // Outer arc (radius 85) from 45 to 315 degrees, a cap of radius 15,
      // the inner arc (radius 55) back, a cap to the start: about 750 cm.
      const double outer = 85, inner = 55, cap = (outer - inner) / 2, mid = (outer + inner) / 2;
      const double a0 = kPi / 4, a1 = 7 * kPi / 4;
      arc(p, c, c, outer, a0, a1);
      arc(p, c + mid * std::cos(a1), c + mid * std::sin(a1), cap, a1, a1 + kPi);
      arc(p, c, c, inner, a1, a0);
      arc(p, c + mid * std::cos(a0), c + mid * std::sin(a0), cap, a0 + kPi, a0 + 2 * kPi);
      break;
    }
    case Track::figure_eight: {
      // Lemniscate of Gerono: x = A sin s, y = B sin s cos s; crosses at the centre.
      const double a = 100, b = 90;
      const std::size_t n = 2400;
      for (std::size_t i = 0; i < n; ++i) {
        const double s = 2 * kPi * static_cast<double>(i) / static_cast<double>(n) + kPi / 2;
        p.emplace_back(c + a * std::sin(s), c + b * std::sin(s) * std::cos(s));
      }
      break;
    }
    case Track::circle: arc(p, c, c, 80, 0, 2 * kPi); break;
  }
  return p;
}

double sigmoid(double v) { return 1.0 / (1.0 + std::exp(-v)); }

}  // namespace

Track parse_track(const std::string& name) {
  if (name == "c-loop" || name == "c_loop") return Track::c_loop;
  if (name == "figure-eight" || name == "figure_eight") return Track::figure_eight;
  if (name == "circle") return Track::circle;
  throw std::invalid_argument("unknown track '" + name + "' (expected c-loop, figure-eight or circle)");
}

void LineWorldConfig::validate() const {
  using dsp::format_number;
  const auto positive = [](double v, const char* what) {
    if (!(v > 0) || !std::isfinite(v)) throw std::invalid_argument(std::string("line world: ") + what + " must be positive");
  };
  positive(path_width, "path width");
  positive(wheelbase, "wheelbase");
  positive(step_seconds, "step length");
  positive(sensor_ahead, "sensor distance");
  positive(sensor_spacing, "sensor spacing");
  if (!std::isfinite(base_speed)) throw std::invalid_argument("line world: base speed must be finite");
  if (substeps < 1) throw std::invalid_argument("line world: needs at least one sub-step");
  if (!(motor_noise >= 0 && motor_noise < 1)) {
    throw std::invalid_argument("line world: motor noise " + format_number(motor_noise) + " must be in [0, 1)");
  }
  if (rows.empty() || sensors_per_row == 0) throw std::invalid_argument("line world: needs look-ahead sensors");
  if (predictors == PredictorMode::pairs && sensors_per_row % 2 != 0) {
    throw std::invalid_argument("line world: pairs need an even number of sensors per row");
  }
}

LineWorld::LineWorld(const LineWorldConfig& config) : config_(config), noise_(config.seed) {
  config_.validate();
  path_ = make_track(config_.track);
  for (std::size_t i = 0; i < path_.size(); ++i) {
    const auto& [x0, y0] = path_[i];
    const auto& [x1, y1] = path_[(i + 1) % path_.size()];
    length_ += std::hypot(x1 - x0, y1 - y0);
  }
  // Paint the path (grey 0) on white (1), then blur once with the sensors'
  // Gaussian (sd 0.5 cm over the 2 x 2 cm patch) so that a reading is one
  // bilinear lookup.
  std::vector<float> grey(kCells * kCells, 1.0f);
  const double half = config_.path_width / 2;
  const auto reach = static_cast<long>(std::ceil(half / kCell)) + 1;
  for (std::size_t i = 0; i < path_.size(); ++i) {
    const auto& [ax, ay] = path_[i];
    const auto& [bx, by] = path_[(i + 1) % path_.size()];
    const long cx = std::lround(ax / kCell), cy = std::lround(ay / kCell);
    for (long gy = cy - reach; gy <= cy + reach; ++gy) {
      for (long gx = cx - reach; gx <= cx + reach; ++gx) {
        if (gx < 0 || gy < 0 || gx >= static_cast<long>(kCells) || gy >= static_cast<long>(kCells)) continue;
        const double px = static_cast<double>(gx) * kCell, py = static_cast<double>(gy) * kCell;
        const double dx = bx - ax, dy = by - ay, len2 = dx * dx + dy * dy;
        const double t = len2 > 0 ? std::clamp(((px - ax) * dx + (py - ay) * dy) / len2, 0.0, 1.0) : 0.0;
        if (std::hypot(px - ax - t * dx, py - ay - t * dy) <= half) {
          grey[static_cast<std::size_t>(gy) * kCells + static_cast<std::size_t>(gx)] = 0.0f;
        }
      }
    }
  }
  constexpr int kTaps = 4;  // +-1 cm in 0.25 cm cells
  double kernel[2 * kTaps + 1], total = 0;
  for (int k = -kTaps; k <= kTaps; ++k) {
    const double d = k * kCell;
    kernel[k + kTaps] = std::exp(-0.5 * d * d / (0.5 * 0.5));
    total += kernel[k + kTaps];
  }
  for (double& k : kernel) k /= total;
  const auto blur = [&](const std::vector<float>& in, bool along_x) {
    std::vector<float> out(in.size());
    for (std::size_t y = 0; y < kCells; ++y) {
      for (std::size_t x = 0; x < kCells; ++x) {
        double s = 0;
        for (int k = -kTaps; k <= kTaps; ++k) {
          const long xx = static_cast<long>(x) + (along_x ? k : 0), yy = static_cast<long>(y) + (along_x ? 0 : k);
          // Off the floor is white.
          const bool inside = xx >= 0 && yy >= 0 && xx < static_cast<long>(kCells) && yy < static_cast<long>(kCells);
          s += kernel[k + kTaps] *
               (inside ? static_cast<double>(in[static_cast<std::size_t>(yy) * kCells + static_cast<std::size_t>(xx)]) : 1.0);
        }
        out[y * kCells + x] = static_cast<float>(s);
      }
    }
    return out;
  };
  floor_ = blur(blur(grey, true), false);

  // Start on the path at its first point, heading along it.
  const auto& [x0, y0] = path_[0];
  const auto& [x1, y1] = path_[1];
  pose_ = {x0, y0, std::atan2(y1 - y0, x1 - x0)};
  left_ = right_ = config_.base_speed;
}

double LineWorld::grey_at(double x, double y) const {
  const double gx = x / kCell, gy = y / kCell;
  if (!(gx >= 0 && gy >= 0 && gx < static_cast<double>(kCells - 1) && gy < static_cast<double>(kCells - 1))) return 1.0;
  const auto ix = static_cast<std::size_t>(gx), iy = static_cast<std::size_t>(gy);
  const double fx = gx - static_cast<double>(ix), fy = gy - static_cast<double>(iy);
  const auto at = [&](std::size_t xx, std::size_t yy) { return static_cast<double>(floor_[yy * kCells + xx]); };
  return (1 - fy) * ((1 - fx) * at(ix, iy) + fx * at(ix + 1, iy)) + fy * ((1 - fx) * at(ix, iy + 1) + fx * at(ix + 1, iy + 1));
}

double LineWorld::read(double ahead, double left) const {
  const double c = std::cos(pose_.heading), s = std::sin(pose_.heading);
  return sigmoid(grey_at(pose_.x + ahead * c - left * s, pose_.y + ahead * s + left * c));
}

double LineWorld::reflex_error() const {
  return (read(config_.sensor_ahead, config_.sensor_side) - read(config_.sensor_ahead, -config_.sensor_side)) *
         config_.reflex_gain;
}

std::size_t LineWorld::predictor_count() const noexcept {
  const std::size_t per_row = config_.predictors == PredictorMode::pairs ? config_.sensors_per_row / 2 : config_.sensors_per_row;
  return config_.rows.size() * per_row;
}

void LineWorld::predictors(std::span<double> out) const {
  if (out.size() != predictor_count()) throw std::invalid_argument("line world: predictor span of the wrong size");
  const std::size_t n = config_.sensors_per_row;
  const double white = sigmoid(1.0);
  const auto darkness = [&](double ahead, std::size_t i) {
    // Sensor i of a row: from the left (i = 0) to the right, centred.
    const double left = (static_cast<double>(n - 1) / 2 - static_cast<double>(i)) * config_.sensor_spacing;
    return std::max(0.0, white - read(ahead, left));
  };
  std::size_t k = 0;
  for (const double ahead : config_.rows) {
    if (config_.predictors == PredictorMode::raw) {
      for (std::size_t i = 0; i < n; ++i) out[k++] = darkness(ahead, i);
    } else {
      // Pair i: the i-th sensor from the left minus the i-th from the right
      // (outermost pair first).
      for (std::size_t i = 0; i < n / 2; ++i) out[k++] = darkness(ahead, i) - darkness(ahead, n - 1 - i);
    }
  }
}

std::optional<std::size_t> LineWorld::darkest_sensor(std::size_t row) const {
  const std::size_t n = config_.sensors_per_row;
  const double ahead = config_.rows.at(row);
  double best = 0.0;
  std::optional<std::size_t> index;
  for (std::size_t i = 0; i < n; ++i) {
    const double left = (static_cast<double>(n - 1) / 2 - static_cast<double>(i)) * config_.sensor_spacing;
    const double d = std::max(0.0, sigmoid(1.0) - read(ahead, left));
    if (d > best) {
      best = d;
      index = i;
    }
  }
  return index;
}

double LineWorld::lookahead_offset() const {
  const auto i = darkest_sensor(0);
  if (!i) return 0.0;
  return (static_cast<double>(config_.sensors_per_row - 1) / 2 - static_cast<double>(*i)) * config_.sensor_spacing;
}

double LineWorld::lookahead_distance() const noexcept { return config_.rows.front() - config_.sensor_ahead; }

void LineWorld::step(double left_speed, double right_speed) {
  // The speeds set last time drive this step (actuator delay of one step).
  double vl = left_, vr = right_;
  if (config_.motor_noise > 0) {
    std::uniform_real_distribution<double> u(-config_.motor_noise, config_.motor_noise);
    vl *= 1 + u(noise_);
    vr *= 1 + u(noise_);
  }
  left_ = left_speed;
  right_ = right_speed;
  const double dt = config_.step_seconds / config_.substeps;
  const double v = (vl + vr) / 2, omega = (vr - vl) / config_.wheelbase;
  for (int s = 0; s < config_.substeps; ++s) {
    const double mid = pose_.heading + 0.5 * omega * dt;
    pose_.x += v * dt * std::cos(mid);
    pose_.y += v * dt * std::sin(mid);
    pose_.heading += omega * dt;
  }
  // Progress along the path: the nearest sample near the last one.
  const std::size_t before = path_index_;
  path_index_ = nearest_path_index(path_index_, 200);
  const auto n = static_cast<long>(path_.size());
  long advance = static_cast<long>(path_index_) - static_cast<long>(before);
  if (advance < -n / 2) advance += n;
  if (advance > n / 2) advance -= n;
  laps_ += static_cast<double>(advance) / static_cast<double>(n);
}

std::size_t LineWorld::nearest_path_index(std::size_t hint, std::size_t window) const {
  const std::size_t n = path_.size();
  std::size_t best = hint;
  double best_d = 1e300;
  for (std::size_t k = 0; k <= 2 * window; ++k) {
    const std::size_t i = (hint + n - window + k) % n;
    const double d = std::hypot(path_[i].first - pose_.x, path_[i].second - pose_.y);
    if (d < best_d) {
      best_d = d;
      best = i;
    }
  }
  return best;
}

double LineWorld::distance_to_path() const {
  double best = 1e300;
  for (const auto& [x, y] : path_) best = std::min(best, std::hypot(x - pose_.x, y - pose_.y));
  return best;
}

}  // namespace dnfkit::datasets
