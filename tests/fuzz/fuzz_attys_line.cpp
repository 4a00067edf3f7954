// The Attys decoders on a link's bytes. The source's own line splitter
// (FrameReader in io/src/attys_source.cpp) is internal to it, so lines are
// split here the same way: at LF, a frame line ending in CR LF, "OK" being
// the device's acknowledgement. Each line goes through the base64 decoder
// in the host's layout, the legacy text decoder and the drop detectors.
//
// Input: two bytes of host settings (rate, gains, accelerometer range),
// then the link's bytes.

#include <cmath>

#include "dnfkit/io/attys_protocol.hpp"
#include "fuzz_support.hpp"

namespace {

using namespace dnfkit;
using namespace dnfkit::io;

attys::Settings settings_from(std::uint8_t a, std::uint8_t b) {
  attys::Settings s;
  s.rate = static_cast<attys::Rate>(a % 3);
  s.gain1 = (a >> 2) % 7;
  s.gain2 = b % 7;
  s.accel_range = (b >> 3) % 4;
  return s;
}

void check_decoded(const attys::Decoded& d, std::size_t expected_count) {
  fuzz::check(d.count == expected_count, "samples per decoded line");
  for (std::size_t k = 0; k < d.count; ++k) {
    const auto& s = d.samples[k];
    fuzz::check(s.ch1_code < (1u << 24) && s.ch2_code < (1u << 24), "24-bit ADC codes");
    bool finite = std::isfinite(s.ch1) && std::isfinite(s.ch2);
    for (const double v : s.accel) finite = finite && std::isfinite(v);
    for (const double v : s.mag) finite = finite && std::isfinite(v);
    fuzz::check(finite, "finite values in SI units");
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size < 2) return 0;
  const auto settings = settings_from(data[0], data[1]);
  const bool high_speed = settings.rate == attys::Rate::hz500;
  std::string_view link = fuzz::text(fuzz::bytes(data + 2, size - 2));

  attys::TimestampTracker timestamps;
  attys::ArrivalTracker arrivals(2.0 / attys::rate_hz(settings.rate));
  double arrival = 0.0;
  for (std::size_t lf; (lf = link.find('\n')) != std::string_view::npos; link.remove_prefix(lf + 1)) {
    std::string_view line = link.substr(0, lf);
    const bool crlf = !line.empty() && line.back() == '\r';
    if (crlf) line.remove_suffix(1);
    if (line.empty() || line == "OK") continue;

    if (const auto decoded = attys::decode_base64(line, settings, high_speed)) {
      check_decoded(*decoded, high_speed ? 2 : 1);
      fuzz::check(attys::base64_decode(line).has_value(), "a decoded frame is valid base64");
      // Bursty links: the line's first byte says how late it arrives.
      arrival += static_cast<double>(static_cast<unsigned char>(line[0])) / 64.0 / attys::rate_hz(settings.rate);
      const auto lost = high_speed ? arrivals.update(arrival) : timestamps.update(decoded->samples[0].timestamp);
      fuzz::check(high_speed || lost < 128, "a timestamp gap is below 128 samples");
    }
    if (const auto decoded = attys::decode_text(line, settings)) check_decoded(*decoded, 1);
    if (const auto bytes = attys::base64_decode(line)) {
      const std::span<const std::uint8_t> raw(reinterpret_cast<const std::uint8_t*>(bytes->data()), bytes->size());
      fuzz::check(attys::base64_decode(attys::base64_encode(raw)) == bytes, "base64 round trip");
    }
  }
  return 0;
}
