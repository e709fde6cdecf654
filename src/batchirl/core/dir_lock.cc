#include "batchirl/core/dir_lock.h"

#include <fcntl.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <system_error>

#include "batchirl/core/error.h"

namespace batchirl {
namespace fs = std::filesystem;

namespace {

// The pid a lock file records ("" if none yet).
std::string recorded_pid(int fd) {
  char buf[32] = {};
  const ssize_t n = ::pread(fd, buf, sizeof(buf) - 1, 0);
  std::string text(buf, n > 0 ? static_cast<std::size_t>(n) : 0);
  while (!text.empty() && (text.back() == '\n' || text.back() == ' ')) text.pop_back();
  return text.empty() ? "unknown" : text;
}

}  // namespace

DirLock::DirLock(const fs::path& dir, const std::string& what) : path_(dir / kFileName) {
  std::error_code ec;
  fs::create_directories(dir, ec);
  require(!ec, "{}: cannot create directory: {}", dir.string(), ec.message());
  for (int attempt = 0; attempt < 100; ++attempt) {
    const int fd = ::open(path_.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
    require(fd >= 0, "{}: cannot open lock file: {}", path_.string(), std::strerror(errno));
    if (::flock(fd, LOCK_EX | LOCK_NB) != 0) {
      const int err = errno;
      const std::string owner = recorded_pid(fd);
      ::close(fd);
      require(err == EWOULDBLOCK, "{}: cannot lock: {}", path_.string(), std::strerror(err));
      fail("{}: {}: locked by another batchirl process (pid {}); wait for it to finish",
           dir.string(), what, owner);
    }
    // The holder before us may have removed the file between our open and our flock: then we
    // locked an unlinked inode and must start again on the file now at the path.
    struct stat held {
    }, now{};
    if (::fstat(fd, &held) != 0 || ::stat(path_.c_str(), &now) != 0 || held.st_ino != now.st_ino ||
        held.st_dev != now.st_dev) {
      ::close(fd);
      continue;
    }
    // Ours. A file left by a killed owner (its pid no longer alive, its flock gone with it) is
    // taken over here: the pid is rewritten.
    const std::string pid = std::to_string(static_cast<long>(::getpid())) + "\n";
    if (::ftruncate(fd, 0) != 0 ||
        ::pwrite(fd, pid.data(), pid.size(), 0) != static_cast<ssize_t>(pid.size())) {
      ::close(fd);
      fail("{}: cannot write lock file: {}", path_.string(), std::strerror(errno));
    }
    fd_ = fd;
    pid_ = static_cast<long>(::getpid());
    return;
  }
  fail("{}: cannot take the lock {}", dir.string(), path_.string());
}

DirLock::~DirLock() {
  if (fd_ < 0) return;
  // A forked child (a pool worker) inherits the descriptor but not the ownership.
  if (pid_ == static_cast<long>(::getpid())) {
    ::unlink(path_.c_str());  // before the unlock: a waiter re-checks the inode (above)
    ::close(fd_);
  }
}

}  // namespace batchirl
