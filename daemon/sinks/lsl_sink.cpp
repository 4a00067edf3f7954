#include "sinks/lsl_sink.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <stdexcept>

#include "config.hpp"
#include "dnfkit/io/live_recorder.hpp"
#include "dnfkit/lsl/clock.hpp"

namespace dnfkit::daemon {
namespace {

using lsl::XmlNode;

// A metadata value as an element's text: strings as they are, numbers as
// the metadata reply writes them, lists comma-separated.
std::string text_of(const nlohmann::json& value) {
  if (value.is_string()) return value.get<std::string>();
  if (value.is_array()) {
    std::string text;
    for (const auto& item : value) text += (text.empty() ? "" : ",") + text_of(item);
    return text;
  }
  return value.dump();
}

XmlNode text_element(std::string name, std::string text) {
  XmlNode node{.name = std::move(name)};
  if (!text.empty()) node.children.push_back(XmlNode{.text = std::move(text)});
  return node;
}

// <dnf>: what computes a cleaned value (signal, reference, output) and the
// chain's settings, one element each, as the metadata reply names them.
XmlNode dnf_element(const nlohmann::json& settings) {
  XmlNode dnf{.name = "dnf"};
  for (const auto& [key, value] : settings.items()) {
    if (key == "filter") continue;
    dnf.children.push_back(text_element(key, text_of(value)));
  }
  if (const auto filter = settings.find("filter"); filter != settings.end()) {
    for (const auto& [key, value] : filter->items()) dnf.children.push_back(text_element(key, text_of(value)));
  }
  return dnf;
}

}  // namespace

std::string lsl_unit(std::string_view unit) {
  if (unit == "V") return "volts";
  if (unit == "mV") return "millivolts";
  if (unit == "uV" || unit == "\u00b5V") return "microvolts";
  if (unit == "nV") return "nanovolts";
  return std::string(unit);
}

lsl::LslOutletConfig lsl_outlet_config(const LslSinkSettings& settings, const StreamDescription& stream) {
  lsl::LslOutletConfig c;
  c.name = settings.name;
  c.type = settings.type;
  c.channel_format = settings.channel_format;
  c.nominal_srate = stream.fs;
  c.source_id = settings.source_id;
  c.lsl = settings.api;
  c.loopback_only = settings.loopback_only;
  for (std::size_t k = 0; k < stream.cleaned.size(); ++k) {
    lsl::LslChannel ch{.label = stream.cleaned[k].label, .unit = lsl_unit(stream.cleaned[k].unit), .type = "EEG"};
    if (k < stream.cleaned_settings.size()) ch.extra.push_back(dnf_element(stream.cleaned_settings[k]));
    c.channels.push_back(std::move(ch));
  }
  if (stream.trigger) c.channels.push_back({.label = stream.trigger->label, .unit = lsl_unit(stream.trigger->unit), .type = "Trigger"});
  c.desc.push_back(text_element("manufacturer", "dnfkit"));
  c.desc.push_back(text_element("stream_id", stream.id));
  return c;
}

LslSink::LslSink(LslSinkSettings settings) : settings_(std::move(settings)) {}

void LslSink::start(const StreamDescription& stream) {
  fs_ = stream.fs;
  clock_.emplace(dsp::StampClock::Config{.fs = fs_});
  width_ = stream.frame_width();
  has_trigger_ = stream.trigger.has_value();
  data_ = std::make_unique<lsl::LslOutlet>(lsl_outlet_config(settings_, stream));
  auto markers = lsl::LslOutletConfig::markers(settings_.name + "-markers", settings_.source_id + "-markers");
  markers.lsl = settings_.api;
  markers.loopback_only = settings_.loopback_only;
  markers.desc.push_back(text_element("manufacturer", "dnfkit"));
  markers.desc.push_back(text_element("stream_id", stream.id));
  markers_ = std::make_unique<lsl::LslOutlet>(std::move(markers));
}

double LslSink::stamp_of(std::uint64_t sample) const {
  if (!last_sample_) return lsl::local_clock();  // nothing to count from: now
  const double steps = sample >= *last_sample_ ? static_cast<double>(sample - *last_sample_)
                                               : -static_cast<double>(*last_sample_ - sample);
  return last_stamp_ + steps / fs_;
}

void LslSink::push_marker(const std::string& text, double timestamp) { markers_->push_marker(text, timestamp); }

void LslSink::push_frame(std::span<const double> values, double stamp) {
  data_->push(values, stamp);
  if (!has_trigger_) return;
  if (trigger_.onset(values.back())) {
    char text[48];
    std::snprintf(text, sizeof text, "trigger %.17g", trigger_.code());
    push_marker(text, stamp);
  }
}

void LslSink::frame(const SinkFrame& f) {
  const double arrived = lsl::to_local_clock(f.arrival);
  const double given = f.timestamp != 0.0 ? f.timestamp : arrived;
  const auto checked = clock_->stamp(f.sample, given);
  double stamp = settings_.dejitter ? checked.fitted : checked.checked;
  if (!std::isfinite(stamp)) stamp = arrived;  // nothing finite anchored the clock yet
  char text[120];
  if (checked.replaced && !replacing_) {
    std::snprintf(text, sizeof text, "timestamp %+.6g s off the sample clock: replaced (%llu so far)",
                  given - checked.fitted, static_cast<unsigned long long>(clock_->replaced()));
    push_marker(text, stamp);
  }
  replacing_ = checked.replaced;
  if (checked.reanchored) {
    std::snprintf(text, sizeof text, "timestamps re-anchored: the source's clock stepped %+.6g s",
                  given - (last_sample_ ? stamp_of(f.sample) : given));
    push_marker(text, stamp);
  } else if (last_sample_) {
    // Never before the stamp of the frame before: a bridged gap's stamps run
    // on from the frame before the gap, and the frames after it may have
    // arrived sooner (read together with the line that showed the loss).
    stamp = std::max(stamp, last_stamp_);
  }
  push_frame(f.cleaned, stamp);
  last_sample_ = f.sample;
  last_stamp_ = stamp;
}

void LslSink::gap(const SinkGap& g) {
  push_marker(io::gap_annotation(g.count, std::string(g.reason), g.bridged), stamp_of(g.first));
  if (!g.bridged || g.frames.empty()) return;
  // Bridged frames exist only after a frame (the pipeline bridges nothing
  // before the first sample), so last_sample_ is set. The streamed trigger
  // is the chains' (delayed with the output), so it may rise in them too.
  for (std::uint64_t k = 0; k < g.count; ++k) push_frame(g.frames.subspan(k * width_, width_), stamp_of(g.first + k));
  last_stamp_ = stamp_of(g.first + g.count - 1);
  last_sample_ = g.first + g.count - 1;
}

void LslSink::note(std::uint64_t sample, const std::string& text) { push_marker(text, stamp_of(sample)); }

void LslSink::status(nlohmann::json& counters) const {
  if (!data_) return;
  const auto d = data_->counters();
  const auto m = markers_->counters();
  counters["lsl"] = {{"name", settings_.name},
                     {"source_id", settings_.source_id},
                     {"inlets", data_->inlets().size()},
                     {"pushed", d.pushed},
                     {"dropped", d.samples_dropped},
                     {"stamps_replaced", clock_->replaced()},
                     {"clock_reanchored", clock_->reanchored()},
                     {"markers", {{"name", settings_.name + "-markers"},
                                  {"inlets", markers_->inlets().size()},
                                  {"pushed", m.pushed},
                                  {"dropped", m.samples_dropped}}}};
}

std::string LslSinkSettings::summary() const {
  if (!enabled) return "off";
  return "outlets \"" + name + "\" and \"" + name + "-markers\" (source_id " + source_id + ", " +
         (loopback_only ? "this machine only" : "the network") + ")";
}

std::unique_ptr<FrameSink> LslSinkSettings::make(const SinkContext&) const {
  if (!enabled) return nullptr;
  return std::make_unique<LslSink>(*this);
}

namespace {

constexpr std::string_view keys[] = {"enabled", "name", "type", "source_id", "channel_format", "loopback_only", "dejitter",
                                     "config"};

std::unique_ptr<SinkSettings> read(const toml::table* l, const pipeline::TomlReader& r, const DaemonConfig& c) {
  auto settings = std::make_unique<LslSinkSettings>();
  auto& s = *settings;
  // Stable across restarts: the stream id unless given.
  s.source_id = c.stream_id;
  if (!l) return settings;
  s.enabled = r.boolean(*l, "lsl.", "enabled").value_or(s.enabled);
  // Inlets find the streams by these: an empty one matches nothing.
  for (auto [key, value] : {std::pair{"name", &s.name}, std::pair{"type", &s.type}, std::pair{"source_id", &s.source_id}}) {
    *value = r.string(*l, "lsl.", key).value_or(*value);
    if (l->get(key) && value->empty()) r.fail(l->get(key), std::string("lsl.") + key, "must not be empty");
  }
  const auto format = r.string(*l, "lsl.", "channel_format").value_or("double64");
  if (format == "double64") {
    s.channel_format = lsl::ChannelFormat::double64;
  } else if (format == "float32") {
    s.channel_format = lsl::ChannelFormat::float32;
  } else {
    r.fail(l->get("channel_format"), "lsl.channel_format", "'" + format + "': expected \"double64\" or \"float32\"");
  }
  s.loopback_only = r.boolean(*l, "lsl.", "loopback_only").value_or(s.loopback_only);
  s.dejitter = r.boolean(*l, "lsl.", "dejitter").value_or(s.dejitter);
  if (const auto api = r.string(*l, "lsl.", "config")) {
    if (api->empty()) r.fail(l->get("config"), "lsl.config", "must name an lsl_api.cfg");
    s.api_file = *api;
    if (s.api_file.is_relative()) s.api_file = c.file.parent_path() / s.api_file;
    if (!std::filesystem::is_regular_file(s.api_file)) r.fail(l->get("config"), "lsl.config", s.api_file.string() + " does not exist");
    try {
      s.api = lsl::load_lsl_config(s.api_file);
    } catch (const std::exception& e) {
      r.fail(l->get("config"), "lsl.config", e.what());
    }
  } else {
    // Without the key, the file every liblsl program of the lab reads.
    try {
      s.api = lsl::load_lsl_config();
    } catch (const std::exception& e) {
      r.fail(l, "lsl.config", std::string("liblsl's configuration: ") + e.what());
    }
  }
  return settings;
}

}  // namespace

extern const SinkType lsl_sink_type{.table = "lsl", .title = "LSL", .keys = keys, .read = read};

}  // namespace dnfkit::daemon
