#pragma once
// A deterministic headless 2D line-following world (a replica of the
// published simulator; ../shared/docs/closed-loop-learners.md): a
// differential-drive robot on a 250 x 250 cm floor with a dark closed path,
// two ground sensors for the reflex error and rows of look-ahead sensors for
// the predictors.
//
// Conventions: x right, y up, heading counter-clockwise from +x, body
// coordinates (forward, left) in cm. Floor grey is 0 on the path, 1 beside
// it; a sensor reads sigmoid of the grey averaged with Gaussian weights over
// a 2 x 2 cm patch: 0.5 on black, 0.731 on white.

#include <cstddef>
#include <cstdint>
#include <optional>
#include <random>
#include <span>
#include <string>
#include <utility>
#include <vector>

namespace dnfkit::datasets {

enum class Track {
  c_loop,        ///< a C-shaped loop (default; the published one is C-shaped)
  figure_eight,  ///< a lemniscate with one crossing
  circle,        ///< a plain circle, radius 80 cm
};
Track parse_track(const std::string& name);

enum class PredictorMode {
  pairs,  ///< differences of symmetric sensor pairs: signed, half as many
  raw,    ///< every look-ahead sensor's darkness
};

struct LineWorldConfig {
  Track track = Track::c_loop;
  double path_width = 3.0;    ///< cm
  double wheelbase = 5.2;     ///< cm
  double base_speed = 30.0;   ///< cm/s
  double step_seconds = 0.03; ///< about 33 Hz
  int substeps = 3;
  double motor_noise = 0.0;   ///< relative, uniform +-; the notes use 0.05
  std::uint64_t seed = 1;     ///< motor noise
  double reflex_gain = 50.0;  ///< E = (L - R) * gain
  double sensor_ahead = 10.0, sensor_side = 5.0;   ///< ground sensors at (ahead, +-side)
  std::vector<double> rows{11.0, 12.0, 13.0};      ///< look-ahead rows, cm ahead
  std::size_t sensors_per_row = 48;
  double sensor_spacing = 0.25;                     ///< cm
  PredictorMode predictors = PredictorMode::pairs;
  void validate() const;
};

struct Pose {
  double x = 0, y = 0, heading = 0;
};

class LineWorld {
 public:
  explicit LineWorld(const LineWorldConfig& config);

  /// E = (L - R) * gain at the current pose.
  [[nodiscard]] double reflex_error() const;
  /// Predictor count: rows x sensors (raw) or rows x sensors / 2 (pairs).
  [[nodiscard]] std::size_t predictor_count() const noexcept;
  /// The predictors at the current pose, max(0, 0.731 - reading) per sensor
  /// (and left minus right for pairs). Never allocates.
  void predictors(std::span<double> out) const;
  /// Lateral position (cm, left positive) of the darkest sensor of the first
  /// look-ahead row, 0 when it sees no path: PaM's h.
  [[nodiscard]] double lookahead_offset() const;
  /// Index (0 = leftmost) of the darkest sensor of look-ahead row `row`, or
  /// nullopt when the row sees no path.
  [[nodiscard]] std::optional<std::size_t> darkest_sensor(std::size_t row) const;
  /// Distance from the ground sensors to the first look-ahead row: PaM's d.
  [[nodiscard]] double lookahead_distance() const noexcept;

  /// Sets the wheel speeds (cm/s) for the next step, then advances one step
  /// with the speeds set at the previous call (a one-step actuator delay).
  void step(double left_speed, double right_speed);

  [[nodiscard]] const Pose& pose() const noexcept { return pose_; }
  /// Distance of the robot's centre from the path's centre line (cm).
  [[nodiscard]] double distance_to_path() const;
  /// Fraction of the path length covered since the start (laps).
  [[nodiscard]] double laps() const noexcept { return laps_; }
  [[nodiscard]] const std::vector<std::pair<double, double>>& path() const noexcept { return path_; }
  [[nodiscard]] double path_length() const noexcept { return length_; }
  [[nodiscard]] const LineWorldConfig& config() const noexcept { return config_; }

  /// A sensor's reading at body coordinates (ahead, left).
  [[nodiscard]] double read(double ahead, double left) const;

 private:
  [[nodiscard]] double grey_at(double x, double y) const;
  [[nodiscard]] std::size_t nearest_path_index(std::size_t hint, std::size_t window) const;

  LineWorldConfig config_;
  std::vector<std::pair<double, double>> path_;
  double length_ = 0;
  std::vector<float> floor_;  // blurred grey, row-major, kCells x kCells
  Pose pose_;
  double left_ = 0, right_ = 0;  // speeds in effect for the next step
  std::mt19937_64 noise_;
  std::size_t path_index_ = 0;
  double laps_ = 0;
};

}  // namespace dnfkit::datasets
