#include "dnfkit/io/table.hpp"

#include <charconv>
#include <fstream>
#include <iterator>
#include <limits>
#include <sstream>
#include <stdexcept>
#include <string_view>

namespace dnfkit::io {
namespace {

std::vector<std::string_view> split(std::string_view line) {
  // Tabs or commas separate fields when present (empty fields kept, so a
  // missing value is reported); otherwise runs of blanks do.
  std::vector<std::string_view> fields;
  const char sep = line.find('\t') != std::string_view::npos ? '\t'
                   : line.find(',') != std::string_view::npos ? ','
                                                               : ' ';
  if (sep == ' ') {
    std::size_t i = 0;
    while (i < line.size()) {
      while (i < line.size() && (line[i] == ' ')) ++i;
      const std::size_t start = i;
      while (i < line.size() && line[i] != ' ') ++i;
      if (i > start) fields.push_back(line.substr(start, i - start));
    }
    return fields;
  }
  std::size_t start = 0;
  for (;;) {
    const std::size_t end = line.find(sep, start);
    std::string_view field = line.substr(start, end == std::string_view::npos ? std::string_view::npos : end - start);
    while (!field.empty() && field.front() == ' ') field.remove_prefix(1);
    while (!field.empty() && field.back() == ' ') field.remove_suffix(1);
    fields.push_back(field);
    if (end == std::string_view::npos) break;
    start = end + 1;
  }
  // A trailing separator is not an extra empty column.
  if (fields.size() > 1 && fields.back().empty()) fields.pop_back();
  return fields;
}

bool parse_number(std::string_view text, double& value) {
  if (!text.empty() && text.front() == '+') text.remove_prefix(1);
  const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), value);
  return ec == std::errc() && end == text.data() + text.size() && !text.empty();
}

}  // namespace

Table read_table(const std::filesystem::path& file) {
  std::ifstream in(file, std::ios::binary);
  if (!in) throw std::runtime_error(file.string() + ": cannot open for reading");
  const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  Table table;
  std::size_t line_number = 0, pos = 0;
  bool first_row = true;
  while (pos < text.size()) {
    std::size_t end = text.find_first_of("\r\n", pos);
    if (end == std::string::npos) end = text.size();
    std::string_view line(text.data() + pos, end - pos);
    ++line_number;
    // CRLF is one line end; a lone CR (classic Mac) or LF is one too.
    pos = end + ((end + 1 < text.size() && text[end] == '\r' && text[end + 1] == '\n') ? 2 : 1);
    const auto first = line.find_first_not_of(" \t");
    if (first == std::string_view::npos || line[first] == '#' || line[first] == '%') continue;
    const auto fields = split(line);
    const std::string where = file.string() + ":" + std::to_string(line_number) + ": ";
    if (first_row) {
      first_row = false;
      double v = 0;
      bool numeric = true;
      for (const auto f : fields) numeric = numeric && parse_number(f, v);
      table.columns.resize(fields.size());
      if (!numeric) {
        for (const auto f : fields) table.header.emplace_back(f);
        continue;
      }
    }
    if (fields.size() != table.columns.size()) {
      throw std::runtime_error(where + std::to_string(fields.size()) + " columns, but the file started with " +
                               std::to_string(table.columns.size()));
    }
    for (std::size_t c = 0; c < fields.size(); ++c) {
      double v = 0;
      if (!parse_number(fields[c], v)) {
        throw std::runtime_error(where + "column " + std::to_string(c + 1) + ": '" + std::string(fields[c]) +
                                 "' is not a number");
      }
      table.columns[c].push_back(v);
    }
    table.lines.push_back(line_number);
  }
  if (table.rows() == 0) throw std::runtime_error(file.string() + ": no data rows");
  return table;
}

void write_table(std::ostream& out, const std::vector<std::string>& header,
                 const std::vector<const std::vector<double>*>& columns) {
  for (std::size_t c = 0; c < header.size(); ++c) out << (c ? "\t" : "") << header[c];
  out << '\n';
  const std::size_t rows = columns.empty() ? 0 : columns.front()->size();
  char buffer[32];
  std::string line;
  for (std::size_t r = 0; r < rows; ++r) {
    line.clear();
    for (std::size_t c = 0; c < columns.size(); ++c) {
      if (c) line += '\t';
      // Shortest text that reads back as the same double.
      const auto [end, ec] = std::to_chars(buffer, buffer + sizeof buffer, (*columns[c])[r]);
      line.append(buffer, end);
    }
    line += '\n';
    out << line;
  }
}

}  // namespace dnfkit::io
