#pragma once
// Output that appears complete or not at all: written to a temporary file in
// the target folder, renamed over the target by commit(). Destroyed without
// commit() (an error, an exception), it removes the temporary file.
//
// The committed file has the mode a plain open() would give it: 0666 less
// the umask for a new file; an existing target keeps its permission bits
// (as `sed -i` does, and as open(O_TRUNC) would). Owner, ACLs and the
// setuid/setgid/sticky bits are not carried over.

#include <filesystem>
#include <fstream>

namespace dnfkit::io {

class AtomicFile {
 public:
  explicit AtomicFile(std::filesystem::path target);
  ~AtomicFile();
  AtomicFile(const AtomicFile&) = delete;
  AtomicFile& operator=(const AtomicFile&) = delete;

  /// The temporary path, for libraries that open files themselves.
  [[nodiscard]] const std::filesystem::path& temporary_path() const noexcept { return temp_; }
  /// A stream on the temporary file (opened on first use).
  std::ofstream& stream();
  /// Flushes, closes and renames onto the target. Throws on any failure.
  void commit();

 private:
  std::filesystem::path target_, temp_;
  std::ofstream stream_;
  /// What the kernel gave the temporary file at creation: open()'s mode.
  std::filesystem::perms created_perms_ = std::filesystem::perms::none;
  bool committed_ = false;
};

}  // namespace dnfkit::io
