#pragma once
// What the live view shows, computed from the stream's instants, apart from
// the network (http_server.hpp) and the sink (web_sink.hpp), so that a test
// reaches it directly:
//  - per channel the inner signal and its references (delayed by the
//    chain's delay, so that they line up with the output), the DNF's output
//    and its remover, decimated to min/max pairs of kBucketsPerSecond
//    buckets a second aligned to the sample counter (a spike of one sample
//    stays in its bucket's max), kHistorySeconds kept for a new viewer;
//    with each update the exact last values;
//  - a Welch spectrum per channel of the inner signal and the output
//    (dsp::Welch, 1 s Hann segments with half overlap over the last
//    kSpectrumSeconds), computed a fifth of the channels at a time;
//  - gaps (bridged or restarted), trigger onsets and the guard's notes as
//    marks, those older than the history dropped.
//
// The messages it makes (little endian), for sinks/web/view.js:
//  - traces: u32 1, u32 series S, u32 buckets B, u32 channels C,
//    u32[C] the channels (then u32 0 if C is odd), f64 last sample, f64[S]
//    the last values, f64[B] each bucket's first sample, f32[B][S][2] min,
//    max (NaN where a series had no finite value), S being the series of
//    those C channels in order;
//  - spectra: u32 2, u32 channels C, u32 bins N, u32 0, u32[C] (then u32 0
//    if C is odd), f32[N] frequencies, f32[C][2][N] power (V^2/Hz) of the
//    signal, then of the output;
//  - text: JSON {"type": "hello"|"marks", ...}.
//
// Single-threaded: pack() is the source's thread's (const, no allocation),
// everything else the view's thread's.

#include <cstddef>
#include <cstdint>
#include <deque>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

#include "dnfkit/dsp/delay_line.hpp"
#include "dnfkit/dsp/trigger_onsets.hpp"
#include "dnfkit/dsp/welch.hpp"
#include "frame_sink.hpp"

namespace dnfkit::daemon::web {

using Message = std::shared_ptr<const std::string>;

class ViewModel {
 public:
  static constexpr double kBucketsPerSecond = 100;
  static constexpr double kHistorySeconds = 10;
  static constexpr double kSpectrumSeconds = 4;
  /// compute_spectra() groups: every channel's spectra once per kSpectrumGroups calls.
  static constexpr int kSpectrumGroups = 5;

  struct GapMark {
    std::uint64_t first = 0, count = 0;
    bool bridged = false;
    std::string reason;
  };

  /// Throws std::runtime_error when a chain names a source channel the
  /// stream lacks. `token_required` goes into the hello.
  ViewModel(const StreamDescription& stream, bool token_required);

  [[nodiscard]] std::size_t channels() const noexcept { return channels_.size(); }
  [[nodiscard]] const std::string& label(std::size_t channel) const { return channels_[channel].label; }
  /// Values per packed instant: the sample counter, the series' values, the trigger.
  [[nodiscard]] std::size_t record_width() const noexcept { return record_width_; }
  /// One instant packed into `record` (record_width() values). `removers`
  /// empty: none (a bridged instant's).
  void pack(std::uint64_t sample, std::span<const double> raw, std::span<const double> cleaned,
            std::span<const double> removers, std::span<double> record) const;
  /// One packed instant into the buckets, the spectra's rings and the marks.
  void take(std::span<const double> record);
  /// A gap: counted, marked; a restart ends the bucket.
  void add_gap(GapMark gap);
  void add_note(std::uint64_t sample, std::string text);
  /// Drops the marks older than the history; whether the marks changed
  /// since the last call.
  [[nodiscard]] bool take_marks_changed();

  [[nodiscard]] std::size_t history_size() const noexcept { return history_.size(); }
  /// Buckets finished since the last forget_new_buckets().
  [[nodiscard]] std::size_t new_buckets() const noexcept { return new_buckets_; }
  void forget_new_buckets() noexcept { new_buckets_ = 0; }
  /// Whether enough signal has arrived for a spectrum.
  [[nodiscard]] bool spectra_ready() const noexcept { return spectrum_filled_ >= nperseg_; }
  /// The spectra of group `group` (0..kSpectrumGroups-1) of the channels
  /// that `wanted` marks; the others keep their last values.
  void compute_spectra(int group, const std::vector<bool>& wanted);

  [[nodiscard]] Message hello() const;
  /// The buckets from `from` (of history_size()) of the channels `shown` marks.
  [[nodiscard]] Message traces(std::size_t from, const std::vector<bool>& shown) const;
  [[nodiscard]] Message spectra(const std::vector<bool>& shown) const;
  [[nodiscard]] Message marks() const;

 private:
  struct Channel {
    std::string label, unit;
    std::size_t signal = 0;               // in SinkFrame::raw
    std::vector<std::size_t> references;  // in SinkFrame::raw
    std::size_t output = 0;               // in SinkFrame::cleaned
    std::size_t delay = 0;                // samples: the output's lag behind its inputs
    std::size_t first_series = 0;         // signal, references..., output, remover
  };
  struct Bucket {
    double first;
    std::vector<float> minmax;  // [series][2]
  };
  void finish_bucket();

  std::vector<Channel> channels_;
  double fs_ = 0;
  std::size_t series_ = 0;
  std::optional<std::size_t> trigger_;  // in SinkFrame::cleaned
  std::size_t record_width_ = 0;
  std::size_t bucket_samples_ = 1;
  nlohmann::json hello_;

  /// Per series, its last delay + 1 values: the inputs are shown `delay`
  /// samples late, lined up with the output (whose lines have length 1).
  std::vector<dsp::DelayLine<double>> delays_;
  std::vector<float> bucket_minmax_;
  std::uint64_t bucket_index_ = ~std::uint64_t{0};
  std::uint64_t bucket_first_ = 0;
  std::deque<Bucket> history_;
  std::size_t new_buckets_ = 0;  // the newest in history not yet sent
  std::vector<double> last_values_;
  std::uint64_t last_sample_ = 0;

  // The last kSpectrumSeconds of each channel's signal and output.
  std::size_t nperseg_ = 256, spectrum_length_ = 1024;
  std::vector<std::vector<float>> spectrum_rings_;  // [2 * channel + 0 signal / 1 output]; float: half the cache
  std::size_t spectrum_at_ = 0, spectrum_filled_ = 0;
  std::optional<dsp::Welch> welch_;
  std::vector<float> spectra_;  // [channel][signal, output][bin]
  std::vector<double> spectrum_input_;

  dsp::TriggerOnsets trigger_events_;
  std::deque<std::uint64_t> trigger_onsets_;
  std::deque<GapMark> gaps_;
  std::deque<std::pair<std::uint64_t, std::string>> notes_;
  bool marks_changed_ = false;
  std::uint64_t restarts_ = 0, bridged_ = 0;
};

}  // namespace dnfkit::daemon::web
