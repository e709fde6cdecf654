// An advisory lock on an output directory (`irl --out`, `experiment --out`), so that two
// processes never write one run or grid at once.
//
// The lock is the file DIR/.batchirl.lock, held with flock(LOCK_EX | LOCK_NB) for the command's
// whole run and recording the owner's pid. A second process fails at once with an Error naming
// the directory and that pid. The kernel drops a flock when its owner dies, so a lock file left
// by a killed process (kill -9, then --resume) is stale and simply taken over: its pid is
// rewritten. The file is removed when the DirLock is destroyed. Advisory: it binds only batchirl
// processes; the workers of one job (--jobs, MPI ranks) work under their parent's (rank 0's)
// lock. flock works on local file systems and on NFS (as POSIX record locks, Linux >= 2.6.12).
#pragma once

#include <filesystem>
#include <string>

namespace batchirl {

class DirLock {
 public:
  // Creates dir if needed and takes its lock. If another process holds it: Error "<dir>: <what>:
  // locked by another batchirl process (pid N); ...". `what` names the command ("irl --out").
  DirLock(const std::filesystem::path& dir, const std::string& what);
  ~DirLock();
  DirLock(const DirLock&) = delete;
  DirLock& operator=(const DirLock&) = delete;

  const std::filesystem::path& path() const { return path_; }

  static constexpr const char* kFileName = ".batchirl.lock";

 private:
  std::filesystem::path path_;
  int fd_ = -1;
  long pid_ = 0;
};

}  // namespace batchirl
