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

// The first byte of `text` that no text table holds: a control character
// (a tab aside) or one that is not part of valid UTF-8; npos when none is.
std::size_t first_binary_byte(std::string_view text) {
  for (std::size_t i = 0; i < text.size();) {
    const auto c = static_cast<unsigned char>(text[i]);
    if (c < 0x80) {
      if ((c < 0x20 && c != '\t') || c == 0x7f) return i;
      ++i;
      continue;
    }
    const std::size_t length = c >= 0xc2 && c <= 0xdf ? 2 : c >= 0xe0 && c <= 0xef ? 3 : c >= 0xf0 && c <= 0xf4 ? 4 : 0;
    if (length == 0 || i + length > text.size()) return i;
    for (std::size_t k = 1; k < length; ++k) {
      if ((static_cast<unsigned char>(text[i + k]) & 0xc0) != 0x80) return i;
    }
    // Overlong forms, UTF-16 surrogates and code points past U+10FFFF.
    const auto next = static_cast<unsigned char>(text[i + 1]);
    if ((c == 0xe0 && next < 0xa0) || (c == 0xed && next >= 0xa0) || (c == 0xf0 && next < 0x90) || (c == 0xf4 && next >= 0x90)) {
      return i;
    }
    i += length;
  }
  return std::string_view::npos;
}

}  // namespace

std::vector<std::string> Table::labels() const {
  std::vector<std::string> all = header;
  for (std::size_t c = all.size(); c < columns.size(); ++c) all.push_back("column" + std::to_string(c + 1));
  return all;
}

struct TableReader::State {
  std::filesystem::path file;
  std::ifstream in;
  std::size_t file_size = 0;
  // Read in blocks of 1 MiB (a line longer than that grows the block): no
  // copy of the whole file in memory, and its pages are touched only once.
  // A smaller file gets a block its size (at least 4 KiB): allocating and
  // clearing 1 MiB cost a small table more than reading it.
  std::vector<char> block;
  std::size_t filled = 0, pos = 0, consumed = 0;  // consumed: bytes before block[0]
  // The next LF in the block at or after pos (filled: none), kept across
  // lines so that a file of CR line ends is not scanned to the block's end
  // for every line.
  std::size_t next_lf = 0;
  bool lf_known = false, at_end = false;
  std::size_t line_number = 0, rows = 0, columns = 0;
  bool first_row = true;
  std::vector<std::string> header;
  std::vector<std::string_view> fields;

  bool next_line(std::string_view& line) {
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
      consumed += pos;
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
  }
};

TableReader::TableReader(const std::filesystem::path& file) : state_(std::make_unique<State>()) {
  auto& s = *state_;
  s.file = file;
  // No std::ios::ate: a pipe or FIFO (no end to seek to) must open too; its
  // size is then unknown (0) and only the column reserve is smaller.
  s.in.open(file, std::ios::binary);
  if (!s.in) throw std::runtime_error(file.string() + ": cannot open for reading");
  std::error_code size_error;
  const auto size = std::filesystem::file_size(file, size_error);
  s.file_size = size_error ? 0 : static_cast<std::size_t>(size);
  constexpr std::size_t kBlock = std::size_t{1} << 20, kSmallest = 4096;
  s.block.resize(s.file_size > 0 ? std::clamp(s.file_size + 1, kSmallest, kBlock) : kBlock);
}

TableReader::~TableReader() = default;

std::size_t TableReader::bytes_read() const noexcept { return state_->consumed + state_->pos; }
std::size_t TableReader::file_size() const noexcept { return state_->file_size; }

std::size_t TableReader::read(Table& table, std::size_t max_rows) {
  auto& s = *state_;
  for (auto& column : table.columns) column.clear();
  table.lines.clear();
  const auto where = [&] { return s.file.string() + ":" + std::to_string(s.line_number) + ": "; };
  // A line that reaches a message (a header's labels, a row that does not
  // parse) must be text: a binary file is named as one, its bytes not echoed.
  const auto check_text = [&](std::string_view line) {
    const auto at = first_binary_byte(line);
    if (at == std::string_view::npos) return;
    const auto byte = s.consumed + static_cast<std::size_t>(line.data() - s.block.data()) + at;
    throw std::runtime_error(s.file.string() + ": not a text table (binary data at byte " + std::to_string(byte) +
                             "); dnfkit reads TSV/CSV, EDF/BDF, BrainVision (.vhdr), XDF, WAV/FLAC");
  };
  std::size_t rows = 0;
  std::string_view line;
  while (rows < max_rows && s.next_line(line)) {
    ++s.line_number;
    const auto first = line.find_first_not_of(" \t");
    if (first == std::string_view::npos || line[first] == '#' || line[first] == '%') continue;
    split(line, s.fields);
    if (s.first_row) {
      s.first_row = false;
      double v = 0;
      bool numeric = true;
      for (const auto f : s.fields) numeric = numeric && parse_number(f, v);
      s.columns = s.fields.size();
      if (!numeric) {
        check_text(line);
        for (const auto f : s.fields) s.header.emplace_back(f);
        continue;
      }
    }
    if (s.fields.size() != s.columns) {
      check_text(line);
      throw std::runtime_error(where() + std::to_string(s.fields.size()) + " columns, but the file started with " +
                               std::to_string(s.columns));
    }
    if (rows == 0) {
      table.header = s.header;
      table.columns.resize(s.columns);
      // Rows of about this one's length: the columns rarely reallocate.
      const std::size_t expected = std::min(max_rows, (s.file_size - std::min(s.file_size, bytes_read())) / (line.size() + 1) + 16);
      for (auto& column : table.columns) column.reserve(expected);
      table.lines.reserve(expected);
    }
    for (std::size_t c = 0; c < s.fields.size(); ++c) {
      double v = 0;
      if (!parse_number(s.fields[c], v)) {
        check_text(line);
        throw std::runtime_error(where() + "column " + std::to_string(c + 1) + ": '" + std::string(s.fields[c]) +
                                 "' is not a number");
      }
      table.columns[c].push_back(v);
    }
    table.lines.push_back(s.line_number);
    ++rows;
  }
  s.rows += rows;
  if (s.rows == 0) throw std::runtime_error(s.file.string() + ": no data rows");
  return rows;
}

Table read_table(const std::filesystem::path& file) {
  TableReader reader(file);
  Table table;
  reader.read(table, std::numeric_limits<std::size_t>::max());
  return table;
}

void write_table(std::ostream& out, const std::vector<std::string>& header,
                 const std::vector<const std::vector<double>*>& columns) {
  write_table_header(out, header);
  write_table_rows(out, columns);
}

void write_table_header(std::ostream& out, const std::vector<std::string>& header) {
  for (std::size_t c = 0; c < header.size(); ++c) out << (c ? "\t" : "") << header[c];
  out << '\n';
}

void write_table_rows(std::ostream& out, const std::vector<const std::vector<double>*>& columns,
                      std::span<const Event> notes) {
  const std::size_t rows = columns.empty() ? 0 : columns.front()->size();
  char buffer[32];
  std::string line;
  auto note = notes.begin();
  for (std::size_t r = 0; r < rows; ++r) {
    for (; note != notes.end() && note->sample <= r; ++note) out << "# " << note->text << '\n';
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
