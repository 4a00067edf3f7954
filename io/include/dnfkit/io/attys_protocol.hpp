#pragma once
// The Attys wire protocol (../shared/docs/attys-protocol.md), without I/O:
// commands, frame encoding and decoding (base64 standard and 500 Hz
// high-speed layouts, legacy text), unit conversion and drop detection.
// Shared by the Attys source and the Attys emulator.

#include <array>
#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <string_view>

namespace dnfkit::io::attys {

constexpr double kReference = 2.42;  ///< V, the ADC's internal reference
constexpr std::size_t kFrameBytes = 20;
constexpr std::size_t kLineChars = 28;  ///< base64 of 20 bytes, one '=' of padding

enum class Rate { hz125 = 0, hz250 = 1, hz500 = 2 };
double rate_hz(Rate r);
Rate rate_from_hz(double hz);  ///< throws for other rates

/// Gain index (a=/b= bits 4..6) to gain factor: 0->6, 1->1, 2->2, 3->3, 4->4, 5->8, 6->12.
double gain_factor(int index);
int gain_index(double factor);  ///< throws for gains the device lacks
double accel_full_scale_g(int range);  ///< t=0..3 -> 2, 4, 8, 16 g

/// The host's settings: what it sends, and what converts the codes.
struct Settings {
  Rate rate = Rate::hz250;
  int gain1 = 1, gain2 = 1;  ///< gain indices (x1 = index 1)
  int mux1 = 0, mux2 = 0;
  int accel_range = 3;  ///< 16 g
  int currents = 0, bias = 0;
};

/// The start-up commands in order (x=0, d=1, r=, t=, a=, b=, c=, i=), each
/// without its line end; x=1 follows separately.
std::array<std::string, 8> startup_commands(const Settings& s);

/// One sample as the device measured it (codes) and in SI units.
struct Sample {
  std::uint32_t ch1_code = 0x800000, ch2_code = 0x800000;
  double ch1 = 0, ch2 = 0;  ///< V
  std::uint8_t gpio = 0;
  bool din0 = false, din1 = false, charging = false;
  std::uint8_t timestamp = 0;
  std::array<double, 3> accel{};  ///< m/s^2
  std::array<double, 3> mag{};    ///< T (zero in high-speed frames)
};

/// A decoded line: one sample (standard, text) or two (high-speed).
struct Decoded {
  std::array<Sample, 2> samples;
  std::size_t count = 0;
};

/// Decodes one line (without CR LF) of base64 data; nullopt when it is not
/// exactly 28 valid characters. high_speed: the 500 Hz layout.
std::optional<Decoded> decode_base64(std::string_view line, const Settings& s, bool high_speed);
/// Decodes one legacy text line `01,TT,AX,AY,AZ,MX,MY,MZ,C1,C2,GG`.
std::optional<Decoded> decode_text(std::string_view line, const Settings& s);

/// Code (offset binary) to volts for a gain index, and back (clamped).
double code_to_volts(std::uint32_t code, int gain_index);
std::uint32_t volts_to_code(double volts, int gain_index);

/// The device side: a standard or high-speed frame as bytes, and as a line
/// with CR LF.
struct FrameFields {
  std::uint32_t ch1a = 0x800000, ch2a = 0x800000, ch1b = 0x800000, ch2b = 0x800000;
  std::uint8_t gpio = 0, timestamp = 0;
  std::array<std::uint16_t, 3> accel{0x8000, 0x8000, 0x8000}, mag{0x8000, 0x8000, 0x8000};
};
std::array<std::uint8_t, kFrameBytes> pack_frame(const FrameFields& f, bool high_speed);
std::string base64_line(std::span<const std::uint8_t> bytes);  ///< with CR LF
std::string text_line(const FrameFields& f);                    ///< with CR LF

std::string base64_encode(std::span<const std::uint8_t> bytes);
/// nullopt for a character outside the standard alphabet or a bad length.
std::optional<std::string> base64_decode(std::string_view text);

/// Drop detection from the 8-bit timestamp, modulo 256 (the 255 -> 0 wrap
/// is an ordinary step). The first frame synchronises.
class TimestampTracker {
 public:
  /// Returns the number of samples lost before this frame (0 if none).
  /// A jump of 128 or more backwards-or-forwards is taken as a resync (the
  /// counter cannot tell) and reported as 0 with resynced() true.
  std::size_t update(std::uint8_t timestamp);
  void reset() { expected_.reset(); }
  [[nodiscard]] bool resynced() const noexcept { return resynced_; }

 private:
  std::optional<std::uint8_t> expected_;
  bool resynced_ = false;
};

/// Drop detection by arrival time (500 Hz, whose timestamp byte is stale):
/// lines should arrive every `period` seconds; a silence of more than
/// `tolerance` periods beyond the running lateness means lost lines. Bursty
/// links deliver several lines at once, so only a lasting deficit counts.
class ArrivalTracker {
 public:
  explicit ArrivalTracker(double line_period_seconds) : period_(line_period_seconds) {}
  /// arrival in seconds since any origin; returns the lines lost before this one.
  std::size_t update(double arrival);
  void reset() { first_.reset(); received_ = 0; }

 private:
  double period_;
  std::optional<double> first_;
  std::size_t received_ = 0;
};

}  // namespace dnfkit::io::attys
