#include "batchirl/core/progress.h"

#include <fmt/format.h>
#include <unistd.h>

#include <cstdio>

namespace batchirl {
namespace {

std::string format_duration(double seconds) {
  if (seconds < 0 || seconds > 1e7) return "?";
  auto s = static_cast<long>(seconds + 0.5);
  if (s >= 3600) return fmt::format("{}h{:02}m", s / 3600, (s % 3600) / 60);
  if (s >= 60) return fmt::format("{}m{:02}s", s / 60, s % 60);
  return fmt::format("{}s", s);
}

}  // namespace

Progress::Progress(std::string label, uint64_t total, bool quiet, double interval_seconds)
    : label_(std::move(label)),
      total_(total),
      quiet_(quiet),
      tty_(::isatty(STDERR_FILENO) != 0),
      interval_(interval_seconds),
      start_(std::chrono::steady_clock::now()),
      last_print_(start_) {}

double Progress::elapsed_seconds() const {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
}

std::string Progress::line(uint64_t done, const std::string& extra) const {
  double elapsed = elapsed_seconds();
  double rate = elapsed > 0 ? static_cast<double>(done) / elapsed : 0.0;
  std::string out = fmt::format("{}: {}", label_, done);
  if (total_ > 0) {
    out += fmt::format("/{} ({:.0f}%)", total_,
                       100.0 * static_cast<double>(done) / static_cast<double>(total_));
  }
  out += fmt::format(", {:.0f}/s, elapsed {}", rate, format_duration(elapsed));
  if (total_ > 0 && rate > 0 && done < total_) {
    out += fmt::format(", ETA {}", format_duration(static_cast<double>(total_ - done) / rate));
  }
  if (!extra.empty()) out += ", " + extra;
  return out;
}

void Progress::update(uint64_t done, const std::string& extra) {
  last_done_ = done;
  if (quiet_) return;
  auto now = std::chrono::steady_clock::now();
  if (std::chrono::duration<double>(now - last_print_).count() < interval_) return;
  last_print_ = now;
  std::string text = line(done, extra);
  if (tty_) {
    std::fprintf(stderr, "\r\033[K%s", text.c_str());
  } else {
    std::fprintf(stderr, "%s\n", text.c_str());
  }
  std::fflush(stderr);
}

void Progress::finish(const std::string& extra) {
  if (quiet_) return;
  std::string text = line(last_done_, extra);
  std::fprintf(stderr, tty_ ? "\r\033[K%s\n" : "%s\n", text.c_str());
  std::fflush(stderr);
}

}  // namespace batchirl
