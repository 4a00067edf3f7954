#include "dnfkit/io/attys_emulator.hpp"

#include <fcntl.h>
#include <poll.h>
#include <termios.h>
#include <unistd.h>

#include <cctype>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <random>
#include <stdexcept>
#include <thread>

namespace dnfkit::io {
namespace {

using Clock = std::chrono::steady_clock;

}  // namespace

AttysEmulator::AttysEmulator(AttysEmulatorConfig config) : config_(std::move(config)) {
  if (!config_.signal) throw std::invalid_argument("Attys emulator: no signal to play");
}

AttysEmulator::~AttysEmulator() { close_pty(); }

std::filesystem::path AttysEmulator::open() {
  master_ = ::posix_openpt(O_RDWR | O_NOCTTY | O_CLOEXEC);
  if (master_ < 0 || ::grantpt(master_) != 0 || ::unlockpt(master_) != 0) {
    throw std::runtime_error(std::string("Attys emulator: cannot create a pty: ") + std::strerror(errno));
  }
  slave_path_ = ::ptsname(master_);
  // Hold the slave open in raw mode: no echo of our frames back to us, no
  // hang-up when the host closes its side.
  slave_ = ::open(slave_path_.c_str(), O_RDWR | O_NOCTTY | O_CLOEXEC);
  if (slave_ < 0) throw std::runtime_error("Attys emulator: cannot open " + slave_path_.string());
  termios t{};
  ::tcgetattr(slave_, &t);
  ::cfmakeraw(&t);
  ::tcsetattr(slave_, TCSANOW, &t);
  ::fcntl(master_, F_SETFL, ::fcntl(master_, F_GETFL) | O_NONBLOCK);
  if (!config_.link.empty()) {
    std::error_code ignored;
    std::filesystem::remove(config_.link, ignored);
    std::filesystem::create_symlink(slave_path_, config_.link);
  }
  return slave_path_;
}

void AttysEmulator::close_pty() {
  if (master_ >= 0) ::close(master_);
  if (slave_ >= 0) ::close(slave_);
  master_ = slave_ = -1;
  if (!config_.link.empty()) {
    std::error_code ignored;
    std::filesystem::remove(config_.link, ignored);
  }
}

void AttysEmulator::send(const std::string& text) {
  if (master_ < 0) return;
  // A full buffer (nobody reading) loses the line, as a radio link would.
  (void)!::write(master_, text.data(), text.size());
}

void AttysEmulator::handle_command(const std::string& line) {
  ++counters_.commands;
  const char letter = static_cast<char>(std::tolower(static_cast<unsigned char>(line[0])));
  char* end = nullptr;
  const long value = std::strtol(line.c_str() + 2, &end, 10);
  const auto ok = [&] {
    if (!ok_enabled_) return;
    if (streaming_) {
      ++held_oks_;  // only sent while not streaming
    } else {
      send("OK\r\n");
    }
  };
  switch (letter) {
    case 'a': gain1_ = static_cast<int>((value >> 4) & 7) % 7; ok(); break;
    case 'b': gain2_ = static_cast<int>((value >> 4) & 7) % 7; ok(); break;
    case 'c': case 'i': ok(); break;
    case 'r': rate_ = static_cast<attys::Rate>(std::clamp(value, 0L, 2L)); ok(); break;
    case 't': accel_range_ = static_cast<int>(value & 3); ok(); break;
    case 'd': binary_ = value != 0; ok(); break;
    case 'v': ok_enabled_ = value != 0; ok(); break;
    case 'x':
      if (value == 0) {
        streaming_ = false;
        for (; held_oks_ > 0; --held_oks_) send("OK\r\n");
        ok();
      } else {
        streaming_ = true;
      }
      break;
    default:
      ++counters_.errors;
      send("ERR\r\n");
  }
}

void AttysEmulator::emit_sample() {
  static thread_local std::mt19937_64 rng(config_.faults.seed);
  std::uniform_real_distribution<double> chance(0.0, 1.0);
  const bool high_speed = rate_ == attys::Rate::hz500;
  const auto fields_of = [&](std::uint64_t n) {
    const auto [v1, v2] = config_.signal(n);
    return std::pair{attys::volts_to_code(v1, gain1_), attys::volts_to_code(v2, gain2_)};
  };
  attys::FrameFields f;
  const auto [a1, a2] = fields_of(sample_);
  f.ch1a = a1;
  f.ch2a = a2;
  const int din = config_.din ? config_.din(sample_) : 0;
  f.gpio = static_cast<std::uint8_t>((din & 1 ? 0x20 : 0) | (din & 2 ? 0x40 : 0));
  // 1 g on z.
  f.accel = {0x8000, 0x8000, static_cast<std::uint16_t>(32768 + std::lround(32768.0 / attys::accel_full_scale_g(accel_range_)))};
  const std::uint64_t first_sample = sample_;
  std::string line;
  if (high_speed && binary_) {
    const auto [b1, b2] = fields_of(sample_ + 1);
    f.ch1b = b1;
    f.ch2b = b2;
    f.timestamp = config_.stale_500hz_timestamp ? stale_timestamp_ : timestamp_;
    line = attys::base64_line(attys::pack_frame(f, true));
    sample_ += 2;
    timestamp_ = static_cast<std::uint8_t>(timestamp_ + 2);
  } else {
    f.timestamp = timestamp_;
    line = binary_ ? attys::base64_line(attys::pack_frame(f, false)) : attys::text_line(f);
    ++sample_;
    ++timestamp_;
  }
  ++counters_.lines;
  const auto& faults = config_.faults;
  if (faults.drop > 0 && chance(rng) < faults.drop) {
    ++counters_.dropped;
    return;
  }
  if (faults.truncate > 0 && chance(rng) < faults.truncate) {
    ++counters_.truncated;
    line = line.substr(0, static_cast<std::size_t>(chance(rng) * static_cast<double>(line.size() - 3)) + 1) + "\r\n";
  } else if (faults.lf_only > 0 && chance(rng) < faults.lf_only) {
    ++counters_.lf_only;
    line.erase(line.size() - 2, 1);
  }
  if (faults.garbage > 0 && chance(rng) < faults.garbage) {
    ++counters_.garbage;
    std::string junk;
    for (int i = 0; i < 12; ++i) junk += static_cast<char>(33 + static_cast<int>(chance(rng) * 90));
    line = junk + line;
  }
  send(line);
  if (config_.on_emit) config_.on_emit(first_sample);
}

void AttysEmulator::run(std::stop_token stop) {
  if (master_ < 0) (void)open();
  const auto start = Clock::now();
  auto next = start;
  bool disconnected_once = false;
  char buffer[256];
  while (!stop.stop_requested()) {
    const double period = (rate_ == attys::Rate::hz500 && binary_ ? 2.0 : 1.0) / attys::rate_hz(rate_);
    const double since = std::chrono::duration<double>(Clock::now() - start).count();
    const auto& faults = config_.faults;
    if (faults.disconnect_at && !disconnected_once && since >= *faults.disconnect_at) {
      disconnected_once = true;
      close_pty();
      std::this_thread::sleep_for(std::chrono::milliseconds(500));
      (void)open();
      next = Clock::now();
      continue;
    }
    const bool stalled = faults.stall_at && since >= *faults.stall_at && since < *faults.stall_at + faults.stall_seconds;
    if (faults.late_at && since >= *faults.late_at && since < *faults.late_at + faults.late_seconds) {
      // Held back: the samples due meanwhile go out together afterwards.
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
      continue;
    }
    const auto wait = std::chrono::duration_cast<std::chrono::milliseconds>(next - Clock::now());
    pollfd p{master_, POLLIN, 0};
    if (::poll(&p, 1, static_cast<int>(std::max<long>(0, wait.count()))) > 0 && (p.revents & POLLIN) && !stalled) {
      const auto n = ::read(master_, buffer, sizeof buffer);
      for (ssize_t i = 0; i < n; ++i) {
        const char c = buffer[i];
        if (c == '\r' || c == '\n') {
          if (command_.size() >= 2 && command_[1] == '=') handle_command(command_);
          command_.clear();
        } else if (command_.size() < 8) {
          command_ += c;  // the device's buffer holds 8 bytes
        }
      }
    }
    while (Clock::now() >= next) {
      if (streaming_) {
        if (stalled) {
          // Acquired but not sent: the counters run on.
          const bool hs = rate_ == attys::Rate::hz500 && binary_;
          sample_ += hs ? 2 : 1;
          timestamp_ = static_cast<std::uint8_t>(timestamp_ + (hs ? 2 : 1));
        } else {
          emit_sample();
        }
      }
      next += std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(period));
    }
  }
}

}  // namespace dnfkit::io
