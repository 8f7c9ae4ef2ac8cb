// Atomic file writes (see atomic_file.hpp): unique temporary sibling, fsync, rename into place.
#include "retarget/atomic_file.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>  // renameat2 and RENAME_NOREPLACE (glibc 2.28+, _GNU_SOURCE is on under g++)
#include <cstring>
#include <random>
#include <string>

#include "retarget/error.hpp"

namespace retarget {
namespace {

std::string errno_text(int e) {
  char buf[256];
  return ::strerror_r(e, buf, sizeof buf);  // the GNU variant: returns the message pointer
}

[[noreturn]] void fail_io(const std::string& message) {
  throw Error(ErrorKind::io, message);
}

// Owns the temporary file until it has been renamed into place; removes it on every other path,
// including exceptions, so a failed write leaves nothing behind.
struct TempFile {
  std::string path;
  int fd = -1;
  bool renamed = false;

  TempFile() = default;
  TempFile(const TempFile&) = delete;
  TempFile& operator=(const TempFile&) = delete;
  ~TempFile() {
    if (fd >= 0) ::close(fd);
    if (!renamed && !path.empty()) ::unlink(path.c_str());
  }
};

// Creates "<dir>/.<name>.tmp-<random>" exclusively. The random part comes from random_device
// (getrandom) rather than a counter so that processes and threads never need shared state.
void create_temp(TempFile& tmp, const std::filesystem::path& dir, const std::string& filename,
                 const std::string& shown) {
  std::random_device rd;
  int last_errno = 0;
  for (int attempt = 0; attempt < 64; ++attempt) {
    char suffix[32];
    std::snprintf(suffix, sizeof suffix, ".tmp-%ld-%08x", static_cast<long>(::getpid()), rd());
    const std::string candidate = (dir / ("." + filename + suffix)).string();
    const int fd = ::open(candidate.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0666);
    if (fd >= 0) {
      tmp.path = candidate;
      tmp.fd = fd;
      return;
    }
    last_errno = errno;
    if (last_errno != EEXIST) break;
  }
  fail_io(shown + ": cannot create a temporary file in " + dir.string() + " (" + errno_text(last_errno) +
          ")");
}

void write_all(int fd, std::string_view bytes, const std::string& shown) {
  const char* p = bytes.data();
  std::size_t left = bytes.size();
  while (left > 0) {
    const ssize_t n = ::write(fd, p, left);
    if (n < 0) {
      if (errno == EINTR) continue;
      fail_io(shown + ": cannot write (" + errno_text(errno) + ")");
    }
    p += n;
    left -= static_cast<std::size_t>(n);
  }
}

void fsync_directory(const std::filesystem::path& dir) {
  // Makes the rename itself durable. Best effort: some file systems refuse fsync on directories.
  const int fd = ::open(dir.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (fd < 0) return;
  ::fsync(fd);
  ::close(fd);
}

[[noreturn]] void fail_exists(const std::string& shown) {
  fail_io(shown + " exists (use --overwrite to replace it)");
}

// Moves the temporary to the destination without ever replacing a file that exists, even one
// created by somebody else while we were writing.
void rename_no_replace(TempFile& tmp, const std::string& dest, const std::string& shown) {
  if (::renameat2(AT_FDCWD, tmp.path.c_str(), AT_FDCWD, dest.c_str(), RENAME_NOREPLACE) == 0) {
    tmp.renamed = true;
    return;
  }
  int e = errno;
  if (e == EEXIST) fail_exists(shown);
  if (e == EINVAL || e == ENOSYS || e == ENOTSUP) {
    // The file system has no RENAME_NOREPLACE: a hard link fails with EEXIST just as atomically.
    if (::link(tmp.path.c_str(), dest.c_str()) == 0) return;  // ~TempFile unlinks the temporary name
    e = errno;
    if (e == EEXIST) fail_exists(shown);
    if (e == EPERM || e == ENOTSUP || e == EOPNOTSUPP) {
      // No hard links either (FAT, some FUSE file systems): check, then rename. Not race-free,
      // but the best such a file system offers.
      struct stat st;
      if (::lstat(dest.c_str(), &st) == 0) fail_exists(shown);
      if (::rename(tmp.path.c_str(), dest.c_str()) == 0) {
        tmp.renamed = true;
        return;
      }
      e = errno;
    }
  }
  fail_io(shown + ": cannot move the temporary file into place (" + errno_text(e) + ")");
}

}  // namespace

void write_file_atomically(const std::filesystem::path& path, std::string_view bytes, bool overwrite) {
  const std::string shown = path.string();
  const std::string filename = path.filename().string();
  if (filename.empty() || filename == "." || filename == "..")
    fail_io(shown + ": not a file name to write to");
  std::filesystem::path dir = path.parent_path();
  if (dir.empty()) dir = ".";

  struct stat existing;
  const bool exists = ::lstat(path.c_str(), &existing) == 0;
  if (exists && !overwrite) fail_exists(shown);  // fail fast; rename_no_replace closes the race
  if (exists && S_ISDIR(existing.st_mode)) fail_io(shown + ": is a directory");

  TempFile tmp;
  create_temp(tmp, dir, filename, shown);
  // A replaced file keeps its permissions (a new one gets 0666 minus the umask, as usual).
  if (exists && S_ISREG(existing.st_mode)) ::fchmod(tmp.fd, existing.st_mode & 07777);
  write_all(tmp.fd, bytes, shown);
  if (::fsync(tmp.fd) != 0) fail_io(shown + ": cannot write (fsync: " + errno_text(errno) + ")");
  const int fd = tmp.fd;
  tmp.fd = -1;
  if (::close(fd) != 0) fail_io(shown + ": cannot write (close: " + errno_text(errno) + ")");

  if (overwrite) {
    if (::rename(tmp.path.c_str(), path.c_str()) != 0)
      fail_io(shown + ": cannot move the temporary file into place (" + errno_text(errno) + ")");
    tmp.renamed = true;
  } else {
    rename_no_replace(tmp, path.string(), shown);
  }
  fsync_directory(dir);
}

}  // namespace retarget
