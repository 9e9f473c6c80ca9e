// Progress of montecarlo, batch and tune on stderr. On a terminal (or with --progress) one line
// rewritten in place at most four times a second: "montecarlo: 1200/3000 runs, 251 runs/s,
// 7 s left"; otherwise (a log, a batch job's output) one line when the work is done:
// "montecarlo shard 2/4: 3000 runs in 12.3 s (243 runs/s)". --quiet: nothing.
#pragma once

#include <chrono>
#include <cstddef>
#include <mutex>
#include <string>

#include "hyservo/studies/progress.hpp"

namespace hyservo::cli {

class ProgressReporter {
 public:
  enum class Mode { off, live, summary };
  /// `what` names the work ("montecarlo", "montecarlo shard 2/4"), `unit` what is counted.
  ProgressReporter(std::string what, std::string unit, Mode mode);
  /// The mode a command gets: off with --quiet, live with --progress or on a terminal, else
  /// the one-line summary.
  static Mode mode_for(bool quiet, bool force_live);
  /// For the library: (done, total), from any thread.
  ProgressFn callback();
  /// Ends the live line and prints the summary line (in summary mode).
  void finish();

 private:
  void report(std::size_t done, std::size_t total);
  std::string what_, unit_;
  Mode mode_;
  std::mutex mutex_;
  std::chrono::steady_clock::time_point start_, last_;
  std::size_t done_ = 0;
  bool printed_ = false;
};

}  // namespace hyservo::cli
