#include "progress_reporter.hpp"

#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <utility>

namespace hyservo::cli {

ProgressReporter::ProgressReporter(std::string what, std::string unit, Mode mode)
    : what_(std::move(what)),
      unit_(std::move(unit)),
      mode_(mode),
      start_(std::chrono::steady_clock::now()),
      last_(start_) {}

ProgressReporter::Mode ProgressReporter::mode_for(bool quiet, bool force_live) {
  if (quiet) return Mode::off;
  if (force_live || ::isatty(STDERR_FILENO)) return Mode::live;
  return Mode::summary;
}

ProgressFn ProgressReporter::callback() {
  if (mode_ == Mode::off) return {};
  return [this](std::size_t done, std::size_t total) { report(done, total); };
}

void ProgressReporter::report(std::size_t done, std::size_t total) {
  const std::lock_guard<std::mutex> lock(mutex_);
  done_ = std::max(done_, done);
  if (mode_ != Mode::live) return;
  const auto now = std::chrono::steady_clock::now();
  if (done_ < total && now - last_ < std::chrono::milliseconds(250)) return;
  last_ = now;
  const double elapsed = std::chrono::duration<double>(now - start_).count();
  const double rate = elapsed > 0 ? static_cast<double>(done_) / elapsed : 0.0;
  const double left = rate > 0 ? static_cast<double>(total - std::min(done_, total)) / rate : 0.0;
  std::fprintf(stderr, "\r%s: %zu/%zu %s, %.0f %s/s, %.0f s left   ", what_.c_str(), done_, total,
               unit_.c_str(), rate, unit_.c_str(), left);
  std::fflush(stderr);
  printed_ = true;
}

void ProgressReporter::finish() {
  const std::lock_guard<std::mutex> lock(mutex_);
  if (mode_ == Mode::off) return;
  if (printed_) std::fprintf(stderr, "\n");
  const double elapsed =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
  if (mode_ == Mode::summary) {
    std::fprintf(stderr, "%s: %zu %s in %.1f s (%.0f %s/s)\n", what_.c_str(), done_, unit_.c_str(),
                 elapsed, elapsed > 0 ? static_cast<double>(done_) / elapsed : 0.0, unit_.c_str());
  }
}

}  // namespace hyservo::cli
