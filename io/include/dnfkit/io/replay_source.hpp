#pragma once
// A recording played back as a source, at real-time pace or as fast as
// possible, from any format `dnfkit clean` reads: the daemon without hardware.

#include <filesystem>
#include <optional>

#include "dnfkit/io/recording.hpp"
#include "dnfkit/io/source.hpp"

namespace dnfkit::io {

struct ReplayConfig {
  std::filesystem::path file;
  /// Required for text tables without a time column; must agree with the
  /// rate of files that carry one (EDF, audio), and wins over a time column's.
  std::optional<double> fs;
  bool real_time = true;
  bool loop = false;         ///< start again at the end instead of stopping
};

class ReplaySource final : public Source {
 public:
  /// Throws std::invalid_argument when the configuration does not fit the
  /// file (its rate), std::runtime_error when the file cannot be read.
  explicit ReplaySource(const ReplayConfig& config);
  [[nodiscard]] double fs() const override { return fs_; }
  [[nodiscard]] const std::vector<ChannelInfo>& channels() const override { return channels_; }
  void run(SourceListener& listener, std::stop_token stop) override;

 private:
  ReplayConfig config_;
  Recording recording_;
  double fs_ = 0;
  std::vector<ChannelInfo> channels_;
};

}  // namespace dnfkit::io
