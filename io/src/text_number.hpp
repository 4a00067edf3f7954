#pragma once
// What the text parts of the file readers (BrainVision's headers, XDF's
// stream headers) share: blanks trimmed, and a number that is the whole
// text. Private to io/src.

#include <charconv>
#include <optional>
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

}  // namespace dnfkit::io::detail
