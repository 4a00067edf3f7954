#include "dnfkit/datasets/glasgow.hpp"

#include <algorithm>
#include <stdexcept>

#include "dnfkit/io/atomic_file.hpp"
#include "dnfkit/io/table.hpp"

namespace dnfkit::datasets {
namespace {

struct Layout {
  double fs;
  std::size_t inner, outer, trigger;  // 0-based; trigger == npos: none
  std::size_t width;
};

constexpr std::size_t kNone = static_cast<std::size_t>(-1);

Layout layout_of(const std::string& task) {
  if (task == "p300") return {250.0, 0, 1, 2, 3};
  return {500.0, 7, 8, kNone, 9};
}

std::filesystem::path file_of(const std::filesystem::path& dir, const std::string& task) {
  return dir / (task == "p300" ? std::string("rawp300.tsv") : task + ".tsv");
}

}  // namespace

GlasgowRecording load_glasgow(const std::filesystem::path& participant, const std::string& task) {
  const auto file = file_of(participant, task);
  const auto layout = layout_of(task);
  const auto table = io::read_table(file);
  if (table.columns.size() < layout.width) {
    throw std::runtime_error(file.string() + ": " + std::to_string(table.columns.size()) + " columns, the " + task +
                             " layout needs " + std::to_string(layout.width));
  }
  GlasgowRecording r;
  r.fs = layout.fs;
  r.inner = table.columns[layout.inner];
  r.outer = table.columns[layout.outer];
  r.trigger = layout.trigger == kNone ? std::vector<double>(r.inner.size(), 0.0) : table.columns[layout.trigger];
  return r;
}

std::vector<std::string> glasgow_tasks(const std::filesystem::path& participant) {
  std::vector<std::string> tasks;
  for (const auto& e : std::filesystem::directory_iterator(participant)) {
    if (e.path().extension() != ".tsv") continue;
    const auto stem = e.path().stem().string();
    tasks.push_back(stem == "rawp300" ? "p300" : stem);
  }
  std::sort(tasks.begin(), tasks.end());
  return tasks;
}

void write_glasgow(const std::filesystem::path& participant, const std::string& task, const SimRecording& rec) {
  const auto layout = layout_of(task);
  if (rec.fs != layout.fs) {
    throw std::invalid_argument("glasgow: the " + task + " files are at " + std::to_string(layout.fs) +
                                " Hz, the recording is at " + std::to_string(rec.fs) + " Hz");
  }
  std::vector<std::vector<double>> columns(layout.width, std::vector<double>(rec.inner.size(), 0.0));
  columns[layout.inner] = rec.inner;
  columns[layout.outer] = rec.outer;
  if (layout.trigger != kNone) columns[layout.trigger] = rec.trigger;
  if (layout.width == 9) {  // Attys-scope: time first
    for (std::size_t i = 0; i < rec.inner.size(); ++i) columns[0][i] = static_cast<double>(i) / rec.fs;
  }
  std::vector<const std::vector<double>*> refs;
  std::vector<std::string> header;
  for (std::size_t c = 0; c < columns.size(); ++c) {
    refs.push_back(&columns[c]);
    header.push_back("c" + std::to_string(c + 1));
  }
  io::AtomicFile out(file_of(participant, task));
  io::write_table(out.stream(), header, refs);
  out.commit();
}

}  // namespace dnfkit::datasets
