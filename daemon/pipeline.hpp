#pragma once
// dnfkitd's composition: a source -> per configured channel the `dnfkit
// clean` chain (dnf::CancellerBank) -> the sinks (frame_sink.hpp: the
// recording, the TCP stream, ...). Runs on the source's thread as its
// listener; status() and metadata() may be called from any other.
//
// Gaps have one policy here, the one `dnfkit clean` applies to a recording
// from its gap annotations (dnf::BasicNoiseCanceller::bridge/restart): a
// gap of at most [source] bridge_seconds after a valid sample is bridged
// (the chains hold the last samples and do not learn on them), a longer one
// or one before the first sample restarts the chains. Every sink gets the
// same decision and the frames made for it.
//
// A sink that throws from frame, gap, note or stop is logged and gets
// nothing more; the others go on (the metadata's counters name it under
// sinks_failed).

#include <cstdint>
#include <functional>
#include <memory>
#include <mutex>
#include <string>
#include <string_view>
#include <vector>

#include <nlohmann/json.hpp>

#include "config.hpp"
#include "dnfkit/dnf/noise_canceller.hpp"
#include "dnfkit/dsp/stats.hpp"
#include "dnfkit/pipeline/channels.hpp"
#include "dnfkit/io/source.hpp"
#include "frame_sink.hpp"

namespace dnfkit::daemon {

class Pipeline final : public io::SourceListener {
 public:
  using Log = std::function<void(const std::string&)>;

  /// Builds the chains at the source's rate. Throws naming the key of the
  /// configuration at fault (an unknown source channel or trigger, a chain
  /// setting that does not fit the rate). `log` takes the source's news and
  /// the sinks' failures.
  Pipeline(const DaemonConfig& config, io::Source& source, Log log);
  ~Pipeline();
  Pipeline(const Pipeline&) = delete;
  Pipeline& operator=(const Pipeline&) = delete;

  /// Before start(); sinks get every call in the order they were added.
  void add_sink(std::unique_ptr<FrameSink> sink);
  /// Starts every sink with the stream's description; what a sink's start
  /// throws goes to the caller.
  void start();
  /// Stops every sink (the recording closes) and saves the chains
  /// ([record] chains); after the source has stopped.
  void stop();
  /// Writes every channel's chain with its whole running state to [record]
  /// chains (atomically), from any thread; the frames wait meanwhile. A
  /// chain continued from it goes on bit for bit. Returns false (logged,
  /// `why` naming the occasion) when the file cannot be written; nothing
  /// else stops.
  bool save_chains(std::string_view why);

  void on_frame(const io::SourceFrame& frame) override;
  void on_gap(const io::SourceGap& gap) override;
  void on_status(std::string_view message) override;

  /// The metadata's `counters`: the source's, the chains', the sinks'.
  /// `distances_of` (none: every channel) chooses the channels whose weight
  /// distances it reads: each reads all of its net's weights under the
  /// chains' lock.
  [[nodiscard]] nlohmann::json status(const std::function<bool(std::string_view label)>& distances_of = {});
  /// The metadata reply but for what the stream adds (stream_sink.hpp).
  [[nodiscard]] nlohmann::json metadata();

  [[nodiscard]] const StreamDescription& description() const noexcept { return description_; }
  [[nodiscard]] const dnf::CancellerBank& bank() const noexcept { return bank_; }

 private:
  struct Sink {
    std::unique_ptr<FrameSink> sink;
    bool failed = false;
  };
  /// f(sink) for every sink that has not failed; one that throws is logged
  /// and left out from then on.
  template <class F>
  void each_sink(const char* call, F&& f);
  void fill_frame(std::span<const std::span<const double>> rows);
  void note_guard_changes(std::uint64_t sample);

  // The metadata lists the latest gaps only (the counters count them all).
  static constexpr std::size_t kGapsKept = 100;
  static constexpr std::uint64_t kNever = ~std::uint64_t{0};

  const DaemonConfig& config_;
  io::Source& source_;
  Log log_;
  int realtime_priority_;  // read on the thread that set it
  /// The chains continued from ([record] chains, when the file exists);
  /// emptied once the bank has their state.
  std::vector<pipeline::LabelledChain> saved_;
  dnf::CancellerBank bank_;
  /// Per cleaned value of a frame: its chain and the chain's output.
  struct Streamed {
    std::size_t chain;
    std::size_t column;  ///< in the chain's rows (dnf::NoiseCanceller::columns)
  };
  std::vector<Streamed> streamed_;
  StreamDescription description_;
  std::vector<Sink> sinks_;
  bool started_ = false;  // the sinks are asked for nothing before start()
  const io::SampleQuantiser* quantiser_ = nullptr;  // a sink's (raw_quantiser), or none
  struct GuardNote {
    int state = 2;  // the guard starts by applying nothing new: note the first change from "full"
    std::uint64_t sample = kNever;
  };
  std::vector<GuardNote> guard_notes_;
  std::uint64_t guard_check_interval_ = 1;  // frames between looks at the guards (0.1 s)
  bool delivered_ = false;  // a valid sample has arrived
  std::vector<double> raw_, frame_, removers_, burst_;
  std::vector<io::SourceGap> gaps_;
  std::uint64_t last_sample_ = 0;
  std::uint64_t bridged_samples_ = 0;  // the longest gap bridged ([source] bridge_seconds, bounded)
  // 0-20 ms in 10 us bins (longer ones: the maximum is exact).
  dsp::StreamingHistogram handling_ms_{0.01, 2000};
  std::mutex mutex_;
};

}  // namespace dnfkit::daemon
