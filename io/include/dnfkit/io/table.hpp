#pragma once
// Column tables as text: the format of the recordings in shared/datasets
// (tab or comma separated, or plain whitespace; LF, CRLF or CR-only lines;
// comment lines starting with '#' or '%'; an optional header row).

#include <cstddef>
#include <filesystem>
#include <ostream>
#include <string>
#include <vector>

namespace dnfkit::io {

struct Table {
  std::vector<std::string> header;           ///< empty when the file has none
  std::vector<std::vector<double>> columns;  ///< [column][row]
  std::vector<std::size_t> lines;            ///< 1-based line in the file of each row
  [[nodiscard]] std::size_t rows() const noexcept { return columns.empty() ? 0 : columns.front().size(); }
};

/// Throws std::runtime_error "FILE:LINE: column C: ..." naming the bad text.
Table read_table(const std::filesystem::path& file);

/// Tab-separated, a header row, numbers with enough digits to round-trip.
void write_table(std::ostream& out, const std::vector<std::string>& header,
                 const std::vector<const std::vector<double>*>& columns);

}  // namespace dnfkit::io
