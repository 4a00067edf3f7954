// An example sink added as README's "Extending dnfkit" says: this one file
// (the sink, its settings and its row) and its line in the sink table
// (sink_types.cpp beside it, the daemon's table with the one line more).
// [counting] enabled = true, every = N: counts the frames and gaps it gets
// and says so in the status, every N frames.

#include <atomic>

#include "config.hpp"
#include "frame_sink.hpp"
#include "sink_types.hpp"

namespace dnfkit::daemon {
namespace {

class CountingSink final : public FrameSink {
 public:
  explicit CountingSink(std::uint64_t every) : every_(every) {}
  [[nodiscard]] std::string_view name() const override { return "counting"; }
  void start(const StreamDescription&) override {}
  void frame(const SinkFrame&) override { ++frames_; }
  void gap(const SinkGap& g) override { gap_samples_ += g.count; }
  void status(nlohmann::json& counters) const override {
    counters["counting"] = {{"frames", frames_.load() / every_ * every_}, {"gap_samples", gap_samples_.load()}};
  }

 private:
  std::uint64_t every_;
  std::atomic<std::uint64_t> frames_{0}, gap_samples_{0};
};

struct CountingSettings final : SinkSettings {
  bool enabled = false;
  std::uint64_t every = 1;
  [[nodiscard]] std::string summary() const override { return enabled ? "every " + std::to_string(every) : "off"; }
  [[nodiscard]] std::unique_ptr<FrameSink> make(const SinkContext&) const override {
    return enabled ? std::make_unique<CountingSink>(every) : nullptr;
  }
};

constexpr std::string_view keys[] = {"enabled", "every"};

std::unique_ptr<SinkSettings> read(const toml::table* t, const pipeline::TomlReader& r, const DaemonConfig&) {
  auto s = std::make_unique<CountingSettings>();
  if (!t) return s;
  s->enabled = r.boolean(*t, "counting.", "enabled").value_or(false);
  s->every = r.count(*t, "counting.", "every", 1).value_or(1);
  return s;
}

}  // namespace

extern const SinkType counting_sink_type{.table = "counting", .title = "counting", .keys = keys, .read = read};

}  // namespace dnfkit::daemon
