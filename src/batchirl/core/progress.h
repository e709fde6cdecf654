// A progress line for long work: done/total, rate and ETA, redrawn at most every interval on
// stderr (a plain line per update when stderr is not a terminal, so logs stay readable).
#pragma once

#include <chrono>
#include <cstdint>
#include <string>

namespace batchirl {

// Wall-clock seconds since t0 (steady clock), for the timings results record.
inline double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

class Progress {
 public:
  // total = 0 means unknown (no ETA). quiet = true prints nothing (tests, grids).
  Progress(std::string label, uint64_t total, bool quiet = false, double interval_seconds = 2.0);
  // Sets the count of finished units; extra is appended to the line (e.g. "return 187.3").
  void update(uint64_t done, const std::string& extra = "");
  // Prints the final line.
  void finish(const std::string& extra = "");
  double elapsed_seconds() const;

  // Formats a line without printing (used by update and by tests).
  std::string line(uint64_t done, const std::string& extra) const;

 private:
  std::string label_;
  uint64_t total_;
  bool quiet_;
  bool tty_;
  double interval_;
  uint64_t last_done_ = 0;
  std::chrono::steady_clock::time_point start_;
  std::chrono::steady_clock::time_point last_print_;
};

}  // namespace batchirl
