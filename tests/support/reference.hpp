#pragma once
// Helpers shared by the tests: golden vectors, the splitmix64 generator the
// golden-vector script also uses, tolerance checks, and the real recordings.

#include <cstdint>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "dnfkit/dsp/butterworth.hpp"

namespace dnfkit::test {

/// Parsed tests/reference/NAME.
nlohmann::json load_reference(const std::string& name);

/// n uniform doubles in [-1, 1), bit-identical to generate.py's splitmix64.
std::vector<double> splitmix64_uniform(std::uint64_t seed, std::size_t n);

/// ../shared/datasets, or nullopt when that folder is absent.
std::optional<std::filesystem::path> shared_datasets();

/// One column (0-based) of a recording, read with io::read_table.
std::vector<double> read_column(const std::filesystem::path& file, std::size_t column);

/// scipy's btype names.
dsp::BandType band_type(const std::string& name);
/// The Butterworth design a golden-vector case names (order, btype, fs, wn).
std::vector<dsp::SecondOrderSection> butterworth_case(const nlohmann::json& c);

/// NAME in a scratch folder of this test process (ctest runs each test in a
/// process of its own), removed when the process exits.
std::filesystem::path scratch_file(const std::string& name);
/// scratch_file(name) holding exactly `content`.
std::filesystem::path write_scratch_file(const std::string& name, const std::string& content);

/// |actual - expected| <= rel * max(|expected|, floor): relative, with an
/// absolute floor for coefficients that are ~0.
bool near_relative(double actual, double expected, double rel, double floor);

}  // namespace dnfkit::test
