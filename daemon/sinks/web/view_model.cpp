#include "sinks/web/view_model.hpp"

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstring>
#include <limits>

#include "dnfkit/pipeline/channels.hpp"

namespace dnfkit::daemon::web {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr float kNaNf = std::numeric_limits<float>::quiet_NaN();
// The guard's notes a view keeps: the latest say what it does now.
constexpr std::size_t kNotesKept = 20;

template <class T>
void put(std::string& out, T value) {
  char bytes[sizeof(T)];
  std::memcpy(bytes, &value, sizeof(T));  // little endian: the hosts dnfkitd builds for
  out.append(bytes, sizeof(T));
}

// The channels' indices, padded to 8 bytes.
void put_channels(std::string& m, const std::vector<std::size_t>& list) {
  for (const auto c : list) put<std::uint32_t>(m, static_cast<std::uint32_t>(c));
  if (list.size() % 2 == 1) put<std::uint32_t>(m, 0);
}

std::vector<std::size_t> chosen(const std::vector<bool>& shown) {
  std::vector<std::size_t> list;
  for (std::size_t c = 0; c < shown.size(); ++c) {
    if (shown[c]) list.push_back(c);
  }
  return list;
}

}  // namespace

ViewModel::ViewModel(const StreamDescription& stream, bool token_required) : fs_(stream.fs) {
  bucket_samples_ = std::max<std::size_t>(1, static_cast<std::size_t>(std::ceil(fs_ / kBucketsPerSecond)));
  hello_ = {{"type", "hello"},
            {"stream_id", stream.id},
            {"fs", fs_},
            {"bucket_samples", bucket_samples_},
            {"history_seconds", kHistorySeconds},
            {"token_required", token_required}};
  auto& jc = hello_["channels"] = nlohmann::json::array();
  auto& js = hello_["series"] = nlohmann::json::array();
  std::vector<std::string> labels;
  for (const auto& r : stream.raw) labels.push_back(r.label);
  const auto raw_index = [&](const std::string& name) { return pipeline::find_channel(labels, name, "web view"); };
  double mains = 0;
  for (std::size_t k = 0; k < stream.cleaned.size(); ++k) {
    const auto& s = stream.cleaned_settings[k];
    if (s.value("output", "") != "dnf") continue;
    Channel c;
    c.label = stream.cleaned[k].label;
    c.unit = stream.cleaned[k].unit;
    c.output = k;
    c.signal = raw_index(s["signal"].get<std::string>());
    const auto& refs = s["reference"];
    std::vector<std::string> names = refs.is_array() ? refs.get<std::vector<std::string>>() : std::vector{refs.get<std::string>()};
    for (const auto& r : names) c.references.push_back(raw_index(r));
    c.delay = s["filter"].value("delay_samples", std::size_t{0});
    mains = s["filter"].value("mains_hz", 0.0);
    c.first_series = series_;
    const auto add = [&](const std::string& kind, const std::string& source) {
      js.push_back({{"channel", channels_.size()}, {"kind", kind}, {"source", source}});
      ++series_;
    };
    add("signal", s["signal"].get<std::string>());
    for (const auto& r : names) add("reference", r);
    add("output", c.label);
    add("remover", c.label);
    jc.push_back({{"label", c.label}, {"unit", c.unit}, {"signal", s["signal"]}, {"references", names},
                  {"delay_samples", c.delay}, {"warmup_samples", s["filter"].value("warmup_samples", std::size_t{0})},
                  {"first_series", c.first_series}, {"series", names.size() + 3}});
    channels_.push_back(std::move(c));
  }
  hello_["mains_hz"] = mains;
  if (stream.trigger) trigger_ = stream.cleaned.size();
  hello_["trigger"] = stream.trigger ? nlohmann::json(stream.trigger->label) : nlohmann::json();
  record_width_ = 1 + series_ + (trigger_ ? 1 : 0);
  for (const auto& c : channels_) {
    for (std::size_t k = 0; k < c.references.size() + 3; ++k) {
      const bool input = k < 1 + c.references.size();
      auto& line = delays_.emplace_back(input ? c.delay + 1 : 1);
      for (std::size_t n = 0; n < line.size(); ++n) line.push(kNaN);  // nothing to show until the line is full
    }
  }
  bucket_minmax_.assign(2 * series_, kNaNf);
  last_values_.assign(series_, kNaN);
  nperseg_ = std::bit_ceil(static_cast<std::size_t>(std::max(16.0, std::round(fs_))));
  spectrum_length_ = static_cast<std::size_t>(kSpectrumSeconds) * nperseg_;
  spectrum_rings_.assign(2 * channels_.size(), std::vector<float>(spectrum_length_, 0.0F));
  spectra_.assign(2 * channels_.size() * (nperseg_ / 2 + 1), kNaNf);
  welch_.emplace(dsp::WelchConfig{.fs = fs_, .window = {}, .nperseg = nperseg_, .noverlap = {}, .nfft = {},
                                  .detrend = dsp::Detrend::constant, .scaling = dsp::SpectrumScaling::density,
                                  .average = dsp::SpectrumAverage::mean});
}

void ViewModel::pack(std::uint64_t sample, std::span<const double> raw, std::span<const double> cleaned,
                     std::span<const double> removers, std::span<double> record) const {
  double* r = record.data();
  r[0] = static_cast<double>(sample);
  double* v = r + 1;
  for (std::size_t c = 0; c < channels_.size(); ++c) {
    const auto& ch = channels_[c];
    *v++ = raw[ch.signal];
    for (const auto ref : ch.references) *v++ = raw[ref];
    *v++ = cleaned[ch.output];
    *v++ = removers.empty() ? kNaN : removers[c];
  }
  if (trigger_) *v = cleaned[*trigger_];
}

void ViewModel::finish_bucket() {
  if (bucket_index_ == ~std::uint64_t{0}) return;
  history_.push_back({static_cast<double>(bucket_first_), bucket_minmax_});
  ++new_buckets_;
  const auto keep = static_cast<std::size_t>(kHistorySeconds * fs_ / static_cast<double>(bucket_samples_)) + 1;
  while (history_.size() > keep) history_.pop_front();
  new_buckets_ = std::min(new_buckets_, history_.size());
  std::fill(bucket_minmax_.begin(), bucket_minmax_.end(), kNaNf);
  bucket_index_ = ~std::uint64_t{0};
}

void ViewModel::take(std::span<const double> record) {
  const auto sample = static_cast<std::uint64_t>(record[0]);
  const double* values = record.data() + 1;
  // Buckets are aligned to the counter, so that a gap ends one.
  const auto index = sample / bucket_samples_;
  if (index != bucket_index_) {
    finish_bucket();
    bucket_index_ = index;
    bucket_first_ = sample;
  }
  for (std::size_t s = 0; s < series_; ++s) {
    delays_[s].push(values[s]);
    const double v = delays_[s][delays_[s].size() - 1];
    last_values_[s] = v;
    if (!std::isfinite(v)) continue;
    const auto f = static_cast<float>(v);
    float& lo = bucket_minmax_[2 * s];
    float& hi = bucket_minmax_[2 * s + 1];
    if (std::isnan(lo) || f < lo) lo = f;
    if (std::isnan(hi) || f > hi) hi = f;
  }
  for (std::size_t c = 0; c < channels_.size(); ++c) {
    const auto& ch = channels_[c];
    spectrum_rings_[2 * c][spectrum_at_] = static_cast<float>(values[ch.first_series]);
    spectrum_rings_[2 * c + 1][spectrum_at_] = static_cast<float>(values[ch.first_series + 1 + ch.references.size()]);
  }
  spectrum_at_ = (spectrum_at_ + 1) % spectrum_length_;
  spectrum_filled_ = std::min(spectrum_filled_ + 1, spectrum_length_);
  if (trigger_ && trigger_events_.onset(values[series_])) {
    trigger_onsets_.push_back(sample);
    marks_changed_ = true;
  }
  last_sample_ = sample;
}

void ViewModel::add_gap(GapMark gap) {
  (gap.bridged ? bridged_ : restarts_) += 1;
  if (!gap.bridged) finish_bucket();
  gaps_.push_back(std::move(gap));
  marks_changed_ = true;
}

void ViewModel::add_note(std::uint64_t sample, std::string text) {
  notes_.emplace_back(sample, std::move(text));
  marks_changed_ = true;
}

bool ViewModel::take_marks_changed() {
  // Marks older than the history are of no use to a view.
  const auto oldest = history_.empty() ? 0.0 : history_.front().first;
  while (!trigger_onsets_.empty() && static_cast<double>(trigger_onsets_.front()) < oldest) trigger_onsets_.pop_front();
  while (!gaps_.empty() && static_cast<double>(gaps_.front().first + gaps_.front().count) < oldest) gaps_.pop_front();
  while (notes_.size() > kNotesKept) notes_.pop_front();
  return std::exchange(marks_changed_, false);
}

// The ring from its oldest sample on, a group of the channels at a time, so
// that the view's thread never takes a core for long at once.
void ViewModel::compute_spectra(int group, const std::vector<bool>& wanted) {
  if (!spectra_ready()) return;
  const std::size_t n = spectrum_filled_, bins = nperseg_ / 2 + 1;
  spectrum_input_.resize(n);
  const std::size_t c0 = channels_.size() * static_cast<std::size_t>(group) / kSpectrumGroups;
  const std::size_t c1 = channels_.size() * static_cast<std::size_t>(group + 1) / kSpectrumGroups;
  for (std::size_t r = 2 * c0; r < 2 * c1; ++r) {
    if (r / 2 >= wanted.size() || !wanted[r / 2]) continue;
    const auto& ring = spectrum_rings_[r];
    bool finite = true;
    for (std::size_t k = 0; k < n; ++k) {
      spectrum_input_[k] = static_cast<double>(ring[(spectrum_at_ + spectrum_length_ - n + k) % spectrum_length_]);
      finite = finite && std::isfinite(spectrum_input_[k]);
    }
    float* out = spectra_.data() + r * bins;
    if (!finite) {
      std::fill(out, out + bins, kNaNf);
      continue;
    }
    const auto psd = welch_->estimate(spectrum_input_);
    for (std::size_t k = 0; k < bins; ++k) out[k] = static_cast<float>(psd.power[k]);
  }
}

Message ViewModel::hello() const { return std::make_shared<std::string>(hello_.dump()); }

Message ViewModel::traces(std::size_t from, const std::vector<bool>& shown) const {
  const auto list = chosen(shown);
  std::vector<std::size_t> picked;  // the series of those channels
  for (const auto c : list) {
    const auto& ch = channels_[c];
    for (std::size_t k = 0; k < ch.references.size() + 3; ++k) picked.push_back(ch.first_series + k);
  }
  const std::size_t b = history_.size() - from;
  auto m = std::make_shared<std::string>();
  m->reserve(24 + 4 * list.size() + 8 * (picked.size() + b) + 8 * b * picked.size());
  put<std::uint32_t>(*m, 1);
  put<std::uint32_t>(*m, static_cast<std::uint32_t>(picked.size()));
  put<std::uint32_t>(*m, static_cast<std::uint32_t>(b));
  put<std::uint32_t>(*m, static_cast<std::uint32_t>(list.size()));
  put_channels(*m, list);
  put<double>(*m, static_cast<double>(last_sample_));
  for (const auto s : picked) put<double>(*m, last_values_[s]);
  for (std::size_t k = from; k < history_.size(); ++k) put<double>(*m, history_[k].first);
  for (std::size_t k = from; k < history_.size(); ++k) {
    for (const auto s : picked) {
      put<float>(*m, history_[k].minmax[2 * s]);
      put<float>(*m, history_[k].minmax[2 * s + 1]);
    }
  }
  return m;
}

Message ViewModel::spectra(const std::vector<bool>& shown) const {
  const auto list = chosen(shown);
  const std::size_t bins = nperseg_ / 2 + 1;
  auto m = std::make_shared<std::string>();
  put<std::uint32_t>(*m, 2);
  put<std::uint32_t>(*m, static_cast<std::uint32_t>(list.size()));
  put<std::uint32_t>(*m, static_cast<std::uint32_t>(bins));
  put<std::uint32_t>(*m, 0);
  put_channels(*m, list);
  for (std::size_t k = 0; k < bins; ++k) {
    put<float>(*m, static_cast<float>(static_cast<double>(k) * fs_ / static_cast<double>(nperseg_)));
  }
  for (const auto c : list) m->append(reinterpret_cast<const char*>(spectra_.data() + 2 * c * bins), 2 * bins * sizeof(float));
  return m;
}

Message ViewModel::marks() const {
  nlohmann::json j{{"type", "marks"}, {"restarts", restarts_}, {"bridged", bridged_}};
  auto& g = j["gaps"] = nlohmann::json::array();
  for (const auto& x : gaps_) g.push_back({{"first", x.first}, {"count", x.count}, {"bridged", x.bridged}, {"reason", x.reason}});
  j["triggers"] = trigger_onsets_;
  auto& n = j["notes"] = nlohmann::json::array();
  for (const auto& [sample, text] : notes_) n.push_back({{"sample", sample}, {"text", text}});
  return std::make_shared<std::string>(j.dump());
}

}  // namespace dnfkit::daemon::web
