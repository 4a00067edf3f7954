// The text table reader, as `dnfkit clean` reaches it: io::read_recording
// on a file that is neither EDF/BDF nor audio goes through io::read_table,
// and a table cleaned with --fs is read block by block (io::TableReader):
// the blocks must make the whole table, rows, lines and header, or fail.

#include <cstring>
#include <string>

#include "dnfkit/io/table.hpp"
#include "fuzz_recording.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace dnfkit;
  const auto file = fuzz::scratch_file(fuzz::bytes(data, size), ".tsv");
  fuzz::parse_or_reject([&] { fuzz::check_recording(io::read_recording(file)); });
  const auto whole = fuzz::parsed([&] { return io::read_table(file); });
  // Blocks of 1 + (size % 5) rows: the first byte's choice would skew the corpus.
  const std::size_t rows = 1 + size % 5;
  const auto joined = fuzz::parsed([&] {
    io::TableReader reader(file);
    io::Table block, all;
    while (reader.read(block, rows) > 0) {
      fuzz::check(block.rows() <= rows, "no more rows than asked for");
      all.header = block.header;
      all.columns.resize(block.columns.size());
      for (std::size_t c = 0; c < block.columns.size(); ++c) {
        all.columns[c].insert(all.columns[c].end(), block.columns[c].begin(), block.columns[c].end());
      }
      all.lines.insert(all.lines.end(), block.lines.begin(), block.lines.end());
    }
    return all;
  });
  fuzz::check(whole.has_value() == joined.has_value(), "blocks fail where the whole table fails");
  if (whole && joined) {
    fuzz::check(whole->header == joined->header && whole->lines == joined->lines, "blocks give the header and lines");
    bool same = whole->columns.size() == joined->columns.size();
    for (std::size_t c = 0; same && c < whole->columns.size(); ++c) {
      const auto& a = whole->columns[c];
      const auto& b = joined->columns[c];
      same = a.size() == b.size();
      // Bit for bit, so that a NaN compares too.
      for (std::size_t r = 0; same && r < a.size(); ++r) same = std::memcmp(&a[r], &b[r], sizeof(double)) == 0;
    }
    fuzz::check(same, "blocks give the values");
  }
  return 0;
}
