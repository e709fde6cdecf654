#include "batchirl/exp/process_pool.h"

#include <signal.h>
#include <sys/prctl.h>
#include <sys/types.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <exception>
#include <map>

#include "batchirl/core/error.h"

namespace batchirl {
namespace {

bool run_guarded(int i, const std::function<bool(int)>& task) {
  try {
    return task(i);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "batchirl: error: task %d: %s\n", i, e.what());
  } catch (...) {
    std::fprintf(stderr, "batchirl: error: task %d: unknown exception\n", i);
  }
  return false;
}

}  // namespace

int run_tasks(int count, int jobs, const std::function<bool(int)>& task,
              const std::function<void(int, bool)>& on_done) {
  int failed = 0;
  auto done = [&](int i, bool ok) {
    if (!ok) ++failed;
    if (on_done) on_done(i, ok);
  };
  if (jobs <= 1) {
    for (int i = 0; i < count; ++i) done(i, run_guarded(i, task));
    return failed;
  }
  std::map<pid_t, int> running;  // child pid -> task index
  int next = 0;
  while (next < count || !running.empty()) {
    while (next < count && static_cast<int>(running.size()) < jobs) {
      // Unflushed output would otherwise be written twice, once by each process.
      std::fflush(stdout);
      std::fflush(stderr);
      const pid_t parent = ::getpid();
      pid_t pid = ::fork();
      require(pid >= 0, "fork failed: {}", std::strerror(errno));
      if (pid == 0) {
        // A worker dies with its parent: a killed grid must not leave workers writing into its
        // directory under the lock they inherited (the rerun would find it held). getppid()
        // catches a parent that died before prctl took effect.
        ::prctl(PR_SET_PDEATHSIG, SIGKILL);
        if (::getppid() != parent) ::_exit(1);
        bool ok = run_guarded(next, task);
        std::fflush(stdout);
        std::fflush(stderr);
        ::_exit(ok ? 0 : 1);  // no exit handlers or destructors of the parent's objects
      }
      running[pid] = next++;
    }
    int status = 0;
    pid_t pid = ::waitpid(-1, &status, 0);
    if (pid < 0) {
      require(errno == EINTR, "waitpid failed: {}", std::strerror(errno));
      continue;
    }
    auto it = running.find(pid);
    if (it == running.end()) continue;  // not one of ours
    const int i = it->second;
    running.erase(it);
    const bool ok = WIFEXITED(status) && WEXITSTATUS(status) == 0;
    if (WIFSIGNALED(status)) {
      std::fprintf(stderr, "batchirl: error: task %d: killed by signal %d\n", i, WTERMSIG(status));
    }
    done(i, ok);
  }
  return failed;
}

}  // namespace batchirl
