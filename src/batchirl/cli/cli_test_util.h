// Runs the real batchirl binary from tests (header-only; not part of the library).
#pragma once

#include <sys/wait.h>

#include <cstdlib>
#include <filesystem>
#include <string>

#include "batchirl/core/atomic_file.h"

namespace batchirl::test_util {

struct CliRun {
  int code = -1;       // exit code (-1 if the process did not exit normally)
  std::string output;  // stdout and stderr together
};

// `batchirl <args>`, with its output captured in scratch_dir/out.txt.
inline CliRun run_cli(const std::string& args, const std::filesystem::path& scratch_dir) {
  const std::string out = (scratch_dir / "out.txt").string();
  const int status =
      std::system((std::string(BATCHIRL_CLI) + " " + args + " > " + out + " 2>&1").c_str());
  return {WIFEXITED(status) ? WEXITSTATUS(status) : -1, read_text_file(out)};
}

// The repository root (tests/data's grandparent).
inline std::filesystem::path repo_root() {
  return std::filesystem::path(BATCHIRL_TEST_DATA).parent_path().parent_path();
}

// `batchirl <args>` run from cwd (e.g. the repository, where grids find their experts), its
// output in scratch_dir/out.txt.
inline CliRun run_cli_from(const std::filesystem::path& cwd, const std::string& args,
                           const std::filesystem::path& scratch_dir) {
  const std::string out = (scratch_dir / "out.txt").string();
  const int status = std::system(("cd '" + cwd.string() + "' && '" + std::string(BATCHIRL_CLI) +
                                  "' " + args + " > '" + out + "' 2>&1")
                                     .c_str());
  return {WIFEXITED(status) ? WEXITSTATUS(status) : -1, read_text_file(out)};
}

}  // namespace batchirl::test_util
