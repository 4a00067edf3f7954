#include "dnfkit/io/atomic_file.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <random>
#include <stdexcept>
#include <string>
#include <system_error>

namespace dnfkit::io {
namespace {

namespace fs = std::filesystem;

constexpr int kNameAttempts = 100;

// Six characters as mkstemp's XXXXXX would be.
std::string random_suffix() {
  static constexpr char kAlphabet[] = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789";
  thread_local std::mt19937_64 generator{std::random_device{}()};
  std::uniform_int_distribution<std::size_t> pick(0, sizeof kAlphabet - 2);
  std::string suffix(6, ' ');
  for (char& c : suffix) c = kAlphabet[pick(generator)];
  return suffix;
}

}  // namespace

AtomicFile::AtomicFile(fs::path target) : target_(std::move(target)) {
  const auto folder = target_.has_parent_path() ? target_.parent_path() : fs::path(".");
  if (!fs::is_directory(folder)) {
    throw std::runtime_error(target_.string() + ": folder " + folder.string() + " does not exist");
  }
  // Not mkstemp: its 0600 would survive the rename. Creating with mode 0666
  // lets the kernel apply the umask (and a folder's default ACL) exactly as
  // for a plain open(), with no need to read the umask: umask() can only be
  // read by setting it, which races with files other threads create
  // meanwhile. O_EXCL makes the name ours, as mkstemp does.
  const std::string prefix = (folder / ("." + target_.filename().string() + ".tmp-")).string();
  int fd = -1;
  for (int attempt = 0; attempt < kNameAttempts && fd < 0; ++attempt) {
    temp_ = prefix + random_suffix();
    fd = ::open(temp_.c_str(), O_RDWR | O_CREAT | O_EXCL | O_CLOEXEC, 0666);
    if (fd < 0 && errno != EEXIST) break;
  }
  if (fd < 0) {
    const std::string why = std::strerror(errno);
    temp_.clear();
    throw std::runtime_error(target_.string() + ": cannot create a temporary file: " + why);
  }
  struct stat created {};
  const bool stat_ok = ::fstat(fd, &created) == 0;
  ::close(fd);
  if (!stat_ok) {
    const std::string why = std::strerror(errno);
    std::error_code ignored;
    fs::remove(temp_, ignored);
    throw std::runtime_error(temp_.string() + ": cannot read the mode: " + why);
  }
  created_perms_ = static_cast<fs::perms>(created.st_mode) & fs::perms::all;
  // stream() and libraries such as EDFlib reopen the file by name: under an
  // unusual umask (0222, 0400) that needs the owner's read and write, until commit().
  const auto owner_rw = fs::perms::owner_read | fs::perms::owner_write;
  if ((created_perms_ & owner_rw) != owner_rw) {
    std::error_code ignored;
    fs::permissions(temp_, owner_rw, fs::perm_options::add, ignored);
  }
}

AtomicFile::~AtomicFile() {
  if (!committed_) {
    stream_.close();
    std::error_code ignored;
    fs::remove(temp_, ignored);
  }
}

std::ofstream& AtomicFile::stream() {
  if (!stream_.is_open()) {
    stream_.open(temp_, std::ios::binary | std::ios::trunc);
    if (!stream_) throw std::runtime_error(temp_.string() + ": cannot open for writing");
  }
  return stream_;
}

void AtomicFile::commit() {
  if (stream_.is_open()) {
    stream_.flush();
    if (!stream_) throw std::runtime_error(target_.string() + ": write failed (disk full?)");
    stream_.close();
  }
  // Replacing a file keeps its permissions; a new one (or one that cannot
  // be examined) gets open()'s.
  std::error_code status_error;
  const auto existing = fs::status(target_, status_error);
  const auto perms = fs::exists(existing) ? existing.permissions() & fs::perms::all : created_perms_;
  std::error_code ec;
  fs::permissions(temp_, perms, fs::perm_options::replace, ec);
  if (ec) throw std::runtime_error(target_.string() + ": cannot set the file's mode: " + ec.message());
  fs::rename(temp_, target_, ec);
  if (ec) throw std::runtime_error(target_.string() + ": cannot rename the finished file into place: " + ec.message());
  committed_ = true;
}

}  // namespace dnfkit::io
