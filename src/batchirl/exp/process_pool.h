// Local parallelism for experiment grids: independent tasks run in forked child processes, at
// most `jobs` at a time. Processes rather than threads because a task (a whole IRL run) touches
// HDF5 and other state that is not guaranteed thread-safe, and a crash stays inside its task.
#pragma once

#include <functional>

namespace batchirl {

// Runs task(i) for every i in [0, count). jobs <= 1 runs them one after another in this process;
// otherwise each task runs in its own fork()ed child, up to `jobs` at once. A task fails when it
// returns false, throws (the message goes to stderr), or its child dies. on_done(i, ok) is called
// in this process as each task ends. Returns the number of failed tasks.
int run_tasks(int count, int jobs, const std::function<bool(int)>& task,
              const std::function<void(int, bool)>& on_done = {});

}  // namespace batchirl
