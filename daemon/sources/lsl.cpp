// [source] type = "lsl": a Lab Streaming Layer stream, any amplifier with an
// LSL driver (lsl::LslInletSource): the stream's nominal rate is fs, its
// channel labels name the source channels (or their positions, 1..N), a
// vanished outlet is a gap, and the samples keep their timestamps (on this
// host's clock) through to the daemon's own LSL outlet.

#include <stdexcept>

#include "config.hpp"
#include "dnfkit/lsl/inlet_source.hpp"

namespace dnfkit::daemon {
namespace {

constexpr std::string_view keys[] = {"query", "timeout", "config"};

class LslSourceSettings final : public SourceSettings {
 public:
  explicit LslSourceSettings(lsl::LslInletConfig config) : config_(std::move(config)) {}

  // Only the resolved stream tells its rate.
  [[nodiscard]] std::optional<double> nominal_fs() const override { return std::nullopt; }
  [[nodiscard]] std::string origin() const override { return config_.query; }
  [[nodiscard]] std::string identity() const override { return config_.query + "|"; }

  // Resolves the stream (also for --check: the chains are checked at its rate).
  [[nodiscard]] std::unique_ptr<io::Source> open(const DaemonConfig& config, bool) const override {
    try {
      return std::make_unique<lsl::LslInletSource>(config_);
    } catch (const std::exception& e) {
      throw std::runtime_error(config.where("source.query") + ": " + e.what());
    }
  }

 private:
  lsl::LslInletConfig config_;
};

std::unique_ptr<SourceSettings> read(const toml::table& source, const pipeline::TomlReader& r,
                                     const std::filesystem::path& config_file) {
  lsl::LslInletConfig c;
  c.query = r.string(source, "source.", "query").value_or("");
  if (c.query.empty()) r.fail(&source, "source.query", "missing (which stream: name='MyAmp', type='EEG' and ...)");
  c.resolve_timeout_seconds = r.number(source, "source.", "timeout").value_or(c.resolve_timeout_seconds);
  if (!(c.resolve_timeout_seconds > 0 && c.resolve_timeout_seconds <= 600)) {
    r.fail(source.get("timeout"), "source.timeout", "must be in (0, 600] s");
  }
  if (const auto file = r.string(source, "source.", "config")) {
    std::filesystem::path path = *file;
    if (path.is_relative()) path = config_file.parent_path() / path;
    if (file->empty() || !std::filesystem::is_regular_file(path)) {
      r.fail(source.get("config"), "source.config", "'" + path.string() + "': no such lsl_api.cfg");
    }
    try {
      c.lsl = lsl::load_lsl_config(path);
    } catch (const std::exception& e) {
      r.fail(source.get("config"), "source.config", e.what());
    }
  } else {
    // Without the key, the file every liblsl program of the lab reads.
    try {
      c.lsl = lsl::load_lsl_config();
    } catch (const std::exception& e) {
      r.fail(&source, "source.config", std::string("liblsl's configuration: ") + e.what());
    }
  }
  try {
    c.validate();  // the query, in the subset an outlet answers
  } catch (const std::exception& e) {
    r.fail(source.get("query"), "source.query", e.what());
  }
  return std::make_unique<LslSourceSettings>(std::move(c));
}

}  // namespace

extern const SourceType lsl_source{.name = "lsl", .keys = keys, .read = read};

}  // namespace dnfkit::daemon
