// [source] type = "attys": the Attys amplifier over Bluetooth or a device
// path (io::AttysSource).

#include <cstdio>
#include <stdexcept>

#include "config.hpp"
#include "dnfkit/io/attys_source.hpp"

namespace dnfkit::daemon {
namespace {

constexpr std::string_view keys[] = {"device", "rate", "gain", "accel_range"};

class AttysSettings final : public SourceSettings {
 public:
  explicit AttysSettings(io::AttysSourceConfig config) : config_(std::move(config)) {}

  [[nodiscard]] std::optional<double> nominal_fs() const override { return io::attys::rate_hz(config_.settings.rate); }
  [[nodiscard]] std::string origin() const override { return config_.device; }
  // The layout of the ids from before the source table ("attys|DEVICE|").
  [[nodiscard]] std::string identity() const override { return config_.device + "|"; }

  [[nodiscard]] std::unique_ptr<io::Source> open(const DaemonConfig& config, bool check_only) const override {
    const auto& device = config_.device;
    // A path that is not there is a typing error or a device not yet bound:
    // refused at start (systemd's restart retries), while a device that
    // goes away later is waited for. A Bluetooth address is always waited
    // for: the amplifier may be switched on after the daemon.
    if (!io::is_bluetooth_address(device) && !std::filesystem::exists(device)) {
      const std::string problem = config.where("source.device") + ": " + device + " does not exist";
      if (!check_only) throw std::runtime_error(problem + " (bind it first, e.g. rfcomm bind, or give a Bluetooth address)");
      std::fprintf(stderr, "dnfkitd: warning: %s now; dnfkitd refuses to start until it does\n", problem.c_str());
    }
    return std::make_unique<io::AttysSource>(config_);
  }

 private:
  io::AttysSourceConfig config_;
};

std::unique_ptr<SourceSettings> read(const toml::table& source, const pipeline::TomlReader& r, const std::filesystem::path&) {
  io::AttysSourceConfig c;
  c.device = r.string(source, "source.", "device").value_or("");
  if (c.device.empty()) r.fail(&source, "source.device", "missing (a tty/pty path or a Bluetooth address)");
  const double hz = r.number(source, "source.", "rate").value_or(250.0);
  try {
    c.settings.rate = io::attys::rate_from_hz(hz);
  } catch (const std::exception& e) {
    r.fail(source.get("rate"), "source.rate", e.what());
  }
  if (const auto* gain = source.get("gain")) {
    const auto* pair = gain->as_array();
    if (!pair || pair->size() != 2) r.fail(gain, "source.gain", "expected two gains [ch1, ch2]");
    // A string or table in the pair is named as such, not read as gain 0.
    const auto factor = [&](std::size_t k) {
      const auto v = (*pair)[k].value<double>();
      if (!v) r.fail(gain, "source.gain", "gain " + std::to_string(k + 1) + ": expected a number");
      return *v;
    };
    try {
      c.settings.gain1 = io::attys::gain_index(factor(0));
      c.settings.gain2 = io::attys::gain_index(factor(1));
    } catch (const std::invalid_argument& e) {
      r.fail(gain, "source.gain", e.what());
    }
  }
  const auto range = r.count(source, "source.", "accel_range").value_or(3);
  if (range > 3) r.fail(source.get("accel_range"), "source.accel_range", "must be 0..3 (2, 4, 8, 16 g)");
  c.settings.accel_range = static_cast<int>(range);
  return std::make_unique<AttysSettings>(std::move(c));
}

}  // namespace

extern const SourceType attys_source{.name = "attys", .keys = keys, .read = read};

}  // namespace dnfkit::daemon
