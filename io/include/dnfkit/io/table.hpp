#pragma once
// Column tables as text: the format of the recordings in shared/datasets
// (tab or comma separated, or plain whitespace; LF, CRLF or CR-only lines;
// comment lines starting with '#' or '%'; an optional header row).

#include <cstddef>
#include <filesystem>
#include <memory>
#include <ostream>
#include <span>
#include <string>
#include <vector>

#include "dnfkit/io/recording.hpp"

namespace dnfkit::io {

struct Table {
  std::vector<std::string> header;           ///< empty when the file has none
  std::vector<std::vector<double>> columns;  ///< [column][row]
  std::vector<std::size_t> lines;            ///< 1-based line in the file of each row
  [[nodiscard]] std::size_t rows() const noexcept { return columns.empty() ? 0 : columns.front().size(); }
  /// Every column's label: the header's, "columnN" (1-based) past its end.
  [[nodiscard]] std::vector<std::string> labels() const;
};

/// Throws std::runtime_error "FILE:LINE: column C: ..." naming the bad text.
Table read_table(const std::filesystem::path& file);

/// A table read a block of rows at a time, so that a long recording can be
/// processed while the rest of it is read (read_table reads it whole).
class TableReader {
 public:
  explicit TableReader(const std::filesystem::path& file);
  ~TableReader();
  TableReader(const TableReader&) = delete;
  TableReader& operator=(const TableReader&) = delete;
  /// The next rows, at most max_rows, into `block` (its header set, its
  /// columns and lines replaced); 0 at the end of the file. Throws as
  /// read_table does, a file without data rows included.
  std::size_t read(Table& block, std::size_t max_rows);
  /// Bytes of the file read so far, and its size (0 when unknown: a pipe).
  [[nodiscard]] std::size_t bytes_read() const noexcept;
  [[nodiscard]] std::size_t file_size() const noexcept;

 private:
  struct State;
  std::unique_ptr<State> state_;
};

/// Tab-separated, a header row, numbers with enough digits to round-trip.
void write_table(std::ostream& out, const std::vector<std::string>& header,
                 const std::vector<const std::vector<double>*>& columns);
/// write_table in parts: the header row, then blocks of rows. Each note
/// (in row order, rows of this block) is a comment line "# TEXT" before its
/// row, which readers of tables skip (a gap `dnfkit clean` bridged, say).
void write_table_header(std::ostream& out, const std::vector<std::string>& header);
void write_table_rows(std::ostream& out, const std::vector<const std::vector<double>*>& columns,
                      std::span<const Event> notes = {});

}  // namespace dnfkit::io
