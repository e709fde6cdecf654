// Writes that never leave a half-written result: write to a temporary file beside the target,
// then rename over it (atomic on POSIX within one file system).
#pragma once

#include <filesystem>
#include <functional>
#include <string>

namespace batchirl {

// Calls write(tmp_path) and renames tmp_path to path on success; on any exception removes the
// temporary file, leaves path untouched, and rethrows.
void write_atomically(const std::filesystem::path& path,
                      const std::function<void(const std::filesystem::path& tmp_path)>& write);

// Convenience: atomically replaces path with the given text.
void write_text_atomically(const std::filesystem::path& path, const std::string& text);

// Reads a whole text file; throws Error naming the path if it cannot be read.
std::string read_text_file(const std::filesystem::path& path);

}  // namespace batchirl
