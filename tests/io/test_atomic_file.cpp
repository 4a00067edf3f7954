// AtomicFile's modes: what a plain open() would give, not mkstemp's 0600.

#include <gtest/gtest.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>

#include "dnfkit/io/atomic_file.hpp"
#include "support/reference.hpp"

using namespace dnfkit::io;
namespace fs = std::filesystem;

namespace {

using dnfkit::test::scratch_file;

// Sets the process umask for one test, restoring the previous one.
class ScopedUmask {
 public:
  explicit ScopedUmask(mode_t mask) : previous_(::umask(mask)) {}
  ~ScopedUmask() { ::umask(previous_); }
  ScopedUmask(const ScopedUmask&) = delete;
  ScopedUmask& operator=(const ScopedUmask&) = delete;

 private:
  mode_t previous_;
};

// Octal text, so that a failure reads "0600" rather than 384.
std::string octal(mode_t mode) {
  char text[16];
  std::snprintf(text, sizeof text, "%04o", static_cast<unsigned>(mode));
  return text;
}

std::string mode_of(const fs::path& file) {
  struct stat s {};
  EXPECT_EQ(::stat(file.c_str(), &s), 0) << file;
  return octal(s.st_mode & 07777);
}

}  // namespace

TEST(AtomicFile, NewFileGetsTheModeOfAPlainOpen) {
  for (const mode_t mask : {mode_t{022}, mode_t{077}, mode_t{002}, mode_t{027}}) {
    ScopedUmask umask(mask);
    const auto target = scratch_file("stream.txt");
    fs::remove(target);  // a new file each time: an existing one keeps its mode
    {
      AtomicFile f(target);
      f.stream() << "through the stream";
      f.commit();
    }
    EXPECT_EQ(mode_of(target), octal(0666 & ~mask)) << "umask " << octal(mask);
  }
}

TEST(AtomicFile, FileWrittenByNameGetsTheModeOfAPlainOpen) {
  // As EDFlib and libsndfile do: open temporary_path() themselves.
  ScopedUmask umask(022);
  const auto target = scratch_file("by-name.edf");
  fs::remove(target);
  {
    AtomicFile f(target);
    std::FILE* out = std::fopen(f.temporary_path().c_str(), "wb");
    ASSERT_NE(out, nullptr);
    std::fputs("library output", out);
    std::fclose(out);
    f.commit();
  }
  EXPECT_EQ(mode_of(target), "0644");
}

TEST(AtomicFile, ReplacedFileKeepsItsMode) {
  ScopedUmask umask(022);
  const auto target = scratch_file("existing.txt");
  std::ofstream(target) << "old";
  fs::permissions(target, static_cast<fs::perms>(0640), fs::perm_options::replace);
  {
    AtomicFile f(target);
    f.stream() << "new";
    f.commit();
  }
  EXPECT_EQ(mode_of(target), "0640");
  std::ifstream in(target);
  std::string text;
  in >> text;
  EXPECT_EQ(text, "new");
}
