#include "dnfkit/io/attys_protocol.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <stdexcept>

namespace dnfkit::io::attys {
namespace {

constexpr double kGravity = 9.80665;
constexpr double kMagFullScale = 4800e-6;  // T
constexpr char kAlphabet[] = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";

std::uint32_t u24(std::span<const std::uint8_t> b, std::size_t at) {
  return static_cast<std::uint32_t>(b[at]) | static_cast<std::uint32_t>(b[at + 1]) << 8 |
         static_cast<std::uint32_t>(b[at + 2]) << 16;
}
std::uint16_t u16(std::span<const std::uint8_t> b, std::size_t at) {
  return static_cast<std::uint16_t>(b[at] | b[at + 1] << 8);
}
void put24(std::span<std::uint8_t> b, std::size_t at, std::uint32_t v) {
  b[at] = static_cast<std::uint8_t>(v);
  b[at + 1] = static_cast<std::uint8_t>(v >> 8);
  b[at + 2] = static_cast<std::uint8_t>(v >> 16);
}
void put16(std::span<std::uint8_t> b, std::size_t at, std::uint16_t v) {
  b[at] = static_cast<std::uint8_t>(v);
  b[at + 1] = static_cast<std::uint8_t>(v >> 8);
}

double accel(std::uint16_t code, int range) { return (code - 32768.0) / 32768.0 * accel_full_scale_g(range) * kGravity; }
double mag(std::uint16_t code) { return (code - 32768.0) / 32768.0 * kMagFullScale; }

void fill_gpio(Sample& s, std::uint8_t gpio) {
  s.gpio = gpio;
  s.din0 = (gpio & 0x20) != 0;
  s.din1 = (gpio & 0x40) != 0;
  s.charging = (gpio & 0x80) != 0;
}

}  // namespace

double rate_hz(Rate r) {
  switch (r) {
    case Rate::hz125: return 125.0;
    case Rate::hz250: return 250.0;
    case Rate::hz500: return 500.0;
  }
  return 0.0;
}

Rate rate_from_hz(double hz) {
  if (hz == 125.0) return Rate::hz125;
  if (hz == 250.0) return Rate::hz250;
  if (hz == 500.0) return Rate::hz500;
  throw std::invalid_argument("Attys: no sampling rate of " + std::to_string(hz) + " Hz (125, 250 or 500)");
}

double gain_factor(int index) {
  constexpr double gains[] = {6, 1, 2, 3, 4, 8, 12};
  if (index < 0 || index > 6) throw std::invalid_argument("Attys: gain index " + std::to_string(index) + " is not 0..6");
  return gains[index];
}

int gain_index(double factor) {
  for (int i = 0; i <= 6; ++i) {
    if (gain_factor(i) == factor) return i;
  }
  char text[32];  // shortest round trip: 5, not std::to_string's 5.000000
  const auto printed = std::to_chars(text, text + sizeof text, factor).ptr;
  throw std::invalid_argument("Attys: no gain x" + std::string(text, printed) + " (1, 2, 3, 4, 6, 8, 12)");
}

double accel_full_scale_g(int range) {
  if (range < 0 || range > 3) throw std::invalid_argument("Attys: accelerometer range " + std::to_string(range) + " is not 0..3");
  return 2.0 * (1 << range);
}

std::array<std::string, 8> startup_commands(const Settings& s) {
  return {"x=0",
          "d=1",
          "r=" + std::to_string(static_cast<int>(s.rate)),
          "t=" + std::to_string(s.accel_range),
          "a=" + std::to_string(s.gain1 << 4 | s.mux1),
          "b=" + std::to_string(s.gain2 << 4 | s.mux2),
          "c=" + std::to_string(s.currents),
          "i=" + std::to_string(s.bias)};
}

double code_to_volts(std::uint32_t code, int gain) {
  return (static_cast<double>(code) - 8388608.0) / 8388608.0 * kReference / gain_factor(gain);
}

std::uint32_t volts_to_code(double volts, int gain) {
  const double code = std::round(volts * gain_factor(gain) / kReference * 8388608.0 + 8388608.0);
  return static_cast<std::uint32_t>(std::clamp(std::isfinite(code) ? code : 8388608.0, 0.0, 16777215.0));
}

std::string base64_encode(std::span<const std::uint8_t> b) {
  std::string out;
  for (std::size_t i = 0; i < b.size(); i += 3) {
    const std::uint32_t b1 = i + 1 < b.size() ? b[i + 1] : 0u, b2 = i + 2 < b.size() ? b[i + 2] : 0u;
    const std::uint32_t n = static_cast<std::uint32_t>(b[i]) << 16 | b1 << 8 | b2;
    out += kAlphabet[n >> 18 & 63];
    out += kAlphabet[n >> 12 & 63];
    out += i + 1 < b.size() ? kAlphabet[n >> 6 & 63] : '=';
    out += i + 2 < b.size() ? kAlphabet[n & 63] : '=';
  }
  return out;
}

std::optional<std::string> base64_decode(std::string_view text) {
  if (text.size() % 4 != 0) return std::nullopt;
  std::string out;
  for (std::size_t i = 0; i < text.size(); i += 4) {
    std::uint32_t n = 0;
    int pad = 0;
    for (std::size_t k = 0; k < 4; ++k) {
      const char c = text[i + k];
      std::uint32_t v = 0;
      if (c == '=' && i + 4 == text.size() && k >= 2) {
        ++pad;
      } else if (pad > 0) {
        return std::nullopt;  // data after padding
      } else if (const char* p = std::find(kAlphabet, kAlphabet + 64, c); p != kAlphabet + 64 && c != '\0') {
        v = static_cast<std::uint32_t>(p - kAlphabet);
      } else {
        return std::nullopt;
      }
      n = n << 6 | v;
    }
    out += static_cast<char>(n >> 16 & 0xff);
    if (pad < 2) out += static_cast<char>(n >> 8 & 0xff);
    if (pad < 1) out += static_cast<char>(n & 0xff);
  }
  return out;
}

std::optional<Decoded> decode_base64(std::string_view line, const Settings& s, bool high_speed) {
  if (line.size() != kLineChars) return std::nullopt;
  const auto text = base64_decode(line);
  if (!text || text->size() != kFrameBytes) return std::nullopt;
  const std::span<const std::uint8_t> b(reinterpret_cast<const std::uint8_t*>(text->data()), text->size());
  Decoded d;
  if (!high_speed) {
    auto& x = d.samples[0];
    x.ch1_code = u24(b, 0);
    x.ch2_code = u24(b, 3);
    fill_gpio(x, b[6]);
    x.timestamp = b[7];
    for (std::size_t k = 0; k < 3; ++k) {
      x.accel[k] = accel(u16(b, 8 + 2 * k), s.accel_range);
      x.mag[k] = mag(u16(b, 14 + 2 * k));
    }
    d.count = 1;
  } else {
    for (std::size_t n = 0; n < 2; ++n) {
      auto& x = d.samples[n];
      x.ch1_code = u24(b, 6 * n);
      x.ch2_code = u24(b, 6 * n + 3);
      fill_gpio(x, b[12]);
      x.timestamp = b[13];
      for (std::size_t k = 0; k < 3; ++k) x.accel[k] = accel(u16(b, 14 + 2 * k), s.accel_range);
    }
    d.count = 2;
  }
  for (std::size_t n = 0; n < d.count; ++n) {
    d.samples[n].ch1 = code_to_volts(d.samples[n].ch1_code, s.gain1);
    d.samples[n].ch2 = code_to_volts(d.samples[n].ch2_code, s.gain2);
  }
  return d;
}

std::optional<Decoded> decode_text(std::string_view line, const Settings& s) {
  // 01,TT,AX,AY,AZ,MX,MY,MZ,C1,C2,GG with the widths 2,2,4x6,6,6,2.
  constexpr std::size_t widths[] = {2, 2, 4, 4, 4, 4, 4, 4, 6, 6, 2};
  std::uint32_t v[11] = {};
  std::size_t pos = 0;
  for (std::size_t f = 0; f < 11; ++f) {
    if (pos + widths[f] > line.size()) return std::nullopt;
    const auto [end, ec] = std::from_chars(line.data() + pos, line.data() + pos + widths[f], v[f], 16);
    if (ec != std::errc() || end != line.data() + pos + widths[f]) return std::nullopt;
    pos += widths[f];
    if (f < 10) {
      if (pos >= line.size() || line[pos] != ',') return std::nullopt;
      ++pos;
    }
  }
  if (pos != line.size() || v[0] != 1) return std::nullopt;
  Decoded d;
  auto& x = d.samples[0];
  x.timestamp = static_cast<std::uint8_t>(v[1]);
  for (std::size_t k = 0; k < 3; ++k) {
    x.accel[k] = accel(static_cast<std::uint16_t>(v[2 + k]), s.accel_range);
    x.mag[k] = mag(static_cast<std::uint16_t>(v[5 + k]));
  }
  x.ch1_code = v[8];
  x.ch2_code = v[9];
  fill_gpio(x, static_cast<std::uint8_t>(v[10]));
  x.ch1 = code_to_volts(x.ch1_code, s.gain1);
  x.ch2 = code_to_volts(x.ch2_code, s.gain2);
  d.count = 1;
  return d;
}

std::array<std::uint8_t, kFrameBytes> pack_frame(const FrameFields& f, bool high_speed) {
  std::array<std::uint8_t, kFrameBytes> b{};
  if (!high_speed) {
    put24(b, 0, f.ch1a);
    put24(b, 3, f.ch2a);
    b[6] = f.gpio;
    b[7] = f.timestamp;
    for (std::size_t k = 0; k < 3; ++k) {
      put16(b, 8 + 2 * k, f.accel[k]);
      put16(b, 14 + 2 * k, f.mag[k]);
    }
  } else {
    put24(b, 0, f.ch1a);
    put24(b, 3, f.ch2a);
    put24(b, 6, f.ch1b);
    put24(b, 9, f.ch2b);
    b[12] = f.gpio;
    b[13] = f.timestamp;
    for (std::size_t k = 0; k < 3; ++k) put16(b, 14 + 2 * k, f.accel[k]);
  }
  return b;
}

std::string base64_line(std::span<const std::uint8_t> bytes) { return base64_encode(bytes) + "\r\n"; }

std::string text_line(const FrameFields& f) {
  char line[64];
  std::snprintf(line, sizeof line, "01,%02x,%04x,%04x,%04x,%04x,%04x,%04x,%06x,%06x,%02x\r\n", f.timestamp, f.accel[0],
                f.accel[1], f.accel[2], f.mag[0], f.mag[1], f.mag[2], f.ch1a, f.ch2a, f.gpio);
  return line;
}

std::size_t TimestampTracker::update(std::uint8_t ts) {
  resynced_ = false;
  std::size_t lost = 0;
  if (expected_) {
    const auto d = static_cast<std::uint8_t>(ts - *expected_);  // modulo 256
    if (d > 0 && d < 128) {
      lost = d;
    } else if (d != 0) {
      resynced_ = true;  // a step back, or too far to tell: start again here
    }
  }
  expected_ = static_cast<std::uint8_t>(ts + 1);
  return lost;
}

std::size_t ArrivalTracker::update(double arrival) {
  if (!first_) {
    first_ = arrival;
    received_ = 1;
    return 0;
  }
  ++received_;
  const double expected = (arrival - *first_) / period_ + 1.0;
  const auto got = static_cast<double>(received_);
  if (got > expected) {
    // Ahead of the host clock (a fast crystal, a burst): re-anchor.
    first_ = arrival - (got - 1.0) * period_;
    return 0;
  }
  // A silence of more than 25 line periods (100 ms at 250 lines/s) beyond
  // this line's due time: the missing lines were lost.
  const double deficit = expected - got;
  if (deficit <= 25.0) return 0;
  const auto lost = static_cast<std::size_t>(std::floor(deficit));
  received_ += lost;
  return lost;
}

}  // namespace dnfkit::io::attys
