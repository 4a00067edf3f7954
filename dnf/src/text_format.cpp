#include "dnfkit/dnf/text_format.hpp"

#include <cmath>
#include <istream>
#include <limits>
#include <ostream>
#include <string>
#include <utility>

namespace dnfkit::dnf {

TextWriter::TextWriter(std::ostream& out)
    : out_(out), old_precision_(out.precision(std::numeric_limits<double>::max_digits10)) {}

TextWriter::~TextWriter() { out_.precision(old_precision_); }

void TextWriter::write_key(std::string_view key) { out_ << key; }
void TextWriter::write_value(std::string_view v) { out_ << ' ' << v; }
void TextWriter::write_value(long long v) { out_ << ' ' << v; }
void TextWriter::write_value(unsigned long long v) { out_ << ' ' << v; }
void TextWriter::write_value(double v) { out_ << ' ' << v; }

TextWriter& TextWriter::end_line() {
  out_ << '\n';
  return *this;
}

TextReader::TextReader(std::istream& in, std::string kind) : in_(in), kind_(std::move(kind)) {}

std::string TextReader::next() {
  std::string token;
  if (!(in_ >> token)) token.clear();
  return token;
}

void TextReader::header(std::string_view magic, int version) { header(magic, version, version); }

int TextReader::header(std::string_view magic, int oldest, int newest) {
  expect(magic);
  const int found = value<int>("format version");
  if (found < oldest || found > newest) {
    throw error("format version " + std::to_string(found) + " is not supported (expected " +
                (oldest == newest ? std::to_string(oldest) : std::to_string(oldest) + " to " + std::to_string(newest)) +
                ")");
  }
  return found;
}

void TextReader::expect(std::string_view key) {
  const std::string token = next();
  if (token != key) throw error("'" + std::string(key) + "'", token);
}

double TextReader::finite(std::string_view name) {
  const double v = value<double>(name);
  if (!std::isfinite(v)) throw error(std::string(name) + " (a finite number)", std::to_string(v));
  return v;
}

std::runtime_error TextReader::error(std::string_view what, std::string_view found) const {
  return std::runtime_error(kind_ + ": expected " + std::string(what) + ", found " +
                            (found.empty() ? std::string("the end of the file") : "'" + std::string(found) + "'"));
}

std::runtime_error TextReader::error(std::string_view message) const {
  return std::runtime_error(kind_ + ": " + std::string(message));
}

}  // namespace dnfkit::dnf
