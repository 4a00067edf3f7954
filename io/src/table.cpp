#include "dnfkit/io/table.hpp"

#include <algorithm>
#include <charconv>
#include <fstream>
#include <limits>
#include <sstream>
#include <stdexcept>
#include <string_view>

namespace dnfkit::io {
namespace {

// Into `fields` (cleared first), so that a whole file reuses one vector.
void split(std::string_view line, std::vector<std::string_view>& fields) {
  // Tabs or commas separate fields when present (empty fields kept, so a
  // missing value is reported); otherwise runs of blanks do.
  fields.clear();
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
    return;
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
}

bool parse_number(std::string_view text, double& value) {
  if (!text.empty() && text.front() == '+') text.remove_prefix(1);
  const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), value);
  return ec == std::errc() && end == text.data() + text.size() && !text.empty();
}

}  // namespace

Table read_table(const std::filesystem::path& file) {
  // No std::ios::ate: a pipe or FIFO (no end to seek to) must open too; its
  // size is then unknown (0) and only the column reserve is smaller.
  std::ifstream in(file, std::ios::binary);
  if (!in) throw std::runtime_error(file.string() + ": cannot open for reading");
  std::error_code size_error;
  const auto size = std::filesystem::file_size(file, size_error);
  const std::size_t file_size = size_error ? 0 : static_cast<std::size_t>(size);
  // Read in blocks of 1 MiB (a line longer than that grows the block): no
  // copy of the whole file in memory, and its pages are touched only once.
  // A smaller file gets a block its size (at least 4 KiB): allocating and
  // clearing 1 MiB cost a small table more than reading it.
  constexpr std::size_t kBlock = std::size_t{1} << 20, kSmallest = 4096;
  std::vector<char> block(file_size > 0 ? std::clamp(file_size + 1, kSmallest, kBlock) : kBlock);
  std::size_t filled = 0, pos = 0;
  // The next LF in the block at or after pos (filled: none), kept across
  // lines so that a file of CR line ends is not scanned to the block's end
  // for every line.
  std::size_t next_lf = 0;
  bool lf_known = false, at_end = false;
  const auto next_line = [&](std::string_view& line) {
    for (;;) {
      if (!lf_known || next_lf < pos) {
        lf_known = true;
        const auto lf = std::string_view(block.data() + pos, filled - pos).find('\n');
        next_lf = lf == std::string_view::npos ? filled : pos + lf;
      }
      const std::string_view rest(block.data() + pos, filled - pos);
      // The line ends at the first LF, CR or CRLF.
      const std::size_t newline = next_lf < filled ? next_lf - pos : std::string_view::npos;
      const std::size_t cr = rest.substr(0, newline).find('\r');
      const std::size_t end = cr != std::string_view::npos ? cr : newline;
      const bool cr_at_block_end = end == cr && cr + 1 == rest.size() && !at_end;  // may be half a CRLF
      if (end != std::string_view::npos && !cr_at_block_end) {
        line = rest.substr(0, end);
        pos += end + (rest[end] == '\r' && end + 1 < rest.size() && rest[end + 1] == '\n' ? 2 : 1);
        return true;
      }
      if (at_end) {
        if (rest.empty()) return false;
        line = rest;  // the last line has no line end
        pos = filled;
        return true;
      }
      // Keep the unfinished line, then fill the rest of the block.
      std::copy(block.begin() + static_cast<std::ptrdiff_t>(pos), block.begin() + static_cast<std::ptrdiff_t>(filled),
                block.begin());
      filled -= pos;
      pos = 0;
      next_lf = 0;
      lf_known = false;
      if (filled == block.size()) block.resize(2 * block.size());
      in.read(block.data() + filled, static_cast<std::streamsize>(block.size() - filled));
      filled += static_cast<std::size_t>(in.gcount());
      if (in.bad()) throw std::runtime_error(file.string() + ": cannot read");
      at_end = in.eof() || in.gcount() == 0;  // 0 bytes without eof: a read error, not more data
    }
  };

  Table table;
  std::vector<std::string_view> fields;
  std::size_t line_number = 0;
  bool first_row = true;
  const auto where = [&] { return file.string() + ":" + std::to_string(line_number) + ": "; };
  std::string_view line;
  while (next_line(line)) {
    ++line_number;
    const auto first = line.find_first_not_of(" \t");
    if (first == std::string_view::npos || line[first] == '#' || line[first] == '%') continue;
    split(line, fields);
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
      throw std::runtime_error(where() + std::to_string(fields.size()) + " columns, but the file started with " +
                               std::to_string(table.columns.size()));
    }
    if (table.lines.empty()) {
      // Rows of about the first one's length: the columns rarely reallocate.
      const std::size_t rows = file_size / (line.size() + 1) + 16;
      for (auto& column : table.columns) column.reserve(rows);
      table.lines.reserve(rows);
    }
    for (std::size_t c = 0; c < fields.size(); ++c) {
      double v = 0;
      if (!parse_number(fields[c], v)) {
        throw std::runtime_error(where() + "column " + std::to_string(c + 1) + ": '" + std::string(fields[c]) +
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
