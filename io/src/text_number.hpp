#pragma once
// What the text parts of io share: blanks trimmed, a number that is the
// whole text (BrainVision's headers, XDF's stream headers), and a number in
// a message. Private to io/src.

#include <charconv>
#include <cstdio>
#include <optional>
#include <string>
#include <string_view>

namespace dnfkit::io::detail {

inline std::string_view trim_blanks(std::string_view s) {
  const auto blank = [](char c) { return c == ' ' || c == '\t' || c == '\r' || c == '\n'; };
  while (!s.empty() && blank(s.front())) s.remove_prefix(1);
  while (!s.empty() && blank(s.back())) s.remove_suffix(1);
  return s;
}

/// The number the trimmed text is, whole; nullopt for anything else.
template <typename T>
std::optional<T> parse_number(std::string_view text) {
  text = trim_blanks(text);
  T value{};
  const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), value);
  if (ec != std::errc() || end != text.data() + text.size()) return std::nullopt;
  return value;
}

/// As dsp::format_number (io uses no dsp): short, but enough digits to find
/// the value in the file.
inline std::string format_number(double value) {
  char text[32];
  std::snprintf(text, sizeof text, "%.10g", value);
  return text;
}

}  // namespace dnfkit::io::detail
