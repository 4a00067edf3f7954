#include "support/reference.hpp"

#include "dnfkit/io/table.hpp"

#include <unistd.h>

#include <cmath>
#include <fstream>
#include <stdexcept>

namespace dnfkit::test {

nlohmann::json load_reference(const std::string& name) {
  const std::filesystem::path path = std::filesystem::path(DNFKIT_REFERENCE_DIR) / name;
  std::ifstream in(path);
  if (!in) throw std::runtime_error("cannot open golden vectors " + path.string());
  return nlohmann::json::parse(in);
}

std::vector<double> splitmix64_uniform(std::uint64_t seed, std::size_t n) {
  std::vector<double> out(n);
  std::uint64_t state = seed;
  for (auto& v : out) {
    state += 0x9E3779B97F4A7C15ULL;
    std::uint64_t z = state;
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
    z ^= z >> 31;
    v = static_cast<double>(z >> 11) * (1.0 / 9007199254740992.0) * 2.0 - 1.0;
  }
  return out;
}

std::optional<std::filesystem::path> shared_datasets() {
  const std::filesystem::path p(DNFKIT_SHARED_DATASETS);
  if (std::filesystem::is_directory(p)) return p;
  return std::nullopt;
}

std::vector<double> read_column(const std::filesystem::path& file, std::size_t column) {
  return io::read_table(file).columns.at(column);
}

dsp::BandType band_type(const std::string& name) {
  if (name == "lowpass") return dsp::BandType::lowpass;
  if (name == "highpass") return dsp::BandType::highpass;
  if (name == "bandpass") return dsp::BandType::bandpass;
  if (name == "bandstop") return dsp::BandType::bandstop;
  throw std::runtime_error("unknown btype " + name);
}

bool near_relative(double actual, double expected, double rel, double floor) {
  return std::abs(actual - expected) <= rel * std::max(std::abs(expected), floor);
}

std::vector<dsp::SecondOrderSection> butterworth_case(const nlohmann::json& c) {
  const auto type = band_type(c["btype"]);
  if (c["wn"].is_array()) return dsp::butterworth(c["order"], type, c["fs"], c["wn"][0], c["wn"][1]);
  return dsp::butterworth(c["order"], type, c["fs"], c["wn"].get<double>());
}

namespace {
std::filesystem::path scratch_dir() {
  return std::filesystem::temp_directory_path() / ("dnfkit-test-" + std::to_string(::getpid()));
}
struct RemoveScratchAtExit {
  ~RemoveScratchAtExit() {
    std::error_code ignored;
    std::filesystem::remove_all(scratch_dir(), ignored);
  }
} remove_scratch_at_exit;
}  // namespace

std::filesystem::path scratch_file(const std::string& name) {
  const auto dir = scratch_dir();
  std::filesystem::create_directories(dir);
  return dir / name;
}

std::filesystem::path write_scratch_file(const std::string& name, const std::string& content) {
  const auto p = scratch_file(name);
  std::ofstream(p, std::ios::binary) << content;
  return p;
}

}  // namespace dnfkit::test
