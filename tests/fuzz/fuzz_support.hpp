#pragma once
// What the fuzz targets share: the project's file parsers take a path, so
// an input goes through a scratch file; the errors they document for bad
// input are the expected outcome, anything else is a finding.

#include <unistd.h>

#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <optional>
#include <span>
#include <stdexcept>
#include <string>
#include <string_view>
#include <system_error>

namespace dnfkit::fuzz {

/// The bytes libFuzzer hands to LLVMFuzzerTestOneInput.
inline std::span<const std::uint8_t> bytes(const std::uint8_t* data, std::size_t size) { return {data, size}; }

inline std::string_view text(std::span<const std::uint8_t> input) {
  return {reinterpret_cast<const char*>(input.data()), input.size()};
}

/// A path in this process's scratch folder: one per process (libFuzzer's
/// -jobs and -fork run several), under TMPDIR, removed at exit.
inline std::filesystem::path scratch_path(std::string_view name) {
  struct Folder {
    std::filesystem::path path;
    Folder() {
      std::string pattern = (std::filesystem::temp_directory_path() / "dnfkit-fuzz-XXXXXX").string();
      if (::mkdtemp(pattern.data()) == nullptr) {
        std::perror("fuzz: mkdtemp");
        std::abort();
      }
      path = pattern;
    }
    ~Folder() {
      std::error_code ignored;
      std::filesystem::remove_all(path, ignored);
    }
  };
  static const Folder folder;
  return folder.path / name;
}

/// Writes `input` to the scratch file "input<extension>" and returns its path.
inline std::filesystem::path scratch_file(std::span<const std::uint8_t> input, std::string_view extension) {
  auto file = scratch_path("input" + std::string(extension));
  std::ofstream out(file, std::ios::binary | std::ios::trunc);
  const auto data = text(input);
  out.write(data.data(), static_cast<std::streamsize>(data.size()));
  if (!out.flush()) {
    std::perror("fuzz: cannot write the scratch file");
    std::abort();
  }
  return file;
}

inline std::string file_text(const std::filesystem::path& file) {
  std::ifstream in(file, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

/// Runs `parse`. std::runtime_error and std::invalid_argument are how the
/// parsers reject bad input, with a message naming the problem; any other
/// exception (std::out_of_range from an unchecked .at(), std::bad_alloc
/// from a size taken on trust, ...) escapes and libFuzzer reports it.
/// DNFKIT_FUZZ_VERBOSE=1 prints each rejection (to see what a seed or a
/// reproducer reaches).
template <class Parse>
void parse_or_reject(Parse&& parse) {
  static const bool verbose = std::getenv("DNFKIT_FUZZ_VERBOSE") != nullptr;
  try {
    parse();
  } catch (const std::runtime_error& e) {
    if (verbose) std::fprintf(stderr, "rejected: %s\n", e.what());
  } catch (const std::invalid_argument& e) {
    if (verbose) std::fprintf(stderr, "rejected (invalid argument): %s\n", e.what());
  }
}

/// The result of `parse`, or nullopt when it rejected the input as
/// parse_or_reject describes.
template <class Parse>
auto parsed(Parse&& parse) -> std::optional<decltype(parse())> {
  std::optional<decltype(parse())> result;
  parse_or_reject([&] { result.emplace(parse()); });
  return result;
}

/// An invariant of a parser's result; a violation is a finding.
inline void check(bool holds, const char* what) {
  if (!holds) {
    std::fprintf(stderr, "fuzz: invariant violated: %s\n", what);
    std::abort();
  }
}

}  // namespace dnfkit::fuzz
