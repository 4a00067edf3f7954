#pragma once
// The text format of the saved network, DNF and controller: whitespace-
// separated tokens, mostly `key value ...` lines after a `magic version`
// header. Numbers are written with max_digits10 digits, so that a double
// (and a float) reads back bit for bit; a read error names the file kind,
// what was expected and what was found.

#include <charconv>
#include <cmath>
#include <limits>
#include <iosfwd>
#include <stdexcept>
#include <string>
#include <string_view>
#include <system_error>
#include <type_traits>

namespace dnfkit::dnf {

/// Sets max_digits10 on the stream for its lifetime (restored afterwards).
class TextWriter {
 public:
  explicit TextWriter(std::ostream& out);
  ~TextWriter();
  TextWriter(const TextWriter&) = delete;
  TextWriter& operator=(const TextWriter&) = delete;

  /// One line: `key v1 v2 ...` (bools as 0 / 1).
  template <class... Values>
  TextWriter& line(std::string_view key, const Values&... values) {
    write_key(key);
    (write_value(values), ...);
    return end_line();
  }
  /// `key` then every element of a range, on one line.
  template <class Range>
  TextWriter& sequence(std::string_view key, const Range& values) {
    write_key(key);
    for (const auto& v : values) write_value(v);
    return end_line();
  }
  [[nodiscard]] std::ostream& stream() noexcept { return out_; }

 private:
  void write_key(std::string_view key);
  void write_value(std::string_view v);
  void write_value(const std::string& v) { write_value(std::string_view(v)); }
  void write_value(const char* v) { write_value(std::string_view(v)); }
  void write_value(bool v) { write_value(static_cast<long long>(v ? 1 : 0)); }
  void write_value(long long v);
  void write_value(unsigned long long v);
  void write_value(double v);
  template <class T>
    requires std::is_arithmetic_v<T>
  void write_value(T v) {
    if constexpr (std::is_floating_point_v<T>) {
      write_value(static_cast<double>(v));  // float -> double is exact
    } else if constexpr (std::is_signed_v<T>) {
      write_value(static_cast<long long>(v));
    } else {
      write_value(static_cast<unsigned long long>(v));
    }
  }
  TextWriter& end_line();

  std::ostream& out_;
  std::streamsize old_precision_;
};

/// Reads the tokens back; every error is a std::runtime_error
/// "<kind>: expected <what>, found '<token>'".
class TextReader {
 public:
  /// kind names the file in messages, e.g. "network file".
  TextReader(std::istream& in, std::string kind);

  /// The `magic version` header; a different magic or version is an error.
  void header(std::string_view magic, int version);
  /// The same for a format read in versions oldest..newest; returns the version found.
  int header(std::string_view magic, int oldest, int newest);
  /// The next token must be `key`.
  void expect(std::string_view key);
  /// The next token as a T (an integer, a floating-point number, a bool
  /// written as 0 / 1, or a std::string); `name` says what it is.
  template <class T>
  T value(std::string_view name) {
    const std::string token = next();
    if constexpr (std::is_same_v<T, std::string>) {
      if (token.empty()) throw error(name, token);
      return token;
    } else if constexpr (std::is_same_v<T, bool>) {
      if (token == "0") return false;
      if (token == "1") return true;
      throw error(std::string(name) + " (0 or 1)", token);
    } else {
      static_assert(std::is_arithmetic_v<T>, "TextReader::value: a number, a bool or a string");
      T v{};
      const auto* end = token.data() + token.size();
      const auto [ptr, ec] = std::from_chars(token.data(), end, v);
      if (ec != std::errc() || ptr != end || token.empty()) {
        throw error(std::string(name) + (std::is_floating_point_v<T> ? " (a number)" : " (an integer)"), token);
      }
      return v;
    }
  }
  /// `key value`: the key, then its value.
  template <class T>
  T field(std::string_view key) {
    expect(key);
    return value<T>(key);
  }
  /// A finite floating-point value.
  double finite(std::string_view name);
  /// A finite value that also fits a T (a float file entry beyond 3.4e38
  /// would become infinite).
  template <class T>
  T finite_as(std::string_view name) {
    const double v = finite(name);
    if constexpr (std::is_same_v<T, float>) {
      if (std::abs(v) > static_cast<double>(std::numeric_limits<float>::max())) {
        throw error(std::string(name) + " (a number within single precision's range)", std::to_string(v));
      }
    }
    return static_cast<T>(v);
  }
  /// The next token through `parse` (which throws std::invalid_argument for
  /// a bad token, as the parse_* functions of enums do); `what` describes
  /// the valid tokens.
  template <class Parse>
  auto parsed(std::string_view what, Parse&& parse) {
    const std::string token = next();
    try {
      return parse(token);
    } catch (const std::invalid_argument&) {
      throw error(what, token);
    }
  }
  /// For a part written by another type's save (e.g. a network inside a controller file).
  [[nodiscard]] std::istream& stream() noexcept { return in_; }

  /// "<kind>: expected <what>, found '<token>'" (an empty token: the end of the file).
  [[nodiscard]] std::runtime_error error(std::string_view what, std::string_view found) const;
  /// "<kind>: <message>".
  [[nodiscard]] std::runtime_error error(std::string_view message) const;

 private:
  std::string next();

  std::istream& in_;
  std::string kind_;
};

}  // namespace dnfkit::dnf
