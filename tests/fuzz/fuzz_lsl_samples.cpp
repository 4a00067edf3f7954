// The sample format of LSL protocol 1.10 (lsl/private/dnfkit/lsl/protocol.hpp's
// SampleDecoder) on the bytes an outlet sends after its test patterns.
// Input: a byte choosing the channel format and byte order, a byte of
// channel count (0..31), a byte of piece size, then the stream. The stream
// is decoded at once and again in pieces: the same samples (bit for bit)
// and the same error at the same sample either way.

#include <bit>
#include <cstring>
#include <vector>

#include "dnfkit/lsl/protocol.hpp"
#include "fuzz_support.hpp"

namespace {

using namespace dnfkit::lsl;

struct Decoded {
  std::vector<std::uint64_t> numbers;  // timestamps' and values' bits, strings' bytes
  std::string error;
};

Decoded decode(ChannelFormat format, std::uint32_t channels, bool big_endian, std::span<const std::uint8_t> stream, std::size_t piece) {
  Decoded out;
  SampleDecoder decoder(format, channels, 100.0, big_endian, 4096);
  try {
    for (std::size_t at = 0; at < stream.size(); at += piece) {
      auto input = stream.subspan(at, std::min(piece, stream.size() - at));
      while (decoder.next(input)) {
        out.numbers.push_back(std::bit_cast<std::uint64_t>(decoder.timestamp()));
        for (const double v : decoder.values()) out.numbers.push_back(std::bit_cast<std::uint64_t>(v));
        for (const auto& s : decoder.strings()) {
          out.numbers.push_back(s.size());
          for (const char c : s) out.numbers.push_back(static_cast<unsigned char>(c));
        }
      }
      dnfkit::fuzz::check(input.empty(), "the decoder takes every byte it is given");
    }
  } catch (const std::runtime_error& e) {
    out.error = e.what();
  }
  return out;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace dnfkit;
  if (size < 3) return 0;
  constexpr ChannelFormat formats[] = {ChannelFormat::float32, ChannelFormat::double64, ChannelFormat::string,
                                       ChannelFormat::int32,   ChannelFormat::int16,    ChannelFormat::int8,
                                       ChannelFormat::int64};
  const auto format = formats[data[0] % 7];
  const bool big_endian = (data[0] & 0x80) != 0;
  const std::uint32_t channels = data[1] % 32;
  const std::size_t piece = 1 + data[2] % 97;
  const auto stream = fuzz::bytes(data + 3, size - 3);
  const auto whole = decode(format, channels, big_endian, stream, stream.size() + 1);
  const auto pieces = decode(format, channels, big_endian, stream, piece);
  fuzz::check(whole.numbers == pieces.numbers, "pieces of any size decode to the same samples");
  fuzz::check(whole.error == pieces.error, "and fail at the same sample");
  return 0;
}
