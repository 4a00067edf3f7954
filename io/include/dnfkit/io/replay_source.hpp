#pragma once
// A recording played back as a source, at real-time pace or as fast as
// possible, from any format `dnfkit clean` reads: the daemon without hardware.
//
// The recording's own gaps are replayed as gaps (SourceListener::on_gap),
// not as samples: the instants a dnfkitd recording annotates as a gap
// ("gap N samples (...)"), and in any file a run of instants where every
// channel but a trigger is non-finite (how a restarted gap is streamed and
// how a table marks lost samples). The counter goes on over them, as a live
// source's does.

#include <filesystem>
#include <string>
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
  std::string stream;        ///< XDF: the stream to play, by name (empty: the first EEG stream)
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
  void find_gaps();
  ReplayConfig config_;
  Recording recording_;
  double fs_ = 0;
  std::vector<ChannelInfo> channels_;
  struct Gap {
    std::size_t first, count;
  };
  std::vector<Gap> gaps_;  ///< sorted, disjoint
};

}  // namespace dnfkit::io
