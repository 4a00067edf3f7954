// [source] type = "replay": a recording played back (io::ReplaySource),
// any format `dnfkit clean` reads.

#include <stdexcept>

#include "config.hpp"
#include "dnfkit/dsp/format.hpp"
#include "source_types.hpp"
#include "dnfkit/io/replay_source.hpp"

namespace dnfkit::daemon {
namespace {

constexpr std::string_view keys[] = {"file", "fs", "real_time", "loop", "stream"};

class ReplaySettings final : public SourceSettings {
 public:
  explicit ReplaySettings(io::ReplayConfig config) : config_(std::move(config)) {}

  // Without fs the file tells its rate (its header, or the time column of
  // a text table), once opened.
  [[nodiscard]] std::optional<double> nominal_fs() const override { return config_.fs; }
  [[nodiscard]] std::string origin() const override { return config_.file.string(); }
  // The layout of the ids from before the source table ("replay||FILE").
  [[nodiscard]] std::string identity() const override { return "|" + config_.file.string(); }

  [[nodiscard]] std::unique_ptr<io::Source> open(const DaemonConfig& config, bool) const override {
    try {
      return std::make_unique<io::ReplaySource>(config_);
    } catch (const std::invalid_argument& e) {
      throw std::runtime_error(config.where("source.fs") + ": " + e.what());
    } catch (const std::exception& e) {
      throw std::runtime_error(config.where("source.file") + ": " + e.what());
    }
  }

 private:
  io::ReplayConfig config_;
};

std::unique_ptr<SourceSettings> read(const toml::table& source, const pipeline::TomlReader& r,
                                     const std::filesystem::path& config_file) {
  io::ReplayConfig c;
  const auto f = r.string(source, "source.", "file");
  if (!f) r.fail(&source, "source.file", "missing (the recording to play)");
  c.file = *f;
  if (c.file.is_relative()) c.file = config_file.parent_path() / c.file;
  if (!std::filesystem::exists(c.file)) r.fail(source.get("file"), "source.file", c.file.string() + " does not exist");
  c.fs = r.number(source, "source.", "fs");
  if (c.fs && !(*c.fs > 0 && *c.fs <= max_source_rate)) {
    r.fail(source.get("fs"), "source.fs", "must be above 0 and at most " + dsp::format_number(max_source_rate) + " Hz");
  }
  c.real_time = r.boolean(source, "source.", "real_time").value_or(true);
  c.loop = r.boolean(source, "source.", "loop").value_or(false);
  c.stream = r.string(source, "source.", "stream").value_or("");
  return std::make_unique<ReplaySettings>(std::move(c));
}

}  // namespace

extern const SourceType replay_source{.name = "replay", .keys = keys, .read = read};

}  // namespace dnfkit::daemon
